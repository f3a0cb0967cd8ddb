"""An avatar, its humanoid and evaluated clips in; a standalone X3D 4.0 XML (`.x3d`) file's text out.

X3D 4.0 DOCTYPE, `profile='Immersive'`, `<component name='HAnim' level='1'/>`;
the humanoid is an HAnimHumanoid with its joints under containerField
`skeleton` and USE copies under `joints` (a VRML97 avatar is converted,
`convert.py`). The file validates against the X3D 4.0 XSD.
"""

from __future__ import annotations

from ..avatar.model import Humanoid
from ..avatar.scene import Scene
from ..avatar.x3d_writer import write_x3d
from ..diagnostics import Diagnostic
from ..motion.tracks import Animation
from .assemble import assemble
from .common import EmitOptions, clip_list

SUFFIX = ".x3d"


def emit(scene: Scene, humanoid: Humanoid, animations: Animation | list[Animation],
         options: EmitOptions = EmitOptions(), warnings: list[Diagnostic] | None = None) -> str:
    """The compiled X3D XML file; losses of a conversion are appended to `warnings`."""
    out = assemble(scene, humanoid, clip_list(animations), options, "x3d",
                   [] if warnings is None else warnings)
    return write_x3d(out)
