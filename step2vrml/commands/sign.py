"""`step2vrml sign TEXT -a AVATAR [-o OUT] [--speed X] [--srt FILE]`: Greek text or subtitles in, one compiled signed animation (any emitter format, e.g. an HTML page) and a report on stderr out.

The report lists each sign with its certainty (verified / partial /
unverified, from stdlib/gsl/lexicon.toml) and each fingerspelled word, then
one `marker:` line per grammatical non-manual marker (question brows,
future lean, NEG head tilt) with the words it spans and its standing in
gsl-reference.md; with
--srt, one line per cue saying whether it fitted, how much it was
compressed and which words were dropped. `--script FILE` also saves the
generated STEP program, which `step2vrml compile -I step2vrml/stdlib/gsl`
compiles to the same animation.
"""

from __future__ import annotations

import argparse
import sys

from ..diagnostics import fail, warning
from ..emit import FORMATS, format_for_path
from ..emit.common import EmitOptions
from .compile import _fps, add_clock_argument, check_player, clock_reduction, copy_player


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("text", nargs="?", metavar="TEXT", help="Greek text to sign (not with --srt)")
    parser.add_argument("-a", "--avatar", default="default", metavar="AVATAR",
                        help="avatar: a shipped avatar's short name or a .wrl/.x3d/.x3dv file (default: default)")
    parser.add_argument("-o", "--output", metavar="OUT",
                        help="output file (default: stdout); the avatar's relative urls are rewritten to "
                             "resolve from OUT's folder (nothing is copied)")
    parser.add_argument("--format", choices=tuple(FORMATS), help="output format (default: from -o, else wrl)")
    parser.add_argument("--speed", type=float, default=1.0, metavar="X",
                        help="re-time the whole utterance: 2 signs twice as fast (default 1)")
    parser.add_argument("--srt", metavar="FILE", help="fit the signing to the cues of a SubRip subtitle file")
    parser.add_argument("--max-compression", type=float, default=None, metavar="X",
                        help="with --srt: the most a cue may be sped up before words are dropped (default 1.6)")
    parser.add_argument("--lexicon", metavar="LEXICON",
                        help="a notation lexicon (HamNoSys JSON like the Dicta-Sign GSL one, or a folder of "
                             ".sigml) whose glosses win over the built-in lexicon; its signs are realised "
                             "from their notation on the avatar")
    parser.add_argument("--script", metavar="FILE", help="also write the generated STEP program to FILE")
    parser.add_argument("--loop", action=argparse.BooleanOptionalAction, default=True,
                        help="loop the animation (default: --loop)")
    parser.add_argument("--title", help="html: the page title")
    parser.add_argument("--x3dom", metavar="URL|DIR",
                        help="html: link X3DOM from URL, or copy it from DIR beside the page "
                             "(default: copy the pinned node_modules/x3dom beside the page)")
    add_clock_argument(parser, "sign")
    parser.add_argument("--fps", type=_fps, default=30.0, metavar="N",
                        help="bvh: frames per second sampled from the tracks (default: 30)")
    from .limits import add_limit_arguments

    add_limit_arguments(parser, steps=False)


def run(args: argparse.Namespace) -> int:
    from ..cli import print_diagnostics
    from ..output import write_output
    from ..sign import MAX_COMPRESSION, Lexicon, sign_cues, sign_text
    from ..avatar.loader import load_avatar as load_standalone_avatar
    from .compile import relocate
    from .limits import apply_limits

    apply_limits(args)
    if (args.text is None) == (args.srt is None):
        raise fail("give either a TEXT to sign or --srt FILE (not both)")
    if not args.speed > 0:
        raise fail(f"--speed must be a positive number, not {args.speed:g}")
    fmt = args.format or format_for_path(args.output)
    check_player(args, fmt)
    scene, humanoids = load_standalone_avatar(args.avatar)
    lexicon = Lexicon.load()
    if args.lexicon:
        lexicon = lexicon.with_notation(args.lexicon)
    if args.srt:
        from ..srt import read_srt

        limit = MAX_COMPRESSION if args.max_compression is None else args.max_compression
        if not limit >= 1:
            raise fail(f"--max-compression must be at least 1, not {limit:g}")
        result = sign_cues(read_srt(args.srt), humanoids[0], speed=args.speed, lexicon=lexicon,
                           max_compression=limit, reduction=clock_reduction(args))
    else:
        result = sign_text(args.text, humanoids[0], speed=args.speed, lexicon=lexicon,
                           reduction=clock_reduction(args))
    notes = list(scene.warnings) + relocate(scene, args.avatar, args.output) + list(result.animation.warnings)
    if len(humanoids) > 1:
        notes.append(warning(f"the avatar has {len(humanoids)} humanoids; signing with the first"))
    from ..emit import emit

    title = args.title or "GSL: " + (args.text or args.srt)
    text = emit(fmt, scene, humanoids[0], [result.animation],
                EmitOptions(loop=args.loop, title=title, fps=args.fps, x3dom=args.x3dom,
                            info=result.info(lexicon)), notes)
    print_diagnostics(notes)
    _report(result, lexicon)
    if args.script:
        write_output(result.program, args.script)
    if fmt == "html":
        copy_player(args)
    write_output(text, args.output)
    return 0


def _report(result, lexicon) -> None:
    """The plan with each sign's certainty, the grammar markers, then (with --srt) one line per cue."""
    for item in result.items:
        print(f"step2vrml sign: {' '.join(item.words)} -> {item.label(lexicon)}", file=sys.stderr)
    for marker in result.markers:
        print(f"step2vrml sign: marker: {marker.line()}", file=sys.stderr)
    unverified = sorted({i.value for i in result.items if i.kind == "sign" and i.certainty != "verified"})
    if unverified:
        print("step2vrml sign: note: not verified against a GSL source (partial or unverified forms): "
              + ", ".join(unverified), file=sys.stderr)
    for cue in result.cues:
        print(f"step2vrml sign: {cue.line(lexicon)}", file=sys.stderr)
