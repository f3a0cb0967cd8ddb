"""`step2vrml SCRIPT AVATAR [-o OUT] [--format ...]`: command-line arguments in, one compiled file (or stdout) and exit status out.

The format follows `--format`, else `-o`'s extension (.wrl .x3d .x3dv .html
.json), else VRML97. Everything is read, evaluated and emitted before a byte
is written: the output goes to stdout only after success, or atomically to
`-o` (`output.write_output`), so a failure leaves nothing behind. The avatar
is read once per run, however many clips there are.

Clips: the SCRIPT (one clip named after the file, or one per `--entry`),
plus each `--clip NAME=SCRIPT`; every clip gets its own TimeSensor. `--start`
and `--loop` apply to the first clip; the others are written idle, for a
page script to start by setting their startTime (the gallery does).

Several humanoids (avatar/cast.py, agents.py): `-a NAME=AVATAR` given twice
or more, or `--scene FILE`, make a cast; scripts address each member by its
name. A single `-a AVATAR` (or `-a NAME=AVATAR`) or positional AVATAR is one
humanoid, as before.

Warnings (joints the avatar lacks, what a conversion left out) print to
stderr in compiler style and do not change the exit status; `--strict` turns
the evaluator's into errors. Errors exit 2.
"""

from __future__ import annotations

import argparse
import dataclasses
from dataclasses import dataclass
from pathlib import Path

from ..diagnostics import SOURCES, Diagnostic, fail, warning
from ..emit import EXTENSIONS, FORMATS, format_for_path
from ..emit.common import EmitOptions, id_part
from ..inputs import read_script  # noqa: F401 - re-exported: step2vrml.compile_script and tests use it here
from .limits import add_limit_arguments, apply_limits, limits_of

FORMAT_NAMES = tuple(FORMATS)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("script", nargs="?", metavar="SCRIPT",
                        help="STEP script to compile ('-' reads standard input)")
    parser.add_argument("avatar_arg", nargs="?", metavar="AVATAR",
                        help="avatar: a .wrl/.x3d/.x3dv file or a shipped avatar's short name")
    parser.add_argument("-a", "--avatar", dest="avatar_opt", action="append", default=[], metavar="[NAME=]AVATAR",
                        help="the avatar, instead of the positional AVATAR; NAME=AVATAR twice or more puts "
                             "several humanoids in the scene, in a row, each addressed by its NAME")
    parser.add_argument("--scene", metavar="FILE",
                        help="a TOML scene file placing several humanoids: [[humanoid]] tables with "
                             "name, avatar, position = [x, y, z] (metres), facing (degrees, a direction, "
                             "or another humanoid's name)")
    parser.add_argument("-o", "--output", metavar="OUT",
                        help="output file (default: stdout). The avatar's relative urls (textures, Script "
                             "files such as nancy.js, EXTERNPROTOs) are rewritten to resolve from OUT's folder "
                             "(the working folder for stdout); nothing is copied")
    parser.add_argument("--format", choices=FORMAT_NAMES,
                        help="output format (default: from -o's extension, else wrl)")
    parser.add_argument("--loop", action=argparse.BooleanOptionalAction, default=True,
                        help="loop the animation (default: --loop)")
    parser.add_argument("--start", choices=("load", "click"), default="load",
                        help="start on load, or when the avatar is clicked (default: load)")
    parser.add_argument("--tempo", type=float, metavar="N", help="tempo in beats per minute (default 60: a beat is one second; 120 plays twice as fast)")
    parser.add_argument("--seed", type=int, default=0, metavar="N",
                        help="seed for choice() (default: 0)")
    parser.add_argument("--reduce", type=_reduction, default="mm:2", metavar="MODE:TOL",
                        help="keyframe reduction of rotations: mm:MILLIMETRES (any point of each joint's "
                             "chain; default mm:2) or angle:DEGREES (every joint alike, e.g. angle:0.5)")
    add_clock_argument(parser, "compile")
    parser.add_argument("--entry", action="append", default=[], metavar="NAME",
                        help="compile this script (or action) instead of the top-level actions; "
                             "repeat for one clip per entry")
    parser.add_argument("--clip", action="append", default=[], metavar="NAME=SCRIPT",
                        help="add a named clip compiled from another script (repeatable)")
    parser.add_argument("--strip-animation", action="store_true",
                        help="remove the avatar's own TimeSensors, interpolators, Scripts and ROUTEs")
    parser.add_argument("--no-floor", dest="floor", action="store_false",
                        help="leave out the floor under the avatar's feet (the viewpoints stay fixed in the world)")
    parser.add_argument("--object", action="append", default=[], metavar="NAME=X,Y,Z",
                        help="a world object's position in metres (repeatable)")
    parser.add_argument("--no-stdlib", action="store_true", help="do not load the standard library")
    parser.add_argument("-I", dest="include", action="append", default=[], metavar="DIR",
                        help="also load the .step files of DIR (or one file); repeatable")
    parser.add_argument("--strict", action="store_true",
                        help="make warnings about the script (unknown joints...) errors")
    parser.add_argument("--x3dom", metavar="URL|DIR",
                        help="html: link X3DOM from URL, or copy x3dom.js/x3dom.css from DIR beside the "
                             "page (default: copy the pinned node_modules/x3dom beside the page; a page "
                             "written to stdout needs a URL)")
    parser.add_argument("--title", help="html: the page title (default: the clip names)")
    parser.add_argument("--fps", type=_fps, default=30.0, metavar="N",
                        help="bvh: frames per second sampled from the tracks (default: 30)")
    add_limit_arguments(parser)


