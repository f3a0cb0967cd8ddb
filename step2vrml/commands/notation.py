"""`step2vrml notation INPUT -a AVATAR [-o OUT] [--format wrl|x3d|x3dv|html|json|step] [--gloss GLOSS]` and `step2vrml notation --report LEXICON [--json]`: a sign in HamNoSys or SiGML in, its animation on the avatar (or the generated STEP script) out; or a lexicon in and how much of it the realiser performs out.

INPUT is a `.sigml` file, a lexicon (a JSON file `{id: {"gloss",
"hamnosys"}}` or a folder of `.sigml` files) with `--gloss`, or else a
HamNoSys string (private-use characters or symbol names). A SiGML file
with several signs needs `--gloss` too. Symbols the reader or the realiser
left out are warnings on stderr, each naming the symbol and its position.
`--format step` writes the generated script, which `step2vrml compile`
turns into the same animation on the same avatar.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..diagnostics import fail, warning
from ..emit import FORMATS, format_for_path
from ..emit.common import EmitOptions
from .compile import _fps, add_clock_argument, check_player, clock_reduction, copy_player


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", nargs="?", metavar="INPUT",
                        help="a .sigml file, a HamNoSys string, or a lexicon (JSON file or folder of .sigml) with --gloss")
    parser.add_argument("-a", "--avatar", default="default", metavar="AVATAR",
                        help="avatar: a shipped avatar's short name or a .wrl/.x3d/.x3dv file (default: default)")
    parser.add_argument("-o", "--output", metavar="OUT", help="output file (default: stdout)")
    parser.add_argument("--format", choices=(*FORMATS, "step"),
                        help="output format (default: from -o, else wrl); step: the generated STEP script")
    parser.add_argument("--gloss", metavar="GLOSS", help="the sign to take from a lexicon or a SiGML file")
    parser.add_argument("--report", metavar="LEXICON",
                        help="realise every entry of LEXICON and report full / partial / failed and the dropped symbols")
    parser.add_argument("--json", action="store_true", help="with --report: print the report as JSON")
    parser.add_argument("--loop", action=argparse.BooleanOptionalAction, default=True,
                        help="loop the animation (default: --loop)")
    parser.add_argument("--title", help="html: the page title")
    add_clock_argument(parser, "notation")
    parser.add_argument("--fps", type=_fps, default=30.0, metavar="N",
                        help="bvh: frames per second sampled from the tracks (default: 30)")
    parser.add_argument("--x3dom", metavar="URL|DIR",
                        help="html: link X3DOM from URL, or copy it from DIR beside the page "
                             "(default: copy the pinned node_modules/x3dom beside the page)")


def run(args: argparse.Namespace) -> int:
    from ..cli import print_diagnostics
    from ..output import write_output
    from ..avatar.loader import load_avatar as load_standalone_avatar

    if args.report:
        if args.input:
            raise fail("give either INPUT or --report LEXICON, not both")
        return _report(args, load_standalone_avatar(args.avatar)[1][0])
    if not args.input:
        raise fail("no sign given", hint="step2vrml notation SIGN.sigml -a default, or a HamNoSys string")
    if args.json:
        raise fail("--json goes with --report")
    sign = _read(args.input, args.gloss)
    fmt = args.format or ("step" if args.output and args.output.endswith(".step") else format_for_path(args.output))
    check_player(args, fmt)
    scene, humanoids = load_standalone_avatar(args.avatar)
    from ..notation.realise import realise

    result = realise(sign, humanoids[0])
    notes = [warning(p.message) for p in (*sign.warnings, *result.problems)]
    if fmt == "step":
        print_diagnostics(notes)
        write_output(result.script, args.output)
        return 0
    from ..emit import emit
    from ..notation.report import evaluate_script

    animation = evaluate_script(result.script, humanoids[0], name=_clip(sign.gloss), reduction=clock_reduction(args))
    notes += list(animation.warnings)
    if len(humanoids) > 1:
        notes.append(warning(f"the avatar has {len(humanoids)} humanoids; signing with the first"))
    text = emit(fmt, scene, humanoids[0], [animation],
                EmitOptions(loop=args.loop, title=args.title or sign.gloss, fps=args.fps, x3dom=args.x3dom), notes)
    print_diagnostics(notes)
    if fmt == "html":
        copy_player(args)
    write_output(text, args.output)
    return 0


def _clip(gloss: str) -> str:
    from ..emit.common import id_part

    name = id_part(gloss or "sign")
    return f"s{name}" if not name[:1].isalpha() else name


def _read(text: str, gloss: str | None):
    """The one sign INPUT names (module docstring)."""
    from ..notation.lexicon import load_lexicon

    path = Path(text)
    if len(text) < 4096 and path.exists():
        if path.is_dir() or path.suffix.lower() in (".json", ".sigml"):
            lexicon = load_lexicon(path)
            entries = lexicon.lookup(gloss) if gloss else list(lexicon.entries)
            if gloss is None and len(entries) != 1:
                raise fail(f"'{text}' holds {len(entries)} signs: choose one with --gloss GLOSS")
            if not entries:
                from ..diagnostics import did_you_mean

                raise fail(f"no sign glossed '{gloss}' in '{text}'{did_you_mean(gloss, [e.gloss for e in lexicon.entries])}")
            entry = entries[0]
            if entry.sign is None:
                raise entry.error
            return entry.sign
        raise fail(f"'{text}' is not a .sigml file, a .json lexicon or a folder of .sigml files")
    from ..notation.hamnosys import read_hamnosys

    return read_hamnosys(text, gloss or "", "<hamnosys>")


def _report(args: argparse.Namespace, humanoid) -> int:
    from ..notation.lexicon import load_lexicon
    from ..notation.report import report

    path = Path(args.report)
    if not path.exists():
        raise fail(f"no such lexicon: '{args.report}'")
    rep = report(load_lexicon(path), humanoid)
    if args.json:
        sys.stdout.write(json.dumps(rep.as_json(), ensure_ascii=False, indent=1) + "\n")
    else:
        sys.stdout.write("\n".join(rep.lines()) + "\n")
    return 0
