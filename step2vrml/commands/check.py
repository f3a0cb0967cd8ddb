"""`step2vrml check SCRIPT [AVATAR]`: a STEP script (and optionally an avatar) in, every diagnostic printed and exit status 0 (no errors) or 2 out.

Syntax errors, unknown actions, scripts, predicates, joints and directions,
wrong arities and unbound variables in motion arguments are all reported in
one run (compiler style, with the source line and a caret). Without an
avatar, joint names are checked against the H-Anim standard names; with
one, a standard joint the avatar lacks is a warning. With a cast (`-a
NAME=AVATAR` twice or more, or `--scene FILE`, as for compiling), the first
argument of each action must name a member (did-you-mean otherwise) and its
joints are checked against that member's avatar. The standard library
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
    parser.add_argument("-a", "--avatar", dest="avatar_opt", action="append", default=[], metavar="[NAME=]AVATAR",
                        help="the avatar to check against; NAME=AVATAR twice or more checks against a cast")
    parser.add_argument("--scene", metavar="FILE", help="check against the cast of a TOML scene file")
    parser.add_argument("--no-stdlib", action="store_true", help="do not load the standard STEP library")
    parser.add_argument("-I", dest="include", metavar="DIR", action="append", default=[],
                        help="also load the STEP library files of DIR (or one file); repeatable")
    from .limits import add_limit_arguments

    add_limit_arguments(parser, steps=False)


def _read_script(path: str) -> tuple[str, str]:
    from ..inputs import read_script

    return read_script(path)


def _humanoid(args: argparse.Namespace):
    """None, the one Humanoid to check joints against, or a cast's {name: Humanoid}."""
    from ..avatar.cast import named_member
    from ..avatar.loader import load_avatar

    places = _places(args)
    if places is None:
        avatar = args.avatar if args.avatar is not None else (
            named_member(args.avatar_opt[0], required=False)[1] if args.avatar_opt else None)
        return None if avatar is None else _first_humanoid(avatar, load_avatar)
    from ..avatar.cast import check_places

    check_places(places)
    return {p.name: _first_humanoid(p.avatar, load_avatar, p.span) for p in places}


def _places(args: argparse.Namespace):
    """The cast's places (`--scene`, or `-a NAME=AVATAR` twice or more), or None for one avatar or none."""
    given = [a for a in (args.avatar,) if a is not None]
    if args.scene is not None or len(args.avatar_opt) > 1:
        if given or (args.scene is not None and args.avatar_opt):
            raise fail("the avatar is given twice", hint="use one of AVATAR, -a [NAME=]AVATAR or --scene FILE")
        from ..avatar.cast import named_member, read_scene_file, row

        return read_scene_file(args.scene) if args.scene is not None else row(
            [named_member(spec) for spec in args.avatar_opt])
    if given and args.avatar_opt:
        raise fail(f"the avatar is given twice: '-a {args.avatar_opt[0]}' and '{given[0]}'",
                   hint="use either `SCRIPT AVATAR` or `-a AVATAR SCRIPT`")
    return None


def _first_humanoid(avatar: str, load_avatar, span=None):
    _scene, humanoids = load_avatar(avatar)
    if not humanoids:
        raise fail(f"{avatar} contains no humanoid", span)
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
        diagnostics = check(program, _humanoid(args), library=library)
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
