"""Writing results: atomically to a file (temp file + rename) or to stdout, only after success."""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

from .diagnostics import fail


def write_output(text: str | bytes, path: str | os.PathLike | None) -> None:
    """Write `text` to `path` atomically, or to stdout when path is None or '-'."""
    data = text.encode("utf-8") if isinstance(text, str) else text
    if path is None or str(path) == "-":
        sys.stdout.buffer.write(data)
        sys.stdout.buffer.flush()
        return
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise fail(f"cannot write '{target}': the folder '{folder}' does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise fail(f"cannot write '{target}': {exc.strerror or exc}") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
