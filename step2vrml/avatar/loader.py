"""An avatar file path or a shipped avatar's short name in, its scene tree and humanoids out.

By extension: .wrl / .wrz / .wrl.gz (VRML97, gzip too) and .x3dv / .x3dvz
(ClassicVRML) go to the VRML reader, .x3d / .x3dz to the X3D XML reader; any
other extension is sniffed from the content (`<` starts XML, `#VRML` / `#X3D`
a VRML-style file). A short name with no extension and no directory (`default`,
`loa1`, ...) names a shipped avatar: the file `hanim_models/<name>.wrl` (or
.x3d, .x3dv, .wrz when there is no .wrl) found through
`step2vrml.resources.data_dir("hanim_models")`. `load_avatar` resolves Inline
nodes (relative to the file, inline.py) before it looks for humanoids, so every
command gets a standalone scene, and a humanoid kept in an inlined file is
found. A missing file (or Inline'd file), or no Humanoid / HAnimHumanoid after
inlining, is a StepError; `load_scene` reads the file as written (the validator
checks that). The scene and humanoids of a file with no Inline node come from
the user's cache (step2vrml/cache.py, keyed by the file's name and bytes) when
it holds them; a file with Inlines is read each time, since what it inlines
(and what --allow-path lets in) would have to be in the key.
"""

from __future__ import annotations

import os
from pathlib import Path

from .. import cache
from ..diagnostics import SOURCES, Span, did_you_mean, fail
from .files import read_file_bytes
from .humanoid import find_humanoids
from .model import Humanoid
from .scene import Scene

VRML_SUFFIXES = (".wrl", ".wrz", ".wrl.gz", ".x3dv", ".x3dvz", ".x3dv.gz")
XML_SUFFIXES = (".x3d", ".x3dz", ".x3d.gz")
# Shipped avatar files, in order of preference when one name has several.
SHIPPED_SUFFIXES = (".wrl", ".x3d", ".x3dv", ".wrz")


def shipped_avatars() -> dict[str, Path]:
    """Short name -> file of each avatar in hanim_models/ (empty when the folder is missing)."""
    from ..resources import data_dir  # noqa: PLC0415 - keeps this module importable without data

    try:
        folder = data_dir("hanim_models")
    except FileNotFoundError:
        return {}
    found: dict[str, Path] = {}
    for suffix in SHIPPED_SUFFIXES:
        for path in sorted(folder.glob(f"*{suffix}")):
            found.setdefault(path.name[: -len(suffix)], path)
    return dict(sorted(found.items()))


def load_avatar(path_or_name: str) -> tuple[Scene, list[Humanoid]]:
    """Read an avatar (a file, or a shipped avatar's short name), resolve its Inlines, find its humanoids.

    Inlines are read only inside the avatar's folder and the `allowed_paths`
    ones (inline.py); the Inlines skipped are warnings in `scene.warnings`.
    """
    path = resolve_avatar(path_or_name)
    data = read_file_bytes(path)
    held = _hand_out(path, data)
    if held is not None:
        return held
    # Cached only for files without Inlines: an inlined file's bytes, and which ones
    # --allow-path lets in, would have to be part of the key.
    scene, humanoids, _inlined = cache.cached("avatar", [str(path), data], lambda: _load_avatar(path),
                                              store=lambda found: not found[2])
    if scene.warnings and str(path) not in SOURCES.texts:  # a hit: let the warnings quote their lines
        SOURCES.add(str(path), data.decode("utf-8", "replace"))
    return scene, humanoids


# Avatars parsed once by a warm process (resident.py) and handed out as they are, only in the
# processes it forks: each child gets the objects once (its copy-on-write pages are its own, so it
# may change them without touching the parent's); the holder itself, a second load in the same
# child (two cast members of one avatar) and a changed file read the avatar as usual.
_HELD: dict[Path, tuple[bytes, Scene, list[Humanoid]]] = {}
_HOLDER = [0]  # the pid of the process that holds them
_GIVEN: dict[int, set[Path]] = {}  # pid -> the held avatars that process has been handed


def hold_avatar(path_or_name: str) -> None:
    """Parse the avatar now; the processes this one forks get these very objects from load_avatar (once each)."""
    path = resolve_avatar(path_or_name)
    _HELD.pop(path, None)  # held again: parsed afresh
    scene, humanoids = load_avatar(path_or_name)
    _HELD[path] = (read_file_bytes(path), scene, humanoids)
    _HOLDER[0] = os.getpid()


def _hand_out(path: Path, data: bytes) -> tuple[Scene, list[Humanoid]] | None:
    held = _HELD.get(path)
    pid = os.getpid()
    if held is None or pid == _HOLDER[0] or held[0] != data:
        return None
    given = _GIVEN.setdefault(pid, set())
    if path in given:
        return None
    given.add(path)
    return held[1], held[2]


