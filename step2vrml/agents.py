"""One humanoid, or a cast of named humanoids, in; each one's evaluation state (channel prefix, joint groups, rest body pose) and the humanoid an action's first argument names out.

Semantics (see also avatar/cast.py):
- One humanoid: the first argument of a primitive (`turn(h, ...)`) is not
  looked at, as before: `h`, `humanoid`, the avatar's name or any atom all
  mean the one humanoid, and its channels have no prefix, so a one-humanoid
  compile is the same with or without a name.
- A cast (`-a NAME=AVATAR` twice or more, or `--scene`): the first argument
  names the member (`turn(anna, r_elbow, up, fast)`); `h` and `humanoid`
  name the first member unless a member is called that; any other atom is
  an "unknown humanoid" error with a did-you-mean, at the argument. Each
  member's channels are keyed under `@<name>:` (`@anna:joint:l_elbow`), so
  every member has its own tracks; the evaluator splits them per member.
- The primitives without a humanoid (`wait/1`, `set_tempo/1`, `speak/1`,
  `say/1`) leave the current member as it is. `speak(anna, Text)` in a cast
  captions "anna: Text", so a dialogue's subtitles say who signs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from .avatar.model import Humanoid
from .diagnostics import Span, did_you_mean, fail
from .motion import quat
from .step.syntax import Atom, Term, Var, format_term
from .step.vocabulary import DEFAULT_NAMES

NO_HUMANOID = frozenset({("wait", 1), ("set_tempo", 1), ("speak", 1), ("say", 1)})


@dataclass(eq=False)
class Agent:
    """One humanoid as the evaluator drives it."""

    name: str  # how scripts address it ("h" for a lone humanoid)
    humanoid: Humanoid
    prefix: str  # channel key and track target prefix: "" alone, "@<name>:" in a cast
    body_joints: list  # joints pose_reset returns to rest (not fingers, not below skullbase)
    finger_joints: list
    initial_body_translation: np.ndarray  # (3,) metres: the Humanoid node's translation
    initial_body_rotation: np.ndarray  # (4,) w x y z: the Humanoid node's rotation
    direction_cache: dict = field(default_factory=dict)  # (joint, direction, current rotation) -> target


def make_agents(humanoid: Humanoid | Mapping[str, Humanoid]) -> tuple[dict[str, Agent], bool]:
    """(name -> Agent in cast order, is it a cast)."""
    if isinstance(humanoid, Humanoid):
        return {"h": _agent("h", humanoid, "")}, False
    if not humanoid:
        raise fail("a cast needs at least one humanoid")
    return {name: _agent(name, h, f"@{name}:") for name, h in humanoid.items()}, True


def _agent(name: str, humanoid: Humanoid, prefix: str) -> Agent:
    body, fingers = joint_groups(humanoid)
    axis, angle = humanoid.rotation[:3], humanoid.rotation[3]
    return Agent(name, humanoid, prefix, body, fingers, np.asarray(humanoid.translation, dtype=float),
                 quat.from_axis_angle(axis, angle))


def resolve(agents: dict[str, Agent], is_cast: bool, term: Term, b, span: Span | None) -> Agent:
    """The member an action's first argument names (a lone humanoid: always it)."""
    first = next(iter(agents.values()))
    if not is_cast:
        return first
    term = b.deref(term)
    where = term.span or span
    if isinstance(term, Var):
        from .arguments import unbound

        raise fail(unbound("the humanoid", term), where, hint="name a humanoid of the cast: " + ", ".join(agents))
    name = term.name if isinstance(term, Atom) else format_term(term)
    agent = agents.get(name)
    if agent is not None:
        return agent
    if name in DEFAULT_NAMES:
        return first
    raise fail(f"unknown humanoid '{name}'{did_you_mean(name, agents)}", where,
               hint="the cast: " + ", ".join(agents))


def joint_groups(humanoid: Humanoid) -> tuple[list, list]:
    """(body joints, finger joints): fingers by name; the face is every joint below skullbase."""
    from .actions import is_finger

    skull = humanoid.joint("skullbase")
    face: set[str] = set()
    if skull is not None:
        stack = list(skull.children)
        while stack:
            name = stack.pop()
            face.add(name)
            stack.extend(humanoid.joints[name].children)
    fingers = [j for j in humanoid.joints.values() if is_finger(j)]
    body = [j for j in humanoid.joints.values() if j.name not in face and not is_finger(j)]
    return body, fingers
