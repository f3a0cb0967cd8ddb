"""An avatar, its humanoid and evaluated clips in; a standalone X3D ClassicVRML (`.x3dv`, `#X3D V4.0 utf8`) file's text out.

The same scene as the XML flavour (`x3d.py`: HAnim nodes, Immersive profile,
HAnim component), written in the VRML-like syntax.
"""

from __future__ import annotations

from ..avatar.model import Humanoid
from ..avatar.scene import Scene
from ..avatar.vrml_writer import write_vrml_recorded
from ..diagnostics import Diagnostic
from ..motion.tracks import Animation
from .avatar_text import emit_text
from .common import EmitOptions, clip_list

SUFFIX = ".x3dv"


def emit(scene: Scene, humanoid: Humanoid, animations: Animation | list[Animation],
         options: EmitOptions = EmitOptions(), warnings: list[Diagnostic] | None = None) -> str:
    """The compiled ClassicVRML file; losses of a conversion are appended to `warnings`."""
    return emit_text(scene, humanoid, clip_list(animations), options, "x3dv",
                     [] if warnings is None else warnings, _write)


def _write(out: Scene, warnings: list[Diagnostic], watch: frozenset[int]) -> tuple[str, dict]:
    return write_vrml_recorded(out, encoding="x3dv", watch=watch)