def _load_avatar(path: Path) -> tuple[Scene, list[Humanoid], bool]:
    """load_avatar's work, and whether the file had Inlines."""
    scene = load_scene(path)
    inlined = any(node.type == "Inline" for node in scene.nodes())
    if inlined:
        from .inline import resolve_inlines  # noqa: PLC0415 - lazy, like the readers it uses

        scene = resolve_inlines(scene, path.parent)  # its warnings: the reader's about the file, then the Inlines'
    humanoids = find_humanoids(scene)
    if not humanoids:
        skipped = f"; {len(scene.warnings)} Inline(s) were skipped, see below" if scene.warnings else ""
        err = fail(f"'{path}' has no H-Anim humanoid (no Humanoid or HAnimHumanoid node){skipped}",
                   Span(str(path), 1, 1),
                   hint="an avatar must be an H-Anim 1.1 (VRML97) or HAnim 2.0 (X3D) humanoid")
        err.diagnostics.extend(scene.warnings)  # a skipped Inline may be where the humanoid was
        raise err
    return scene, humanoids, inlined


def resolve_avatar(path_or_name: str) -> Path:
    """The file an avatar argument means; a StepError with suggestions when there is none."""
    path = Path(path_or_name)
    try:
        if path.is_file():
            return path
        exists = path.exists()
    except OSError as exc:  # a name the system refuses (too long...): say so, never a traceback
        raise fail(f"cannot read avatar '{path_or_name[:80]}{'...' if len(path_or_name) > 80 else ''}': "
                   f"{exc.strerror or exc}") from None
    shipped = shipped_avatars()
    is_short_name = not path.suffix and len(path.parts) == 1
    if is_short_name and path_or_name in shipped:
        return shipped[path_or_name]
    if exists:
        raise fail(f"avatar '{path_or_name}' is not a file")
    names = ", ".join(shipped) or "none"
    if is_short_name:
        raise fail(f"no avatar named '{path_or_name}'{did_you_mean(path_or_name, shipped)}",
                   hint=f"shipped avatars: {names}; or give a .wrl/.x3d/.x3dv file")
    siblings = _avatar_files(path.parent)
    hint = did_you_mean(path.name, siblings) or did_you_mean(path.stem, shipped)
    raise fail(f"cannot read avatar '{path_or_name}': no such file{hint}", hint=f"shipped avatars: {names}")


def _avatar_files(folder: Path) -> list[str]:
    try:
        return sorted(p.name for p in folder.iterdir()
                      if p.name.lower().endswith(VRML_SUFFIXES + XML_SUFFIXES))
    except OSError:
        return []


# Real avatars hold a few hundred to a few thousand nodes (Humanoid4: 1,524); the byte cap
# (inputs.py) bounds the reader's memory, this bounds what every later stage walks.
MAX_SCENE_NODES = 200_000


def load_scene(path: Path) -> Scene:
    """Parse an avatar file with the reader its extension (or, failing that, its content) calls for;
    a file of more than MAX_SCENE_NODES nodes is refused."""
    scene = _read_scene(path)
    count = 0
    for node in scene.nodes():
        count += 1
        if count > MAX_SCENE_NODES:
            raise fail(f"'{path.name}' holds more than {MAX_SCENE_NODES:,} nodes, far more than any avatar; "
                       f"it is refused", node.span)
    return scene


def _read_scene(path: Path) -> Scene:

    _refuse_non_scene(path)
    name = path.name.lower()
    if name.endswith(VRML_SUFFIXES):
        from .vrml_reader import load_vrml  # noqa: PLC0415 - lazy: lark and the grammar

        return load_vrml(path)
    from .x3d_reader import load_x3d, parse_x3d, read_x3d_bytes  # noqa: PLC0415 - lazy: lxml

    if name.endswith(XML_SUFFIXES):
        return load_x3d(path)
    from .vrml_reader import parse_vrml, read_text  # noqa: PLC0415

    data = read_x3d_bytes(path)
    start = data.lstrip(b"\xef\xbb\xbf \t\r\n")[:5]
    if start.startswith(b"<"):
        return parse_x3d(data, str(path))
    if start.startswith((b"#VRML", b"#X3D")):
        return parse_vrml(read_text(path), str(path))
    raise fail(f"cannot tell what '{path}' is: neither X3D XML nor VRML text",
               Span(str(path), 1, 1), hint="avatar files end in .wrl, .x3d or .x3dv")



def _refuse_non_scene(path: Path) -> None:
    """A StepError that quotes nothing when the file is plainly not VRML or X3D: it may be any file on the machine."""
    from .inline import looks_like_scene  # noqa: PLC0415

    data = read_file_bytes(path)
    if data.strip() and b"\0" not in data[:4096] and not looks_like_scene(data):
        raise fail(f"cannot tell what '{path}' is: neither X3D XML nor VRML text (it starts with neither "
                   "'#VRML', '#X3D' nor '<')", hint="avatar files end in .wrl, .x3d or .x3dv")
