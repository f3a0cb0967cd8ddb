"""`step2vrml validate FILE...`: files in, one `file:line:col: severity: message` line per H-Anim finding out, and exit 0 / 1 / 2.

Findings go to stdout, one per line, file by file; a summary line per file
("nancy.wrl: 1 error, 4 warnings") goes to stderr. Exit status: 0 when no file
has errors, 1 when some file has conformance errors, 2 when some file cannot be
read or parsed (its read error is printed as a finding line too). A FILE may
also be a shipped avatar's short name (`default`, `loa1`, ...). --quiet prints
errors only.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..diagnostics import Diagnostic, StepError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", metavar="FILE",
                        help="VRML97 (.wrl), X3D (.x3d) or ClassicVRML (.x3dv) files, or shipped avatar names")
    parser.add_argument("-q", "--quiet", action="store_true",
                        help="print errors only (the summary still counts warnings)")


def finding_line(diag: Diagnostic, filename: str) -> str:
    """One line: `file:line:col: severity: message` (`file: severity: message` without a position)."""
    where = str(diag.span) if diag.span is not None else filename
    return f"{where}: {diag.severity}: {diag.message}"


def _plural(count: int, word: str) -> str:
    return f"{count} {word}{'' if count == 1 else 's'}"


def validate_one(name: str, quiet: bool) -> int:
    """Print one file's findings and summary; its exit status (0, 1 or 2)."""
    from ..avatar.loader import resolve_avatar  # noqa: PLC0415 - the readers load lazily
    from ..avatar.validate import counts, validate_file  # noqa: PLC0415

    try:
        path = Path(name) if Path(name).is_file() else resolve_avatar(name)
        findings = validate_file(path)
    except StepError as err:
        for diag in err.diagnostics:
            print(finding_line(diag, name))
        print(f"{name}: cannot be read or parsed", file=sys.stderr)
        return 2
    for diag in findings:
        if not quiet or diag.severity == "error":
            print(finding_line(diag, str(path)))
    errors, warnings = counts(findings)
    print(f"{name}: {_plural(errors, 'error')}, {_plural(warnings, 'warning')}", file=sys.stderr)
    return 1 if errors else 0


def run(args: argparse.Namespace) -> int:
    status = 0
    for name in args.files:
        status = max(status, validate_one(name, args.quiet))
    sys.stdout.flush()
    return status
