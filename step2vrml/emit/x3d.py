"""An avatar, its humanoid and evaluated clips in; a standalone X3D 4.0 XML (`.x3d`) file's text out.

X3D 4.0 DOCTYPE, `profile='Immersive'`, `<component name='HAnim' level='1'/>`;
the humanoid is an HAnimHumanoid with its joints under containerField
`skeleton` and USE copies under `joints` (a VRML97 avatar is converted,
`convert.py`). The file validates against the X3D 4.0 XSD.
"""

from __future__ import annotations

from ..avatar.model import Humanoid
from ..avatar.scene import Scene
from ..avatar.x3d_writer import DOCTYPE, XML_DECLARATION, serialize, written, x3d_element_watched
from ..diagnostics import Diagnostic
from ..motion.tracks import Animation
from .avatar_text import emit_text
from .common import EmitOptions, clip_list

SUFFIX = ".x3d"


def emit(scene: Scene, humanoid: Humanoid, animations: Animation | list[Animation],
         options: EmitOptions = EmitOptions(), warnings: list[Diagnostic] | None = None) -> str:
    """The compiled X3D XML file; losses of a conversion are appended to `warnings`."""
    return emit_text(scene, humanoid, clip_list(animations), options, "x3d",
                     [] if warnings is None else warnings, _write)


def _write(out: Scene, warnings: list[Diagnostic], watch: frozenset[int]) -> tuple[str, dict]:
    """`write_x3d(out)`, and the text of the watched nodes (avatar_text.py)."""
    root, found = x3d_element_watched(out, watch=watch)
    text = f"{XML_DECLARATION}\n{DOCTYPE}\n{serialize(root)}"
    return text, {key: written(el) for key, el in found.items()}