@dataclass
class ClipSource:
    """One clip to compile: its name, the script it comes from, and the entry action (or None)."""

    name: str
    script: str  # a path, or "-" for standard input
    entry: str | None = None


def run(args: argparse.Namespace) -> int:
    from ..cli import print_diagnostics

    apply_limits(args)
    avatar, scripts = _positionals(args)
    fmt = args.format or format_for_path(args.output)
    _check_destination(args, fmt)
    clips = _clip_sources(scripts, args)
    notes: list[Diagnostic] = []
    if isinstance(avatar, list):
        from ..avatar.cast import build_cast

        scene, humanoid = build_cast(avatar, load_standalone_avatar)
        notes += list(scene.warnings)
        animations = _evaluate(clips, humanoid.members, args)
    else:
        scene, humanoids = load_standalone_avatar(avatar)
        humanoid = humanoids[0]
        notes += list(scene.warnings) + relocate(scene, avatar, args.output)
        if len(humanoids) > 1:
            notes.append(warning(f"the avatar has {len(humanoids)} humanoids; animating the first, "
                                 f"'{humanoid.name}'"))
        animations = _evaluate(clips, humanoid, args)
    for animation in animations:
        notes.extend(animation.warnings)
    options = EmitOptions(loop=args.loop, start=args.start, strip_animation=args.strip_animation,
                          title=args.title, x3dom=args.x3dom, fps=args.fps, floor=args.floor)
    from ..emit import emit

    text = emit(fmt, scene, humanoid, animations, options, notes)
    print_diagnostics(notes)
    from ..output import write_output

    if fmt == "html":
        copy_player(args)
    write_output(text, args.output)
    return 0


def _reduction(text: str):
    """--reduce: angle:DEGREES or mm:MILLIMETRES."""
    from ..motion.reduce import Reduction

    try:
        return Reduction.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--reduce: ")) from None


def add_clock_argument(parser: argparse.ArgumentParser, command: str) -> None:
    from ..motion.clockmodes import CLOCK_MODES, DEFAULT_CLOCKS

    parser.add_argument("--clocks", choices=CLOCK_MODES, default=DEFAULT_CLOCKS[command],
                        help="shared: joints moving with the same eased timing share one clock (a "
                             "ScalarInterpolator warping time), so each eased move is two keys (about half "
                             "the bytes; wrl/x3d/x3dv/html route it, glb/gltf/bvh/json bake it back); "
                             "none: every interpolator on the clip's TimeSensor (default: "
                             f"{DEFAULT_CLOCKS[command]})")


def clock_reduction(args: argparse.Namespace):
    """The default Reduction with `--clocks` applied (sign, notation)."""
    from ..motion.reduce import Reduction

    return Reduction(clocks=args.clocks)


