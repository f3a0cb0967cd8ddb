"""An avatar, its humanoid and evaluated clips in; a standalone VRML97 (`.wrl`, `#VRML V2.0 utf8`) file's text out.

The avatar keeps its own H-Anim 1.1 PROTOs and DEF `hanim_*` joints (an X3D
avatar is converted and given the standard PROTOs, `convert.py`); the clips
are TimeSensors, OrientationInterpolators, PositionInterpolators and ROUTEs
(`animation_nodes.py`). Numbers are written as `common.py` states.
"""

from __future__ import annotations

from ..avatar.model import Humanoid
from ..avatar.scene import Scene
from ..avatar.vrml_writer import write_vrml_recorded
from ..diagnostics import Diagnostic
from ..motion.tracks import Animation
from .avatar_text import emit_text
from .common import EmitOptions, clip_list

SUFFIX = ".wrl"


def emit(scene: Scene, humanoid: Humanoid, animations: Animation | list[Animation],
         options: EmitOptions = EmitOptions(), warnings: list[Diagnostic] | None = None) -> str:
    """The compiled VRML97 file; losses of a conversion are appended to `warnings`."""
    return emit_text(scene, humanoid, clip_list(animations), options, "vrml97",
                     [] if warnings is None else warnings, _write)


def _write(out: Scene, warnings: list[Diagnostic], watch: frozenset[int]) -> tuple[str, dict]:
    return write_vrml_recorded(out, encoding="vrml97", watch=watch)
