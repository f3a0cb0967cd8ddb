"""One manifest entry and one avatar in; the compiled files (.wrl, .x3d, .x3dv, .glb, .bvh), the X3DOM scene fragment and the Animation out.

Avatars and STEP libraries are loaded once per build (`Workshop` caches
them), so an entry compiled for three avatars reads each avatar once and
the standard library once. `kind = "step"` entries are parsed and evaluated
like `step2vrml compile`; `kind = "sign"` entries sign their text with
step2vrml.sign (its lexicon and fingerspelling) and show the generated
STEP program as their source. Each takes the `--clocks` of the command it
compiles like (an entry's `clocks` key, else that command's default).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from ..diagnostics import SOURCES, Diagnostic
from ..emit import EmitOptions, avatar_text, emit
from ..emit.common import id_part
from ..emit.x3dom import x3dom_scene_fragment
from ..motion.reduce import Reduction
from ..motion.tracks import Animation
from .manifest import Entry

DOWNLOAD_FORMATS = ("wrl", "x3d", "x3dv", "glb", "bvh")
_TIMER = re.compile(r"<TimeSensor DEF='([^']+_Timer)'")
_VIEWPOINT = re.compile(r"<Viewpoint DEF='([^']+)'(?: description='([^']*)')?")
_VIEWPOINT_ELEMENT = re.compile(r"<Viewpoint\b[^>]*?(?:/>|>\s*</Viewpoint>)")
_SIBLING_VIEWPOINTS = re.compile(r"(?:\s*<Viewpoint\b[^>]*?(?:/>|>\s*</Viewpoint>))*\s*")


@dataclass
class Compiled:
    """An entry compiled for one avatar."""

    avatar: str  # the avatar's label (shipped name or file stem), [A-Za-z0-9_-]
    animation: Animation
    files: dict[str, str | bytes]  # format (DOWNLOAD_FORMATS) -> file text (bytes for .glb)
    fragment: str  # the X3DOM <Scene> element (emit/x3dom.py)
    timer: str  # DEF (and id) of the clip's TimeSensor in the fragment
    joints: list[str]  # DEF names of the driven joints, in track order
    viewpoints: list[tuple[str, str]]  # (DEF, description) of the avatar's viewpoints, the page's first one first
    source: str  # the STEP text shown on the page
    warnings: list[Diagnostic] = field(default_factory=list)


class Workshop:
    """Loads avatars and libraries once per build and compiles entries with them."""

    def __init__(self, entry_dir: Path | None = None) -> None:
        self._avatars: dict[str, tuple] = {}
        self._libraries: dict[tuple[str, ...], list] = {}
        # Where entry files are written (every entry folder is at the same depth): the
        # avatars' relative urls are rewritten to resolve from there.
        self.entry_dir = entry_dir
        avatar_text.EAGER = True  # every avatar serves many entries: its first emit keeps its written part

    def avatar(self, name: str):
        """(scene, humanoid) of a shipped avatar name or an avatar file."""
        if name not in self._avatars:
            from ..avatar.inline import relocate_urls
            from ..avatar.loader import resolve_avatar
            from ..avatar.loader import load_avatar as load_standalone_avatar

            scene, humanoids = load_standalone_avatar(name)
            if self.entry_dir is not None:
                scene.warnings += relocate_urls(scene, resolve_avatar(name).parent, self.entry_dir)
            self._avatars[name] = (scene, humanoids[0])
        return self._avatars[name]

    def library(self, include: list[Path]) -> list:
        key = tuple(str(p) for p in include)
        if key not in self._libraries:
            from ..step.library import load_programs, stdlib_programs

            self._libraries[key] = stdlib_programs() + load_programs(include)
        return self._libraries[key]

    def cast(self, scene_file: Path):
        """(scene, Cast) of a cast scene file; each avatar it names is read once per build."""
        from ..avatar.cast import build_cast, read_scene_file

        return build_cast(read_scene_file(str(scene_file)), lambda a: (self.avatar(a)[0], [self.avatar(a)[1]]))

    def compile(self, entry: Entry, avatar: str) -> Compiled:
        """Compile `entry` onto `avatar` (or its scene's cast): every download format and the X3DOM fragment."""
        if entry.scene is not None:
            scene, humanoid = self.cast(entry.scene)
            animation, source = KINDS[entry.kind](self, entry, humanoid.members)
        else:
            scene, humanoid = self.avatar(avatar)
            animation, source = KINDS[entry.kind](self, entry, humanoid)
        options = EmitOptions(loop=True, start="load", title=entry.title)
        warnings = list(animation.warnings)
        with avatar_text.unchanged(scene):  # emits copy the avatar, never change it
            files = {fmt: emit(fmt, scene, humanoid, [animation], options, warnings) for fmt in DOWNLOAD_FORMATS}
            fragment = x3dom_scene_fragment(scene, humanoid, [animation], options, [])
        if entry.viewpoint:
            fragment, note = start_at_viewpoint(fragment, entry.viewpoint)
            if note:
                warnings.append(Diagnostic("warning", note, entry.span))
        timers = [t for t in _TIMER.findall(fragment) if t != "step2vrml_Loader"]
        joints = _joint_defs(humanoid, animation)
        return Compiled(avatar=avatar_label(avatar), animation=animation, files=files, fragment=fragment,
                        timer=timers[0], joints=joints, viewpoints=_viewpoints(fragment), source=source,
                        warnings=warnings)


def _joint_defs(humanoid, animation: Animation) -> list[str]:
    """DEF names of the driven joints, in track order (a cast: member by member)."""
    if animation.cast:
        return [d for name, h in humanoid.members.items() for d in _joint_defs(h, animation.cast[name])]
    return [(humanoid.joints[n].def_name if n in humanoid.joints else None) or f"hanim_{id_part(n)}"
            for n in animation.tracks]


def _compile_step(shop: Workshop, entry: Entry, humanoid) -> tuple[Animation, str]:
    from ..evaluate import evaluate
    from ..step.parser import parse

    text = entry.script.read_text(encoding="utf-8")
    SOURCES.add(str(entry.script), text)
    program = parse(text, str(entry.script))
    animation = evaluate(program, humanoid, entry=entry.entry, tempo=entry.tempo,
                         library=shop.library(entry.include), name=clip_name(entry.id),
                         reduction=Reduction.clocked("compile", entry.clocks))
    return animation, text


def _compile_sign(shop: Workshop, entry: Entry, humanoid) -> tuple[Animation, str]:
    from ..sign import sign_text

    text = entry.script.read_text(encoding="utf-8")
    SOURCES.add(str(entry.script), text)
    speed = (entry.tempo or 60.0) / 60.0
    result = sign_text(text, humanoid, speed=speed, reduction=Reduction.clocked("sign", entry.clocks))
    result.animation.name = clip_name(entry.id)
    return result.animation, result.program


def _compile_notation(shop: Workshop, entry: Entry, humanoid) -> tuple[Animation, str]:
    """A lexicon sign realised on this avatar; the page shows the generated STEP script."""
    from ..diagnostics import warning
    from ..evaluate import evaluate
    from ..notation.realise import realise
    from ..step.parser import parse

    sign = entry.notation.sign
    result = realise(sign, humanoid)
    source = f"<{entry.id}>"
    SOURCES.add(source, result.script)
    animation = evaluate(parse(result.script, source), humanoid, library=shop.library([]),
                         name=clip_name(entry.id), reduction=Reduction.clocked("notation", entry.clocks))
    animation.warnings[:0] = [warning(p.message, entry.span) for p in (*sign.warnings, *result.problems)]
    return animation, result.script


# manifest `kind` -> how its script becomes an Animation (and the STEP text the page shows)
KINDS = {"step": _compile_step, "sign": _compile_sign, "notation": _compile_notation}


def clip_name(entry_id: str) -> str:
    name = id_part(entry_id.replace("-", "_"))
    return f"c{name}" if name[0].isdigit() else name


def avatar_label(avatar: str) -> str:
    """A shipped avatar's name, or an avatar file's stem, safe as a file name."""
    stem = Path(avatar).name.split(".")[0] if ("/" in avatar or "." in avatar) else avatar
    return re.sub(r"[^A-Za-z0-9_-]", "_", stem) or "avatar"


def start_at_viewpoint(fragment: str, name: str) -> tuple[str, str | None]:
    """The fragment with the viewpoint `name` (description or DEF) first, so X3DOM binds it at load; and a note when it cannot be.

    X3DOM binds the first viewpoint in document order and ignores a `bind`
    attribute at load, so the wanted Viewpoint element moves in front of the
    first one. Only a move among sibling Viewpoints (nothing else between
    them, as in the avatars' `viewpoints` Group) keeps its coordinate frame.
    """
    elements = list(_VIEWPOINT_ELEMENT.finditer(fragment))
    wanted = next((m for m in elements if _names(m.group(0), name)), None)
    if wanted is None:
        have = ", ".join(d for _, d in _viewpoints(fragment)) or "none"
        return fragment, f"the avatar has no viewpoint '{name}' (it has: {have}); the page starts at its first"
    first = elements[0]
    if first is wanted:
        return fragment, None
    if not _SIBLING_VIEWPOINTS.fullmatch(fragment, first.start(), wanted.start()):
        return fragment, f"viewpoint '{name}' is not beside the avatar's first viewpoint; the page starts at the first"
    text = wanted.group(0)
    moved = fragment[:wanted.start()].rstrip(" \t") + fragment[wanted.end():].lstrip(" \t").removeprefix("\n")
    indent = fragment[fragment.rfind("\n", 0, first.start()) + 1:first.start()]
    return moved[:first.start()] + text + "\n" + indent + moved[first.start():], None


def _names(element: str, name: str) -> bool:
    return f"DEF='{name}'" in element or f"description='{name}'" in element


def _viewpoints(fragment: str) -> list[tuple[str, str]]:
    return [(d, desc or d) for d, desc in _VIEWPOINT.findall(fragment)]