def _fps(text: str) -> float:
    """--fps: a frame rate from 1 to 1000 frames per second."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 1.0 <= value <= 1000.0:
        raise argparse.ArgumentTypeError(f"'{text}' is not a frame rate from 1 to 1000")
    return value


def _positionals(args: argparse.Namespace):
    """(avatar, scripts) from `SCRIPT AVATAR`, `-a NAME SCRIPT` or `--clip ... AVATAR`; the avatar is a
    list of avatar.cast.Place for several humanoids (`-a NAME=AVATAR` twice or more, `--scene`)."""
    given = [p for p in (args.script, args.avatar_arg) if p is not None]
    if args.scene is not None:
        if args.avatar_opt or len(given) > 1:
            extra = f"-a {args.avatar_opt[0]}" if args.avatar_opt else given[1]
            raise fail(f"the humanoids are given twice: '--scene {args.scene}' and '{extra}'",
                       hint="use either --scene FILE or -a NAME=AVATAR")
        from ..avatar.cast import read_scene_file

        return read_scene_file(args.scene), given
    if len(args.avatar_opt) > 1:
        if len(given) > 1:
            raise fail(f"the avatar is given twice: '-a ...' and '{given[1]}'",
                       hint="with several -a NAME=AVATAR, give only the SCRIPT")
        from ..avatar.cast import named_member, row

        return row([named_member(spec) for spec in args.avatar_opt]), given
    if args.avatar_opt:
        from ..avatar.cast import named_member

        avatar = named_member(args.avatar_opt[0], required=False)[1]
        if len(given) > 1:
            raise fail(f"the avatar is given twice: '-a {args.avatar_opt[0]}' and '{given[1]}'",
                       hint="use either `SCRIPT AVATAR` or `-a AVATAR SCRIPT`")
        return avatar, given
    if len(given) == 2:
        return given[1], [given[0]]
    if len(given) == 1 and args.clip:
        return given[0], []
    if not given:
        raise fail("no script and no avatar given", hint="usage: step2vrml SCRIPT AVATAR [-o OUT]")
    raise fail(f"no avatar given for '{given[0]}'",
               hint="usage: step2vrml SCRIPT AVATAR, or -a AVATAR (e.g. -a default)")


def _clip_sources(scripts: list[str], args: argparse.Namespace) -> list[ClipSource]:
    clips: list[ClipSource] = []
    for script in scripts:
        stem = "clip" if script == "-" else Path(script).name.split(".")[0]
        if args.entry:
            clips += [ClipSource(_clip_name(_entry_name(e)), script, e) for e in args.entry]
        else:
            clips.append(ClipSource(_clip_name(stem), script))
    for spec in args.clip:
        name, sep, script = spec.partition("=")
        if not sep or not name.strip() or not script.strip():
            raise fail(f"--clip '{spec}': expected NAME=SCRIPT, e.g. --clip wave=wave.step")
        clips.append(ClipSource(_clip_name(name.strip()), script.strip()))
    if not clips:
        raise fail("no script to compile", hint="give SCRIPT, or --clip NAME=SCRIPT")
    seen: set[str] = set()
    for clip in clips:
        if clip.name in seen:
            raise fail(f"two clips are named '{clip.name}'", hint="name each --clip differently")
        seen.add(clip.name)
    return clips


def _entry_name(entry: str) -> str:
    return entry.split("(", 1)[0].strip() or "entry"


def _clip_name(text: str) -> str:
    name = id_part(text)
    return f"c{name}" if name[0].isdigit() else name


def relocate(scene, avatar: str, output: str | None) -> list[Diagnostic]:
    """Rewrite the avatar's relative urls to resolve from the output's folder (the working folder for stdout)."""
    from ..avatar.inline import relocate_urls
    from ..avatar.loader import resolve_avatar

    out_dir = Path(output).parent if output and output != "-" else Path.cwd()
    return relocate_urls(scene, resolve_avatar(avatar).parent, out_dir)


def load_standalone_avatar(avatar: str):
    """The avatar's scene (its Inlines resolved: load_avatar does it) and its humanoids."""
    from ..avatar.loader import load_avatar

    return load_avatar(avatar)


