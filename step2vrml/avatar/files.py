"""Reading avatar files from disk: bytes (gunzipped when gzip) or a StepError naming the file."""

from __future__ import annotations

import gzip
import zlib
from pathlib import Path

from ..diagnostics import Span, fail


def read_file_bytes(path: Path) -> bytes:
    """The file's bytes, gunzipped if it is a gzip file (.wrz, .x3dz or any gzip content)."""
    name = str(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise fail(f"cannot read '{name}': no such file") from None
    except OSError as exc:
        raise fail(f"cannot read '{name}': {exc.strerror or exc}") from None
    if data[:2] == b"\x1f\x8b":
        try:
            data = gzip.decompress(data)
        except (OSError, EOFError, zlib.error) as exc:
            raise fail(f"'{name}' is a damaged gzip file: {exc}", Span(name, 1, 1)) from None
    return data
