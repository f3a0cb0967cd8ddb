"""The world beside the timeline: a program's objects and the built-ins a script calls to read and change the simulated state (positions, rotations, the avatar's arm geometry) in, answers and scheduled steps out.

`World` holds the rest of the simulated state, the world objects, with the
built-ins the rule engine calls to read and change the
state at the current action's start time (`World.now`):
- getPosition(Obj, X, Y, Z) / getRotation(Obj, X, Y, Z, R): an object's
  position / rotation (axis-angle); for the humanoid (`humanoid`, `h`, the
  avatar's name, or any atom the program passes as the first argument of a
  primitive or a script call, objects excepted) the body's position and
  rotation at that time;
- setPosition(Obj, X, Y, Z) / setRotation(Obj, X, Y, Z, R): an instant
  change at the current time: a position is a step in a channel (the body's,
  or the object's `object:<name>`, its track in Animation.objects); an
  object's rotation is plain state (nothing draws it);
- geometry of the avatar at rest, in humanoid coordinates:
  get_upperarm_length(H, L) and get_forearm_length(H, L) (left arm; also
  (H, Hand, L) with Hand l/r/left/right), get_shoulder_center(H, Hand,
  position(X,Y,Z)), get_arm_vector(H, Hand, vector(X,Y,Z)) (unit, shoulder
  to wrist), get_upperarm_vector(H, Hand, vector(X,Y,Z)) (shoulder to
  elbow, not unit), get_forearm_vector(H, Hand, vector(X,Y,Z)) (elbow to
  wrist), get_joint_center(H, Joint, position(X,Y,Z)); and
  get_joint_position(H, Joint, position(X,Y,Z)), where the joint is now in
  the world (the pose and the body's transform at the current time).
Objects come from `object(Name, position(X, Y, Z))` facts and `--object`
(which wins).
"""

from __future__ import annotations

import numpy as np

from . import actions
from .arguments import checked_position, number, unbound
from .diagnostics import did_you_mean, fail
from .motion import quat
from .step.engine import Bindings
from .step.library import humanoid_atoms
from .step.syntax import Atom, Number, Struct, Term, Var, format_term
from .step.vocabulary import ARM_ARITIES, ARM_QUERIES, WORLD_BUILTINS
from .channels import OBJECT_PREFIX, POSITION, Channel

HAND_SIDES = {"l": "l", "left": "l", "r": "r", "right": "r"}