def _evaluate(clips: list[ClipSource], humanoid, args: argparse.Namespace):
    from ..evaluate import evaluate
    from ..step.library import load_programs, stdlib_programs
    from ..step.parser import parse

    library = load_programs(args.include) + ([] if args.no_stdlib else stdlib_programs())  # -I shadows the stdlib
    objects = dict(_object(spec) for spec in args.object)
    programs: dict[str, object] = {}
    animations = []
    for clip in clips:
        if clip.script not in programs:
            text, filename = read_script(clip.script)
            SOURCES.add(filename, text)
            programs[clip.script] = parse(text, filename)
        animations.append(evaluate(programs[clip.script], humanoid, entry=clip.entry, seed=args.seed,
                                   tempo=args.tempo, objects=objects, library=library,
                                   strict=args.strict, name=clip.name, limits=limits_of(args),
                                   reduction=dataclasses.replace(args.reduce, clocks=args.clocks)))
    return animations


def _object(spec: str) -> tuple[str, tuple[float, float, float]]:
    name, sep, coords = spec.partition("=")
    parts = coords.split(",")
    try:
        if not sep or not name.strip() or len(parts) != 3:
            raise ValueError
        return name.strip(), tuple(float(p) for p in parts)
    except ValueError:
        raise fail(f"--object '{spec}': expected NAME=X,Y,Z in metres, e.g. --object ball=0.3,1.2,0.4") \
            from None


def _check_destination(args: argparse.Namespace, fmt: str) -> None:
    """Fail before any work when the output cannot be written where asked."""
    if args.output and args.output != "-":
        folder = Path(args.output).parent
        if not folder.is_dir():
            raise fail(f"cannot write '{args.output}': the folder '{folder}' does not exist")
        suffix = Path(args.output).suffix.lower()
        if args.format and suffix in EXTENSIONS and EXTENSIONS[suffix] != args.format:
            raise fail(f"--format {args.format} does not match the output's extension '{suffix}'",
                       hint=f"write to a .{args.format} file, or leave --format out")
    check_player(args, fmt)


def check_player(args: argparse.Namespace, fmt: str) -> None:
    """An HTML page gets a player that works: --x3dom URL, --x3dom DIR, or the pinned npm X3DOM.

    Never a page that links an x3dom.js nobody put beside it: without
    --x3dom the pinned player is copied beside the page, and where there is
    none (or the page goes to stdout) that is an error saying what to give.
    """
    if fmt != "html" or (args.x3dom and _is_url(args.x3dom)):
        return
    if not args.x3dom:
        from ..resources import default_x3dom_dir

        if not args.output or args.output == "-":
            raise fail("an HTML page written to stdout cannot carry its X3DOM player",
                       hint="give --x3dom URL (where the page finds x3dom.js), or -o PAGE.html")
        found = default_x3dom_dir()
        if found is None:
            raise fail("no X3DOM player to put beside the page: node_modules/x3dom is missing",
                       hint="give --x3dom URL or --x3dom DIR (the x3dom npm package's folder), "
                            "or run `npm ci` in the step2vrml checkout")
        args.x3dom = str(found)
    if not _is_url(args.x3dom):
        folder = Path(args.x3dom)
        missing = [n for n in ("x3dom.js", "x3dom.css") if not (folder / n).is_file()]
        if missing:
            raise fail(f"--x3dom '{args.x3dom}': no {' or '.join(missing)} in that folder",
                       hint="give the folder of the x3dom npm package (node_modules/x3dom) or a URL")
        if not args.output or args.output == "-":
            raise fail("--x3dom DIR copies the player beside the page: give the page's path with -o")


def _is_url(text: str) -> bool:
    from ..emit.x3dom import is_url

    return is_url(text)


def copy_player(args: argparse.Namespace) -> None:
    """Copy x3dom.js and x3dom.css from --x3dom DIR beside the page (atomically, like the page)."""
    if not args.x3dom or _is_url(args.x3dom):
        return
    from ..output import write_output

    target = Path(args.output).parent
    for name in ("x3dom.js", "x3dom.css"):
        source = Path(args.x3dom) / name
        if source.resolve() != (target / name).resolve():
            write_output(source.read_bytes(), target / name)
