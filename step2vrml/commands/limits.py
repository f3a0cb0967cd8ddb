"""The bound options shared by the commands that read files and run scripts (--max-input-bytes, --max-steps) in; the process's input bounds and the evaluator's Limits out.

Kept apart from compile.py so `check` and `sign` take the options without
importing the compile command (each command loads only what it uses).
"""

from __future__ import annotations

import argparse


def add_limit_arguments(parser: argparse.ArgumentParser, steps: bool = True) -> None:
    """--max-input-bytes (and --max-steps), shared by the commands that read files and run scripts;
    the command's run() calls apply_limits(args) first."""
    from .. import inputs
    from ..step.engine import Limits

    if steps:
        parser.add_argument("--max-steps", type=_positive_int, default=Limits.max_steps, metavar="N",
                            help=f"inference steps plus actions one clip may take (default {Limits.max_steps:,}; "
                                 "real scripts take a few thousand)")
    default = inputs.InputLimits()
    parser.add_argument("--max-input-bytes", type=_positive_int, metavar="N",
                        help=f"largest input file, after gunzip (default {default.max_script_bytes >> 20} MiB "
                             f"for scripts, subtitles and manifests, {default.max_avatar_bytes >> 20} MiB "
                             "for avatars)")


def _positive_int(text: str) -> int:
    try:
        value = int(text.replace("_", ""))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, not '{text}'") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive integer, not '{text}'")
    return value


def apply_limits(args: argparse.Namespace) -> None:
    from .. import inputs

    inputs.set_max_input_bytes(getattr(args, "max_input_bytes", None))


def limits_of(args: argparse.Namespace):
    """The engine/evaluator Limits the options ask for."""
    from ..step.engine import Limits

    return Limits(max_steps=getattr(args, "max_steps", None) or Limits.max_steps)
