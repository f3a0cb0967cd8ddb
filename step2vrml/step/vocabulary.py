"""The STEP action vocabulary: primitive actions and composite operators in, one table (name/arity -> argument roles, signature) out.

Both the checker and the evaluator dispatch from this table, so a form is
added in one place. Each argument has a *role*, which says how the argument
is read:

    humanoid       any atom (`h`, `humanoid`, the avatar's name) or a variable
    joint          a joint name of the avatar (1.1 or 2.0 name, or an alias)
    direction      a direction word (`front`, `left_front2`) or rotation(X,Y,Z,Angle)
    move_direction a direction word, position(X,Y,Z) (absolute) or increment(X,Y,Z)
    duration       a speed word (`fast`), a number of beats, time(N, Unit) or path_part(T, K, N)
    action         one action term
    actions        a list of action terms
    body_dirs      a list of body_direction(Joint, Direction) terms (par_turn)
    goal           a goal of the logic meta-language (run by the rule engine)
    count          a non-negative integer (an arithmetic expression is evaluated)
    number         a number (an arithmetic expression is evaluated)
    text           a string, atom or number shown as a caption

A plain list `[A1, ..., An]` written where an action is expected is a
sequence (the original engine's vocabulary); it has no entry here because it
is recognised by its shape, not by a name.
"""

from __future__ import annotations

from dataclasses import dataclass

HUMANOID = "humanoid"
JOINT = "joint"
DIRECTION = "direction"
MOVE_DIRECTION = "move_direction"
DURATION = "duration"
ACTION = "action"
ACTIONS = "actions"
BODY_DIRS = "body_dirs"
GOAL = "goal"
COUNT = "count"
NUMBER = "number"
TEXT = "text"

# Roles whose argument must be known (bound) when the action runs: the
# checker reports a variable there that nothing before it can have bound.
MOTION_ROLES = frozenset({JOINT, DIRECTION, MOVE_DIRECTION, DURATION, COUNT, NUMBER, TEXT, BODY_DIRS})
# Roles that hold nested actions (walked by the checker, evaluated by operators).
ACTION_ROLES = frozenset({ACTION, ACTIONS})


@dataclass(frozen=True)
class Form:
    """One primitive or operator with one arity."""

    name: str
    roles: tuple[str, ...]  # one role per argument, in order
    signature: str  # for messages: "turn(Humanoid, Joint, Direction, Duration)"
    kind: str  # "primitive" (takes time on the timeline) or "operator" (composes actions)
    summary: str  # one line for help texts

    @property
    def arity(self) -> int:
        return len(self.roles)

    @property
    def indicator(self) -> str:
        return f"{self.name}/{self.arity}"


def _form(kind: str, signature: str, roles: tuple[str, ...], summary: str) -> Form:
    name = signature.split("(", 1)[0]
    return Form(name, roles, signature, kind, summary)


