"""The standard H-Anim 1.1 PROTO declarations (Humanoid, Joint, Segment, Site, Displacer) in, Proto statements out.

A VRML97 file converted from X3D HAnim needs them, since VRML97 has no
built-in H-Anim nodes. The implementations are the reference ones of the
H-Anim 1.1 specification: a Joint or Site is a Transform, a Segment a Group,
the Humanoid a Transform holding its viewpoints and its body; a Displacer
carries data only, so its body is an inert WorldInfo (a PROTO body needs one
node, and `displacers` is never rendered).
"""

from __future__ import annotations

from functools import lru_cache

from ..avatar.scene import Proto

PROTO_TEXT = """#VRML V2.0 utf8
PROTO Humanoid [
  field SFVec3f bboxCenter 0 0 0
  field SFVec3f bboxSize -1 -1 -1
  exposedField SFVec3f center 0 0 0
  exposedField MFNode humanoidBody [ ]
  exposedField MFString info [ ]
  exposedField MFNode joints [ ]
  exposedField SFString name ""
  exposedField SFRotation rotation 0 0 1 0
  exposedField SFVec3f scale 1 1 1
  exposedField SFRotation scaleOrientation 0 0 1 0
  exposedField MFNode segments [ ]
  exposedField MFNode sites [ ]
  exposedField SFVec3f translation 0 0 0
  exposedField SFString version "1.1"
  exposedField MFNode viewpoints [ ]
] {
  Transform {
    bboxCenter IS bboxCenter
    bboxSize IS bboxSize
    center IS center
    rotation IS rotation
    scale IS scale
    scaleOrientation IS scaleOrientation
    translation IS translation
    children [
      Group { children IS viewpoints }
      Group { children IS humanoidBody }
    ]
  }
}
PROTO Joint [
  exposedField SFVec3f center 0 0 0
  exposedField MFNode children [ ]
  exposedField MFFloat llimit [ ]
  exposedField SFRotation limitOrientation 0 0 1 0
  exposedField SFString name ""
  exposedField SFRotation rotation 0 0 1 0
  exposedField SFVec3f scale 1 1 1
  exposedField SFRotation scaleOrientation 0 0 1 0
  exposedField MFInt32 skinCoordIndex [ ]
  exposedField MFFloat skinCoordWeight [ ]
  exposedField MFFloat stiffness [ 0 0 0 ]
  exposedField SFVec3f translation 0 0 0
  exposedField MFFloat ulimit [ ]
] {
  Transform {
    children IS children
    translation IS translation
    rotation IS rotation
    scale IS scale
    scaleOrientation IS scaleOrientation
    center IS center
  }
}
PROTO Segment [
  field SFVec3f bboxCenter 0 0 0
  field SFVec3f bboxSize -1 -1 -1
  exposedField SFVec3f centerOfMass 0 0 0
  exposedField MFNode children [ ]
  exposedField SFNode coord NULL
  exposedField MFNode displacers [ ]
  exposedField SFFloat mass 0
  exposedField MFFloat momentsOfInertia [ 0 0 0 0 0 0 0 0 0 ]
  exposedField SFString name ""
  eventIn MFNode addChildren
  eventIn MFNode removeChildren
] {
  Group {
    addChildren IS addChildren
    bboxCenter IS bboxCenter
    bboxSize IS bboxSize
    children IS children
    removeChildren IS removeChildren
  }
}
PROTO Site [
  eventIn MFNode addChildren
  eventIn MFNode removeChildren
  exposedField MFNode children [ ]
  exposedField SFString name ""
  exposedField SFVec3f center 0 0 0
  exposedField SFRotation rotation 0 0 1 0
  exposedField SFVec3f scale 1 1 1
  exposedField SFRotation scaleOrientation 0 0 1 0
  exposedField SFVec3f translation 0 0 0
] {
  Transform {
    addChildren IS addChildren
    removeChildren IS removeChildren
    children IS children
    center IS center
    rotation IS rotation
    scale IS scale
    scaleOrientation IS scaleOrientation
    translation IS translation
  }
}
PROTO Displacer [
  exposedField MFInt32 coordIndex [ ]
  exposedField MFVec3f displacements [ ]
  exposedField SFString name ""
  exposedField SFFloat weight 0
] {
  WorldInfo { }
}
"""

HANIM11_NAMES = ("Humanoid", "Joint", "Segment", "Site", "Displacer")


@lru_cache(maxsize=1)
def _parsed() -> tuple[Proto, ...]:
    from ..avatar.vrml_reader import parse_vrml

    scene = parse_vrml(PROTO_TEXT, "<H-Anim 1.1 PROTOs>")
    return tuple(st for st in scene.statements if isinstance(st, Proto))


def hanim11_protos(used: set[str]) -> list[Proto]:
    """Fresh copies of the standard PROTOs whose names are in `used`, in declaration order."""
    import copy

    return [copy.deepcopy(p) for p in _parsed() if p.name in used]


def proto_fields() -> dict[str, set[str]]:
    """PROTO name -> the field names it declares."""
    return {p.name: {d.name for d in p.interface} for p in _parsed()}
