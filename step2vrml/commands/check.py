"""`step2vrml check SCRIPT [AVATAR]`: a STEP script (and optionally an avatar) in, every diagnostic printed and exit status 0 (no errors) or 2 out.

Syntax errors, unknown actions, scripts, predicates, joints and directions,
wrong arities and unbound variables in motion arguments are all reported in
one run (compiler style, with the source line and a caret). Without an
avatar, joint names are checked against the H-Anim standard names; with
one, a standard joint the avatar lacks is a warning. The standard library
is loaded unless --no-stdlib; -I adds library files or folders (searched
before the standard library).
"""

from __future__ import annotations

import argparse
import sys

from ..diagnostics import SOURCES, StepError, fail, format_diagnostic


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("script", metavar="SCRIPT", help="the STEP script to check ('-' reads standard input)")
    parser.add_argument("avatar", metavar="AVATAR", nargs="?", default=None,
                        help="an avatar file or a shipped avatar name (default, second, loa1) to check joints against")
    parser.add_argument("--no-stdlib", action="store_true", help="do not load the standard STEP library")
    parser.add_argument("-I", dest="include", metavar="DIR", action="append", default=[],
                        help="also load the STEP library files of DIR (or one file); repeatable")
    from .limits import add_limit_arguments

    add_limit_arguments(parser, steps=False)


def _read_script(path: str) -> tuple[str, str]:
    from ..inputs import read_script

    return read_script(path)


def _humanoid(avatar: str | None):
    if avatar is None:
        return None
    from ..avatar.loader import load_avatar

    _scene, humanoids = load_avatar(avatar)
    if not humanoids:
        raise fail(f"{avatar} contains no humanoid")
    return humanoids[0]


def run(args: argparse.Namespace) -> int:
    from ..check import check
    from ..step.library import load_programs, stdlib_programs
    from ..step.parser import parse
    from .limits import apply_limits

    apply_limits(args)
    text, filename = _read_script(args.script)
    SOURCES.add(filename, text)
    try:
        program = parse(text, filename)
    except StepError as err:
        diagnostics = err.diagnostics  # syntax errors: nothing more can be checked
    else:
        library = load_programs(args.include) + ([] if args.no_stdlib else stdlib_programs())
        diagnostics = check(program, _humanoid(args.avatar), library=library)
    for diag in diagnostics:
        print(format_diagnostic(diag), file=sys.stderr)
    errors = sum(d.severity == "error" for d in diagnostics)
    warnings = sum(d.severity == "warning" for d in diagnostics)
    if errors or warnings:
        print(f"{filename}: {errors} error{'s' * (errors != 1)}, {warnings} warning{'s' * (warnings != 1)}",
              file=sys.stderr)
    else:
        print(f"{filename}: ok", file=sys.stderr)
    return 2 if errors else 0