class World:
    """World objects and the built-ins that read and change the simulated state (module docstring)."""

    def __init__(self, ev, clauses, groups, objects) -> None:
        self.ev = ev
        self.now = 0.0  # start time of the action whose goal is running
        declared: dict[str, np.ndarray] = {}  # name -> position (3,) metres; --object wins over a fact
        for clause in clauses:
            head = clause.head
            if isinstance(head, Struct) and head.functor == "object" and len(head.args) == 2 \
                    and clause.body == Atom("true") and isinstance(head.args[0], Atom):
                declared[head.args[0].name] = self._position_fact(head.args[1], clause.span)
        for name, xyz in objects.items():
            declared[name] = np.asarray(xyz, dtype=float).reshape(3)
        # positions are timeline channels, so a setPosition is an instant step at its time and is undone
        # like any motion; rotations (setRotation) are only state: nothing draws them
        self.objects: dict[str, Channel] = {
            name: ev.timeline.channel(OBJECT_PREFIX + name, POSITION, pos, OBJECT_PREFIX + name)
            for name, pos in declared.items()}
        self.rotations: dict[str, np.ndarray] = {name: quat.identity() for name in declared}  # (4,) w x y z
        self._arm_answers: dict[tuple, tuple] = {}  # arm_query's terms by (query, side, id(humanoid))
        h = ev.humanoid
        self.humanoid_names = {"humanoid", "h", h.name} | ({h.def_name} if h.def_name else set())
        if ev.is_cast:  # a cast member is addressed by its name only (agents.py)
            self.humanoid_names = {"humanoid", "h"} | set(ev.agents)
        self.humanoid_names |= humanoid_atoms(clauses, groups, ev.combined.scripts) - set(self.objects)

    def _position_fact(self, term, span) -> np.ndarray:
        if isinstance(term, Struct) and term.functor == "position" and len(term.args) == 3:
            return np.array([number(self.ev, a, Bindings(), span, "the object's position")
                             for a in term.args])
        raise fail(f"an object is declared as object(Name, position(X, Y, Z)), not with '{format_term(term)}'",
                   term.span or span)

    def register(self, engine) -> None:
        for (name, arity), fn in self.builtins().items():
            engine.register(name, arity, fn)

    def builtins(self) -> dict:
        out = {key: getattr(self, method) for key, method in WORLD_BUILTINS.items()}
        for name in ARM_QUERIES:
            out.update({(name, arity): self.arm_query(name) for arity in ARM_ARITIES.get(name, (3,))})
        return out

    # ------------------------------------------------------------ objects and the body

    def _which(self, term, b, span, what: str) -> str:
        """The object's name, or '' for the humanoid."""
        term = b.deref(term)
        if isinstance(term, Var):
            raise fail(unbound(f"{what}: the object", term), term.span or span)
        name = term.name if isinstance(term, Atom) else format_term(term)
        if name in self.objects:
            return name
        if name in self.humanoid_names:
            self.ev.select_for(term, b, span)
            return ""
        known = sorted(self.objects) + sorted(self.humanoid_names)
        raise fail(f"{what}: unknown object '{name}'{did_you_mean(name, known)}", term.span or span,
                   hint=f"declare it with object({name}, position(X, Y, Z)). or --object {name}=X,Y,Z")

    def _numbers(self, args, b, span, what: str) -> list[float]:
        return [number(self.ev, a, b, span, what) for a in args]

    @staticmethod
    def _unify(b, pairs) -> bool:
        return all(b.unify(term, Number(float(value))) for term, value in pairs)

    def _position_channel(self, name: str) -> Channel:
        return self.objects[name] if name else actions.body_translation(self.ev)

    def get_position(self, engine, args, b, span):
        name = self._which(args[0], b, span, "getPosition")
        return self._unify(b, zip(args[1:], self._position_channel(name).value_at(self.now)))

    def get_rotation(self, engine, args, b, span):
        name = self._which(args[0], b, span, "getRotation")
        rot = self.rotations[name] if name else actions.body_rotation(self.ev).value_at(self.now)
        axis, angle = quat.to_axis_angle(rot)
        return self._unify(b, zip(args[1:], [*axis, angle]))

    def set_position(self, engine, args, b, span):
        name = self._which(args[0], b, span, "setPosition")
        pos = checked_position(np.array(self._numbers(args[1:], b, span, "setPosition's coordinate")), span)
        self.ev.timeline.schedule(self._position_channel(name), self.now, self.now, pos, span, "setPosition")
        return True

    def set_rotation(self, engine, args, b, span):
        name = self._which(args[0], b, span, "setRotation")
        x, y, z, r = self._numbers(args[1:], b, span, "setRotation's value")
        rot = quat.from_axis_angle((x, y, z), r)
        if name:
            old = self.rotations[name]
            self.rotations[name] = rot
            self.ev.timeline.on_undo(lambda: self.rotations.__setitem__(name, old))
        else:
            self.ev.timeline.schedule(actions.body_rotation(self.ev), self.now, self.now, rot, span, "setRotation")
        return True

    # ------------------------------------------------------------ geometry

    def _joint(self, name: str, span, what: str):
        joint = self.ev.humanoid.joint(name)
        if joint is None:
            raise fail(f"{what} needs the joint '{name}', which the avatar '{self.ev.humanoid.name}' lacks", span)
        return joint

    def _side(self, term, b, span, what: str) -> str:
        term = b.deref(term)
        side = HAND_SIDES.get(term.name) if isinstance(term, Atom) else None
        if side is None:
            raise fail(f"{what}: the hand must be l, r, left or right, not '{format_term(term)}'",
                       term.span or span)
        return side

    def _centers(self, args, b, span, what: str, *parts: str) -> list[np.ndarray]:
        side = self._side(args[1], b, span, what) if len(args) == 3 else "l"
        return [np.asarray(self._joint(f"{side}_{p}", span, what).center, dtype=float) for p in parts]

    @staticmethod
    def _point(functor: str, xyz) -> Struct:
        return Struct(functor, tuple(Number(float(v)) for v in xyz))

    def arm_query(self, name: str):
        """The builtin for one of ARM_QUERIES: (H, [Hand,] Result) from the arm's rest centers."""
        kind, first, second = ARM_QUERIES[name]

        def builtin(engine, args, b, span):
            self.ev.select_for(args[0], b, span)
            side = self._side(args[1], b, span, name) if len(args) == 3 else "l"
            key = (name, side, id(self.ev.humanoid))  # the rest pose never changes: each answer is worked out once
            made = self._arm_answers.get(key)
            if made is None:
                made = self._arm_answers[key] = (answer(side, span), self.ev.humanoid)  # held: its id stays its own
            return b.unify(args[-1], made[0])

        def answer(side: str, span) -> Term:
            a, c = (np.asarray(self._joint(f"{side}_{p}", span, name).center, dtype=float) for p in (first, second))
            if kind == "center":
                return self._point("position", a)
            v = c - a
            length = float(np.linalg.norm(v))
            if kind == "length":
                return Number(length)
            if kind == "unit" and length == 0.0:  # a degenerate avatar: no direction, and no nan out
                raise fail(f"{name}: the avatar's {side}_{first} and {side}_{second} are at the same place, "
                           "so the arm has no direction", span)
            return self._point("vector", v / length if kind == "unit" else v)

        return builtin

    def _named_joint(self, term, b, span, what: str):
        term = b.deref(term)
        if not isinstance(term, Atom):
            raise fail(f"{what}: expected a joint name, not '{format_term(term)}'", term.span or span)
        joint = self.ev.humanoid.joint(term.name)
        if joint is None:
            self.ev.missing_joint(term.name, term.span or span)
            raise fail(f"{what}: the avatar '{self.ev.humanoid.name}' has no joint '{term.name}'", term.span or span)
        return joint

    def joint_center(self, engine, args, b, span):
        self.ev.select_for(args[0], b, span)
        joint = self._named_joint(args[1], b, span, "get_joint_center")
        return b.unify(args[2], self._point("position", joint.center))

    def joint_position(self, engine, args, b, span):
        from .motion.kinematics import chain_from_root, joint_world_position

        self.ev.select_for(args[0], b, span)
        joint = self._named_joint(args[1], b, span, "get_joint_position")
        ev, t = self.ev, self.now
        key_prefix, channels = ev.agent.prefix + "joint:", ev.timeline.channels
        # the chain's joints only (a joint's channel is keyed by its name: actions.joint_channel)
        pose = {name: ch.value_at(t) for name in chain_from_root(ev.humanoid, joint.name)
                if (ch := channels.get(key_prefix + name)) is not None}
        point = joint_world_position(ev.humanoid, pose, joint.name, actions.body_translation(ev).value_at(t),
                                     actions.body_rotation(ev).value_at(t), actions.root_translation(ev).value_at(t))
        return b.unify(args[2], self._point("position", point))
