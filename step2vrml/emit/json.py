"""An avatar's humanoid and evaluated clips in; the Animation itself as JSON text out (`--format json`).

One clip gives one object; several give `{"clips": [object, ...]}`:

    {"name": "wave", "duration": 2.0,
     "tracks": {"hanim_r_shoulder": {"joint": "r_shoulder", "times": [...],
                                     "rotations": [[x, y, z, angle], ...]}},
     "translation": {"target": "Humanoid", "times": [...], "positions": [[x, y, z], ...]},
     "root_translation": ..., "body_rotation": ...,   (null when absent)
     "captions": [{"start": s, "end": s, "text": "..."}],
     "objects": {"ball": {"target": "step2vrml_object_ball", "times": [...],
                          "positions": [[x, y, z], ...]}},
     "keys_before_reduction": n, "warnings": ["file:line:col: warning: ..."]}

Tracks are keyed by the DEF name the compiled file ROUTEs to (a joint
without one is named `hanim_<name>`, as the other emitters name it). Times
are seconds to 5 decimals, rotations SFRotation to 4, positions metres to 4
(`common.py`). The scene is not needed: only the humanoid's names are.
An object's target is its marker's DEF name as the other emitters give it
when the avatar does not already use that name (they number it then).

A cast (several humanoids, avatar/cast.py) writes each member's tracks under
`"humanoids": {"anna": {"place": {"translation": [x, y, z], "rotation": [x, y, z,
angle]} (the Humanoid node's, where the scene puts it), "tracks": ..., "translation": ..., "root_translation":
..., "body_rotation": ...}, ...}` (keyed by the member's own DEF names,
`anna_l_elbow`), and the clip's own "tracks" is empty.
"""

from __future__ import annotations

import json

from ..avatar.cast import Cast
from ..avatar.model import Humanoid
from ..avatar.scene import Scene
from ..diagnostics import Diagnostic
from ..motion.tracks import Animation, PositionTrack, RotationTrack
from .common import (
    POSITION_DECIMALS, ROTATION_DECIMALS, TIME_DECIMALS, EmitOptions, axis_angles, baked_list,
    id_part, number, numbers,
)

SUFFIX = ".json"


def emit(scene: Scene | None, humanoid: Humanoid | Cast, animations: Animation | list[Animation],
         options: EmitOptions = EmitOptions(), warnings: list[Diagnostic] | None = None) -> str:
    clips = [animation_dict(a, humanoid) for a in baked_list(animations)]
    data = clips[0] if len(clips) == 1 else {"clips": clips}
    if options.info:
        data = {**data, "info": list(options.info)}
    return dumps(data) + "\n"


def dumps(value, indent: int = 0) -> str:
    """JSON with objects one key a line and every list of numbers (a key, a rotation) on one line."""
    pad = "  " * (indent + 1)
    if isinstance(value, dict) and value:
        items = [f"{pad}{json.dumps(k, ensure_ascii=False)}: {dumps(v, indent + 1)}"
                 for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + "  " * indent + "}"
    if isinstance(value, list) and value and not all(_scalar(v) for v in value):
        items = [pad + dumps(v, indent + 1) for v in value]
        return "[\n" + ",\n".join(items) + "\n" + "  " * indent + "]"
    return json.dumps(value, ensure_ascii=False, allow_nan=False, separators=(", ", ": "))


def _scalar(value) -> bool:
    return not isinstance(value, (dict, list)) or (isinstance(value, list) and all(
        not isinstance(v, (dict, list)) for v in value))


def animation_dict(animation: Animation, humanoid: Humanoid | Cast) -> dict:
    """The JSON object of one clip."""
    if isinstance(humanoid, Cast):
        out = animation_dict(animation, humanoid.first)
        out["humanoids"] = {}
        for name, member in humanoid.members.items():
            tracks = animation_dict(animation.cast[name], member)
            place = {"translation": numbers(member.translation, POSITION_DECIMALS),
                     "rotation": numbers(member.rotation, ROTATION_DECIMALS)}
            out["humanoids"][name] = {"place": place, **{k: tracks[k] for k in _HUMANOID_KEYS}}
        return out
    body = humanoid.def_name or f"hanim_{id_part(humanoid.name or 'Humanoid')}"
    tracks = {}
    for name, track in animation.tracks.items():
        joint = humanoid.joints.get(name)
        def_name = (joint.def_name if joint is not None else None) or f"hanim_{id_part(name)}"
        tracks[def_name] = {"joint": name, **_rotations(track)}
    root = humanoid.root
    root_def = (root.def_name or f"hanim_{id_part(root.name)}") if root is not None else None
    return {
        "name": animation.name,
        "duration": number(animation.duration, TIME_DECIMALS),
        "tracks": tracks,
        "translation": _positions(animation.translation, body),
        "root_translation": _positions(animation.root_translation, root_def),
        "body_rotation": ({"target": body, **_rotations(animation.body_rotation)}
                          if animation.body_rotation is not None else None),
        "captions": [{"start": number(c.start, TIME_DECIMALS), "end": number(c.end, TIME_DECIMALS),
                      "text": c.text} for c in animation.captions],
        "objects": {name: _positions(track, f"step2vrml_object_{id_part(name)}")
                    for name, track in animation.objects.items()},
        "keys_before_reduction": int(animation.keys_before_reduction),
        "warnings": [_warning_text(d) for d in animation.warnings],
    }


_HUMANOID_KEYS = ("tracks", "translation", "root_translation", "body_rotation")


def _rotations(track: RotationTrack) -> dict:
    rotations = axis_angles(track.rotations)
    return {"times": numbers(track.times, TIME_DECIMALS),
            "rotations": [numbers(r, ROTATION_DECIMALS) for r in rotations]}


def _positions(track: PositionTrack | None, target: str | None) -> dict | None:
    if track is None:
        return None
    return {"target": target, "times": numbers(track.times, TIME_DECIMALS),
            "positions": [numbers(p, POSITION_DECIMALS) for p in track.positions]}


def _warning_text(diag: Diagnostic) -> str:
    where = f"{diag.span}: " if diag.span is not None else ""
    return f"{where}{diag.severity}: {diag.message}"
