"""The command line: `step2vrml SCRIPT AVATAR` compiles; subcommands inspect, validate, check, gallery, sign, author, serve, notation.

`main(argv) -> int` never raises for bad input: a `StepError` is printed in
compiler style and gives exit status 2; argparse's own usage errors also exit 2.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import sys
from typing import Iterable

from .diagnostics import StepError, format_diagnostic

# subcommand -> (module under step2vrml.commands, one-line help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "compile": ("compile", "compile a STEP script onto an avatar (the default command)"),
    "inspect": ("inspect", "show an avatar's humanoid: joints, segments, sites, viewpoints"),
    "validate": ("validate", "check files for H-Anim conformance"),
    "check": ("check", "parse and check a STEP script without compiling it"),
    "gallery": ("gallery", "build the static web gallery"),
    "sign": ("sign", "turn Greek text (or subtitles) into a signed animation"),
    "author": ("author", "serve the interactive authoring page on 127.0.0.1"),
    "serve": ("serve", "answer compile and sign requests from a warm process over HTTP on 127.0.0.1"),
    "notation": ("notation", "perform a HamNoSys or SiGML sign on an avatar, or report on a lexicon"),
}


# Commands that run for long and load and drop many things (see _one_shot).
LONG_RUNNING = frozenset({"gallery", "author", "serve"})

# Commands that read avatars, and so take --allow-path (avatar/inline.py confines urls).
AVATAR_COMMANDS = frozenset({"compile", "inspect", "validate", "check", "gallery", "sign", "author", "notation"})


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's usage errors: one line, exit 2
        self.print_usage(sys.stderr)
        sys.stderr.write(f"step2vrml: error: {message}\n")
        raise SystemExit(2)


def build_parser(commands: Iterable[str] | None = None) -> argparse.ArgumentParser:
    """The parser with every built subcommand; the options only of `commands` (None: of all).

    A command's module is imported only when its options are needed, so
    `step2vrml check` does not pay for what `compile` or `gallery` import.
    """
    parser = _Parser(
        prog="step2vrml",
        description="Compile STEP scripts into H-Anim VRML97/X3D animations.",
        epilog="Run `step2vrml SCRIPT AVATAR` to compile; `step2vrml COMMAND -h` for each command.",
    )
    subs = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    wanted = set(SUBCOMMANDS if commands is None else commands)
    for name, (module, help_text) in SUBCOMMANDS.items():
        qualified = f"{__package__}.commands.{module}"
        if importlib.util.find_spec(qualified) is None:  # a command not built yet is absent, not broken
            continue
        sub = subs.add_parser(name, help=help_text, description=help_text)
        if name in wanted:
            mod = importlib.import_module(qualified)
            mod.add_arguments(sub)
            if name in AVATAR_COMMANDS:
                sub.add_argument("--allow-path", action="append", default=[], metavar="DIR",
                                 help=("let the page load avatar files under DIR (default: the shipped ones and "
                                       "-a FILE's folder), their urls too; repeatable" if name == "author" else
                                       "let the avatar's Inline, texture, Script and EXTERNPROTO urls name files "
                                       "under DIR too (default: only inside the avatar's own folder); repeatable"))
            sub.set_defaults(run=mod.run)
    return parser


class _Version(argparse.Action):
    """--version: the installed distribution's version, looked up only when asked for."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0,
                         help=help or "show the program's version and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        print(_version())
        parser.exit()


# numpy's OpenBLAS (and an MKL or OpenMP build's pool) starts one spinning thread per
# core when numpy is imported. step2vrml only multiplies 3-4 element vectors and small
# matrices, which BLAS never hands to threads, so those threads do no work and cost a
# cold command ~0.05-0.13 s of CPU (bench/cold_compile.py). setdefault: a user's own
# setting wins; it must run before anything imports numpy.
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def single_thread_blas() -> None:
    """Ask numpy's BLAS for one thread (see BLAS_THREAD_VARIABLES), unless the user chose."""
    for variable in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(variable, "1")


def main(argv: list[str] | None = None) -> int:
    """Run one command; argv None means the process's own (the console script, `python -m`),
    and only then does main() tune the process (BLAS threads, the garbage collector)."""
    whole_process = argv is None
    if whole_process:
        single_thread_blas()
    argv = list(sys.argv[1:] if argv is None else argv)
    # `step2vrml walk.step avatar.wrl` is `step2vrml compile walk.step avatar.wrl`
    if argv and argv[0] not in SUBCOMMANDS and argv[0] not in ("-h", "--help", "--version"):
        argv = ["compile", *argv]
    parser = build_parser([argv[0]] if argv and argv[0] in SUBCOMMANDS else [])
    parser.add_argument("--version", action=_Version)
    try:
        args = parser.parse_args(argv)
        if not getattr(args, "run", None):
            parser.print_help(sys.stderr)
            return 2
        if whole_process and args.command not in LONG_RUNNING:
            _one_shot()
        allow = getattr(args, "allow_path", None)
        if not allow:  # nothing to add: spare the command the import of the Inline resolver
            return int(args.run(args) or 0)
        from .avatar.inline import allowed_paths

        with allowed_paths(allow):
            return int(args.run(args) or 0)
    except StepError as err:
        for diag in err.diagnostics:
            print(format_diagnostic(diag), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("step2vrml: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


def _one_shot() -> None:
    """A command that compiles once and exits: what it has imported, and what it loads from
    the cache, lives until the process ends, so the cyclic garbage collector need not keep
    scanning it (gc.freeze; ~10% of a cold compile's CPU otherwise). Its own garbage is
    still collected as usual."""
    import gc

    from . import cache

    gc.freeze()
    cache.loads_last_the_process()


def print_diagnostics(diagnostics) -> None:
    """Print warnings/notes that do not stop the command (errors go through StepError)."""
    for diag in diagnostics:
        print(format_diagnostic(diag), file=sys.stderr)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return f"step2vrml {version('step2vrml')}"
    except PackageNotFoundError:
        return "step2vrml (not installed)"