_P, _O = "primitive", "operator"
_FORMS: tuple[Form, ...] = (
    _form(_P, "turn(Humanoid, Joint, Direction, Duration)", (HUMANOID, JOINT, DIRECTION, DURATION),
          "rotate a joint so its segment points in a direction (or by a rotation)"),
    _form(_P, "move(Humanoid, Joint, Direction, Duration)", (HUMANOID, JOINT, MOVE_DIRECTION, DURATION),
          "translate HumanoidRoot (other joints cannot be translated)"),
    _form(_P, "move(Humanoid, Direction, Duration)", (HUMANOID, MOVE_DIRECTION, DURATION),
          "move the whole body"),
    _form(_P, "move_body(Humanoid, Direction, Duration)", (HUMANOID, MOVE_DIRECTION, DURATION),
          "move the whole body"),
    _form(_P, "turn_body(Humanoid, Direction, Duration)", (HUMANOID, DIRECTION, DURATION),
          "turn the whole body to face a direction (or to a rotation)"),
    _form(_P, "wait(Duration)", (DURATION,), "do nothing for a while"),
    _form(_P, "set_tempo(BeatsPerMinute)", (NUMBER,), "set the tempo for the actions after it"),
    _form(_P, "pose_reset(Humanoid)", (HUMANOID,), "return the body joints to rest (fast)"),
    _form(_P, "pose_reset(Humanoid, Duration)", (HUMANOID, DURATION), "return the body joints to rest"),
    _form(_P, "finger_pose_reset(Humanoid)", (HUMANOID,), "return the finger joints to rest (fast)"),
    _form(_P, "finger_pose_reset(Humanoid, Duration)", (HUMANOID, DURATION), "return the finger joints to rest"),
    _form(_P, "finger_reset(Humanoid)", (HUMANOID,), "return the finger joints to rest (fast)"),
    _form(_P, "finger_reset(Humanoid, Duration)", (HUMANOID, DURATION), "return the finger joints to rest"),
    _form(_P, "speak(Text)", (TEXT,), "show a caption (takes no time)"),
    _form(_P, "speak(Humanoid, Text)", (HUMANOID, TEXT), "show a caption (takes no time)"),
    _form(_P, "say(Text)", (TEXT,), "show a caption (takes no time)"),
    _form(_P, "say(Humanoid, Text)", (HUMANOID, TEXT), "show a caption (takes no time)"),
    _form(_P, "par_turn(Humanoid, [body_direction(Joint, Direction), ...], Duration)",
          (HUMANOID, BODY_DIRS, DURATION), "turn several joints at once"),
    _form(_P, "gait_walk(Humanoid, StepLength, Steps, StepDuration)", (HUMANOID, NUMBER, COUNT, DURATION),
          "walk Steps steps of StepLength metres, the stance foot planted (leg IK), then stand"),
    _form(_P, "gait_run(Humanoid, StepLength, Steps, StepDuration, ElbowAngle)",
          (HUMANOID, NUMBER, COUNT, DURATION, NUMBER), "run Steps steps of StepLength metres, with flight"),
    _form(_O, "seq([Action, ...])", (ACTIONS,), "one after another"),
    _form(_O, "par([Action, ...])", (ACTIONS,), "all at once; lasts as long as the longest"),
    _form(_O, "parallel([Action, ...])", (ACTIONS,), "all at once (the original engine's name for par)"),
    _form(_O, "choice([Action, ...])", (ACTIONS,), "one of them, picked at random (seeded)"),
    _form(_O, "disjunct([Action, ...])", (ACTIONS,), "the first of them that succeeds"),
    _form(_O, "repeat(Action, Count)", (ACTION, COUNT), "the action Count times"),
    _form(_O, "test(Goal)", (GOAL,), "continue if the goal holds, else fail"),
    _form(_O, "do(Goal)", (GOAL,), "run the goal in the logic meta-language"),
    _form(_O, "if_then_else(Goal, Then, Else)", (GOAL, ACTION, ACTION), "Then if the goal holds, else Else"),
    _form(_O, "until(Action, Goal)", (ACTION, GOAL), "repeat the action while the goal holds"),
)

VOCABULARY: dict[tuple[str, int], Form] = {(f.name, f.arity): f for f in _FORMS}
NAMES: frozenset[str] = frozenset(f.name for f in _FORMS)


def lookup(name: str, arity: int) -> Form | None:
    """The form `name/arity`, or None."""
    return VOCABULARY.get((name, arity))


def forms_named(name: str) -> list[Form]:
    """Every form with this name (any arity), by arity."""
    return sorted((f for f in _FORMS if f.name == name), key=lambda f: f.arity)


def signatures(name: str) -> str:
    """'turn(Humanoid, Joint, Direction, Duration)' (or several, joined by ' or ') for messages."""
    return " or ".join(f.signature for f in forms_named(name))


def indicators() -> list[str]:
    """Every 'name/arity' of the vocabulary, for did-you-mean."""
    return sorted(f.indicator for f in _FORMS)


# ---------------------------------------------------------------- names beside the actions

DEFAULT_NAMES = ("h", "humanoid")  # the humanoid; in a cast the first member, unless a member has the name (agents.py)
# The world built-ins (world_state.py implements them: name/arity -> its World method), which the
# checker counts as defined predicates.
WORLD_BUILTINS = {
    ("getPosition", 4): "get_position", ("getRotation", 5): "get_rotation",
    ("setPosition", 4): "set_position", ("setRotation", 5): "set_rotation",
    ("get_joint_center", 3): "joint_center", ("get_joint_position", 3): "joint_position",
}  # fmt: skip
# arm queries: name -> (result kind, from joint, to joint); the hand is l/r (left when omitted)
ARM_QUERIES = {
    "get_upperarm_length": ("length", "shoulder", "elbow"), "get_forearm_length": ("length", "elbow", "wrist"),
    "get_shoulder_center": ("center", "shoulder", "shoulder"), "get_arm_vector": ("unit", "shoulder", "wrist"),
    "get_upperarm_vector": ("vector", "shoulder", "elbow"), "get_forearm_vector": ("vector", "elbow", "wrist"),
}  # fmt: skip
ARM_ARITIES = {"get_upperarm_length": (2, 3), "get_forearm_length": (2, 3)}
WORLD_PREDICATES: frozenset[tuple[str, int]] = frozenset(WORLD_BUILTINS) | {
    (name, arity) for name in ARM_QUERIES for arity in ARM_ARITIES.get(name, (3,))}
