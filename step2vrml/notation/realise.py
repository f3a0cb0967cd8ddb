"""A notation `Sign` (step2vrml.notation.model) and a humanoid in; a readable STEP script for that avatar, the symbols it could not perform and the list of movements out.

The script (`Realisation.script`) is plain STEP in the vocabulary of
stdlib/notation/hamnosys.step (`ham_handshape`, `ham_place`) and
stdlib/gsl/nonmanual.step, one step per line with a comment naming the
HamNoSys symbols it performs; a user can read it, edit it and compile it
with `step2vrml compile` on the same avatar. Wrist targets and hand
rotations are written as numbers computed from this avatar's geometry
(`space.py`): the reference point (the palm's center) goes to the
location's target point, the hand turns so the extended fingers and the
palm face the named directions.

How the parts are performed (timings in paths.DEFAULTS, beats):
- the postures before the first movement are reached in one transition
  from rest; each movement is a path of key poses (`paths.py`), and the
  keys the hand moves on through (`paths.flows`: a circle, an arc, a
  circle repeated on) share one ease over the whole run, written
  `path_part(T, K, N)`, so the hand slows only at the run's two ends;
  at a corner, a reversal or a hold it stops;
  the last posture is held, then the hands go back to rest;
- two-handed signs: the non-dominant (left) hand takes the dominant's
  handshape and its mirrored orientation and location unless the sign
  gives its own (split forms); movements are mirrored left-right under
  `lr_symm`, also in depth / height under `oi_symm` / `ud_symm`, parallel
  otherwise; `outofphase` (alternating) runs the other hand's path
  backwards; hand constellations put the two reference points side by side
  at the pair's location, a small gap apart;
- repetition: "fromstart" performs the items again after a return to their
  start (twice in all; "..._several" three times), "continue" again from
  where they ended, "reverse" there and back;
- non-manual tiers: mouthing -> mouth_open over the sign, eyebrows
  raised/furrowed, head nod/shake/tilt back, eyes closed/blink, body lean;
  anything else is a warning.
Approximations, performed rather than dropped: the hand's reference point
is the palm's center unless the sign names the hand part at the location
(fingertip, middle joint, knuckle, palm, back) and that finger is straight,
when it is that part (a curled finger's part falls back to the palm; the
parts touching in a two-hand constellation are not placed); a between-form (`second_...`) is
performed as its first value; parts of the other arm are taken with that
arm at rest; `specialfingers` give the named digits the base's selected
state and the rest its unselected one, `exempteddigits` swap the named
digits' state; an elliptic arc is an arc bulging that way.
A symbol the realiser cannot perform is a `Problem` naming the symbol and
its position (HamNoSys symbol index or SiGML line); it is left out and the
rest of the sign is performed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..avatar.model import Humanoid
from ..motion import quat
from ..motion.timing import path_part
from . import model as m
from . import paths as P
from . import space
from .postures import Hand, Postures

ELLIPSE = {"h": "l", "v": "u", "ur": "ur", "ul": "ul"}  # SiGML ellipse_direction -> its long axis
NONMANUAL = {  # (tier element, SiGML code) -> the nonmanual.step script taking (H, T) that performs it
    ("eye_brows", "RB"): "brows_raised", ("eye_brows", "FU"): "brows_furrowed",
    ("eye_brows", "DN"): "brows_furrowed",  # brows lowered: the furrowed pose is the one we have
    ("head_movement", "NO"): "head_nod", ("head_movement", "ND"): "head_nod",
    ("head_movement", "SH"): "head_shake", ("head_movement", "NB"): "head_tilt_back",
    ("eye_lids", "CL"): "eyes_closed", ("eye_lids", "BB"): "blink",
    ("body_movement", "TF"): "lean_forward", ("body_movement", "TB"): "lean_back",
}


@dataclass
class Movement:
    """One movement of the performed sign: its symbol label, the hand, start and end in beats."""

    label: str
    hand: str  # "right" / "left"
    start: float
    end: float


@dataclass
class Realisation:
    script: str  # the STEP program: comments, then `action`, then a period
    action: str  # the program's one top-level action (to combine several signs in one script)
    problems: list[m.Problem]  # symbols left out, each named with its position
    movements: list[Movement]
    duration: float  # beats, rest to rest


def _locates(item) -> bool:
    """Does a target motion name a location (its end posture)?"""
    return any(isinstance(i, (m.LocationBodyArm, m.HandConstellation, m.SplitLocation, m.LocationHand))
               for i in item.items)


def _paired(items) -> list:
    """A hand part followed by a body location is that part of the active hand at the location (one posture)."""
    out: list = []
    for item in items:
        if isinstance(item, m.LocationBodyArm) and item.hand is None and out and isinstance(out[-1], m.LocationHand):
            out[-1] = replace(item, hand=out[-1])
        else:
            out.append(item)
    return out


def _axis_angle(q) -> tuple[float, float, float, float]:
    """(x, y, z, angle) of a unit quaternion, the angle in [0, pi] (w >= 0); a null rotation about +Z."""
    w, x, y, z = (float(v) for v in q)
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-12:
        return (0.0, 0.0, 1.0, 0.0)
    return (x / s, y / s, z / s, 2.0 * math.atan2(s, w))



def _num(x: float) -> str:
    s = f"{x:.4f}"
    return "0.0000" if s == "-0.0000" else s


class Realiser(Postures):
    """Walks one sign's model, keeping each hand's state, and writes the script's steps."""

    def __init__(self, humanoid: Humanoid, sign: m.Sign, in_utterance: bool = False) -> None:
        self.h, self.sign = humanoid, sign
        self.in_utterance = in_utterance
        self.body = space.body(humanoid)
        self.w = self.body.width
        self.hands = {"right": Hand("right", space.hand_frame(humanoid, "r"), -1.0),
                      "left": Hand("left", space.hand_frame(humanoid, "l"), 1.0)}
        self.problems: list[m.Problem] = []
        self.steps: list[tuple[float, list[str], str]] = []
        self.movements: list[Movement] = []
        self.clock = 0.0
        self.manual = sign.manual
        self.dominant = "left" if sign.manual.nondominant else "right"
        self.other = "right" if self.dominant == "left" else "left"
        self.two = False

    # ------------------------------------------------------------ steps

    def place(self, hand: Hand, duration: float | str) -> list[str]:
        if hand.point is None:
            hand.point, _, _ = space.surface_point(self.body, None, hand.out)
        q = hand.rotation()
        wrist = hand.frame.wrist_for(hand.point, q, hand.reference)
        pos = ", ".join(_num(v) for v in wrist)
        rot = ", ".join(_num(v) for v in _axis_angle(q))
        written = duration if isinstance(duration, str) else _num(duration)  # a str: a path_part(...) term
        return [f"ham_place(h, {hand.name}, position({pos}), rotation({rot}), {written})"]

    def shape(self, hand: Hand, duration: float, bend: str | None = None) -> list[str]:
        b = hand.bend if bend in (None, "none") else bend
        digits = "" if not hand.digits else ", [" + ", ".join(f"{n}-{v}" for n, v in hand.digits) + "]"
        return [f"ham_handshape(h, {hand.name}, {hand.base}, {hand.thumb}, {b}{digits}, {_num(duration)})"]

    def step(self, duration: float, actions: list[str], comment: str) -> None:
        self.steps.append((duration, actions, comment))
        self.clock += duration

    def active_hands(self) -> list[Hand]:
        return [h for h in (self.hands[self.dominant], self.hands[self.other]) if h.active]

    # ------------------------------------------------------------ motions

    def factor(self, item) -> float:
        f = 0.6 if getattr(item, "fast", False) else 1.6 if getattr(item, "slow", False) else 1.0
        speed = getattr(item, "speed", None)
        try:
            f /= float(speed) if speed else 1.0
        except ValueError:
            pass
        return max(0.1, min(f, 10.0))

    def path_of(self, item, hand: Hand) -> P.Path:
        """The dominant hand's path for a motion item (relative to where it is); postures inside change the state."""
        f = self.factor(item)
        if isinstance(item, m.DirectedMotion):
            v = space.direction(item.direction)
            if v is None:
                self.drop(f"hammove{item.direction}", item)
                return P.Path()
            curve = space.direction(item.curve) if item.curve else None
            if item.curve and curve is None:
                self.drop(f"hamarc{item.curve}", item)
            if curve is None and item.ellipse_direction:  # an elliptic arc: an arc bulging that way
                curve = self.ellipse(item)
            return P.directed(v, item.size, self.w, f"hammove{item.direction}", curve=curve,
                              curve_size=item.curve_size, zigzag=item.zigzag_style, factor=f)
        if isinstance(item, m.CircularMotion):
            axis = space.direction(item.axis)
            if axis is None:
                self.drop(f"hamcircle{item.axis}", item)
                return P.Path()
            ellipse = self.ellipse(item) if item.ellipse_direction else None
            if item.increasing or item.decreasing:
                self.drop("hamincreasing" if item.increasing else "hamdecreasing", item, "performed as a circle")
            return P.circular(axis, item.size, self.w, f"hamcircle{item.axis}", start=item.start, end=item.end,
                              clockplus=item.clockplus, factor=f, ellipse=ellipse)
        if isinstance(item, m.WristMotion):
            if item.motion in ("stircw", "stirccw"):
                axis = hand.fingers if item.motion == "stirccw" else -hand.fingers
                return P.circular(axis, "small", self.w * 0.5, f"ham{item.motion}", factor=f)
            path = P.wrist(item.motion, hand.fingers, space.palm_vector(hand.fingers, hand.palm), item.size,
                           f"ham{item.motion}", f)
            if path is None:
                self.drop(f"ham{item.motion}", item)
                return P.Path()
            return path
        if isinstance(item, m.FingerPlay):
            return P.fingerplay("hamfingerplay", f)
        if isinstance(item, m.NoMotion):
            return P.hold(P.DEFAULTS["move"], "hamnomotion")
        if isinstance(item, m.SeqMotion):
            return self.target(item, hand)
        if isinstance(item, m.ParMotion):
            return self.target(item, hand, parallel=True)
        if isinstance(item, m.RptMotion):
            return self.repeated(item, hand)
        if isinstance(item, m.TgtMotion):
            return self.target(item, hand)
        if isinstance(item, m.SplitMotion):
            return self.path_of(item.dominant, hand)
        if isinstance(item, m.ChangePosture):
            return P.Path()
        if self.posture(item):
            return P.hold(P.DEFAULTS["change"], "change")
        self.drop(type(item).__name__, item, "not a motion")
        return P.Path()

    def ellipse(self, item) -> np.ndarray | None:
        v = space.direction(ELLIPSE.get(item.ellipse_direction, ""))
        if v is None:
            self.drop(f"hamellipse{item.ellipse_direction}", item)
        return v

    def repeated(self, item: m.RptMotion, hand: Hand) -> P.Path:
        once = P.Path()
        for sub in item.items:
            once = once.then(self.path_of(sub, hand))
        once = once.scaled_time(self.factor(item))
        shift = np.zeros(3)
        if item.repetition_baseshift:  # each repetition starts a little further that way
            v = space.direction(item.repetition_baseshift)
            if v is None:
                self.drop(f"repetition_baseshift '{item.repetition_baseshift}'", item)
            else:
                shift = v * 0.5 * P.MOVE_LENGTH * self.w
        out = once
        for rep in (item.repetition, item.second_repetition):
            if rep is None:
                continue
            kind, _, several = rep.partition("_")
            times = 2 if several == "several" else 1
            if kind == "fromstart":
                back = P.toward(shift - once.end, "(return)", P.DEFAULTS["change"])
                for _ in range(times):
                    out = out.then(back).then(once)
            elif kind == "continue":
                for _ in range(times):
                    out = out.then(P.toward(shift, "", P.DEFAULTS["change"])).then(once) if shift.any() \
                        else out.then(once)
            elif kind == "reverse":
                out = out.then(once.reversed_back())
            else:
                self.drop(f"hamrepeat{kind}", item)
        return out

    def target(self, item: m.TgtMotion | m.SeqMotion | m.ParMotion, hand: Hand, parallel: bool = False) -> P.Path:
        """Motions (one after the other, or at once) and postures: the path bent to end at a location they name.

        The location is where the hand arrives, not where the motions start:
        the motions' path is computed from the hand's place before them and
        bent, growing linearly with time, so that it ends there.
        """
        start = None if hand.point is None else hand.point.copy()
        located, parts, aims = False, [], []
        for sub in _paired(item.items):
            if isinstance(sub, (m.LocationBodyArm, m.HandConstellation, m.SplitLocation, m.LocationHand)):
                located = True
            if self.posture(sub) or isinstance(sub, m.ChangePosture):
                continue
            part = self.path_of(sub, hand)
            if parallel and isinstance(sub, m.TgtMotion) and _locates(sub):
                aims.append(part)  # at the same time as a movement: where it ends, not a second movement
            else:
                parts.append(part)
        if parallel and aims and start is not None:
            hand.point = start + aims[0].end  # the movements in parallel are bent to end there
            located = True
            parts = parts or aims[:1]
        if parallel:
            motion = P.par(parts)
        else:
            motion = P.Path()
            for part in parts:
                motion = motion.then(part)
        motion = motion.scaled_time(self.factor(item))
        if not located or start is None or hand.point is None:
            return motion if motion.keys else P.hold(P.DEFAULTS["change"], "change")
        want = hand.point - start
        hand.point = start  # the path is relative to the start; perform() moves the point
        if not motion.keys:
            return P.toward(want, "target", P.DEFAULTS["move"])
        total, t, keys = motion.duration, 0.0, []
        for k in motion.keys:
            t += k.duration
            keys.append(P.replace(k, offset=k.offset + (want - motion.end) * (t / total)))
        return P.Path(tuple(keys))

    def other_path(self, item, path: P.Path) -> P.Path:
        """The non-dominant hand's path for a motion of a two-handed sign."""
        man = self.manual
        if isinstance(item, m.SplitMotion):
            return self.path_of(item.nondominant, self.hands[self.other])
        out = path.mirrored(0)
        if man.oi_symm:
            out = out.mirrored(2)
        if man.ud_symm:
            out = out.mirrored(1)
        if man.outofphase or getattr(item, "alternating", False):
            out = P.Path(tuple(P.replace(k, offset=-k.offset) for k in out.keys))
        return out

    def perform(self, item) -> None:
        dom = self.hands[self.dominant]
        before = {n: (h.base, h.thumb, h.bend, h.digits) for n, h in self.hands.items()}
        path = self.path_of(item, dom)
        plans = {dom.name: path}
        if self.two:
            other = self.hands[self.other]
            other.active = True
            plans[other.name] = self.other_path(item, path)
        n = max((len(p.keys) for p in plans.values()), default=0)
        total = max((p.duration for p in plans.values()), default=0.0)
        if n == 0 or total <= 0:
            return
        starts = {name: self.hands[name].point.copy() for name in plans}
        turns = {name: self.hands[name].turn for name in plans}
        seg_start = {name: self.clock for name in plans}
        timing = _key_timing(plans, n, total)
        lead, steps, now = [], [], self.clock  # lead: handshape changes over the whole movement
        for k, (seconds, written) in enumerate(timing):
            actions, labels = [], []
            for name, p in plans.items():
                hand = self.hands[name]
                if k == 0 and (hand.base, hand.thumb, hand.bend, hand.digits) != before[name]:
                    lead += self.shape(hand, total)
                    actions += lead[-1:]
                if not p.keys:
                    continue
                j = min(len(p.keys) - 1, -(-(k + 1) * len(p.keys) // n) - 1)
                key = p.keys[j]
                hand.point = starts[name] + key.offset
                if key.turn is not None:
                    hand.turn = key.turn if turns[name] is None else quat.mul(key.turn, turns[name])
                actions += self.place(hand, written)
                if key.bend is not None:  # a bending key never flows (paths.flows): its duration is a number
                    actions += self.shape(hand, seconds, key.bend)
                if key.label and (j + 1) * n == (k + 1) * len(p.keys):
                    labels.append(key.label)
                    end = now + seconds
                    self.movements.append(Movement(key.label, name, seg_start[name], end))
                    seg_start[name] = end
            steps.append((seconds, actions, " ".join(dict.fromkeys(labels))))
            now += seconds
        if lead and n > 1:  # the keys in a seq beside the change, so the first key does not wait for it
            steps[0] = (steps[0][0], [a for a in steps[0][1] if a not in lead], steps[0][2])
            keys = [a[0] if len(a) == 1 else "par([" + ", ".join(a) + "])" for _, a, _ in steps]
            comment = " ".join(dict.fromkeys(c for _, _, c in steps if c))
            self.step(now - self.clock, lead + ["seq([" + ",\n              ".join(keys) + "])"], comment)
            return
        for seconds, actions, comment in steps:
            self.step(seconds, actions, comment)

    # ------------------------------------------------------------ the sign

    def start(self) -> None:
        """The first posture, reached from rest in one transition."""
        actions, said = [], []
        for hand in (self.hands[self.dominant], self.hands[self.other]):
            if hand.name == self.dominant or self.two:
                hand.active = True
                actions += self.shape(hand, P.DEFAULTS["transition"]) + self.place(hand, P.DEFAULTS["transition"])
                said.append(hand.describe())
            elif self.in_utterance:  # in a phrase, the hand this sign does not use goes back to rest
                actions.append(f"hand_rest_moving(h, {hand.name})")
                said.append(f"{hand.name}: back to rest")
        self.step(P.DEFAULTS["transition"], actions, "; ".join(said))

    def manual_items(self, manual: m.SignManual) -> None:
        started = False
        for item in _paired(manual.items):
            if isinstance(item, m.SignManual):  # a compound: each part in turn
                self.manual_items(item)
                continue
            if not started and self.posture(item):
                continue
            if not started:
                self.start()
                started = True
            self.perform(item)
        if not started:
            self.start()

    def run(self) -> Realisation:
        man = self.manual
        self.two = bool(man.both_hands or man.lr_symm or man.oi_symm or man.ud_symm)
        if self.two:
            self.hands[self.other].active = True
        self.manual_items(man)
        self.step(P.DEFAULTS["hold"], [f"wait({_num(P.DEFAULTS['hold'])})"], "hold the last posture")
        manual_time = self.clock
        if not self.in_utterance:  # in a phrase the next sign starts from here (co-articulation)
            rest = _num(P.DEFAULTS["rest"])
            self.step(P.DEFAULTS["rest"], [f"pose_reset(h, {rest})", f"finger_reset(h, {rest})"], "back to rest")
        nm = self.nonmanual(manual_time)
        head, action = self.text(nm)
        return Realisation(head + action + ".\n", action, self.problems, self.movements, self.clock)

    def nonmanual(self, duration: float) -> list[str]:
        out: list[str] = []

        def walk(node) -> None:
            if isinstance(node, m.NonManualGroup):
                for sub in node.items:
                    walk(sub)
                return
            if node.kind == "mouth_picture":
                action = "mouth_open"
            else:
                action = NONMANUAL.get((node.kind, node.movement))
            if action is None:
                self.drop(f"{node.kind} '{node.movement or node.picture or ''}'", node,
                          "no non-manual primitive performs it")
            elif action == "blink":
                out.append("blink(h)")
            else:
                out.append(f"{action}(h, {_num(duration)})")

        for group in self.sign.nonmanual:
            walk(group)
        return list(dict.fromkeys(out))

    def text(self, nonmanual: list[str]) -> tuple[str, str]:
        lines = [f"% step2vrml notation: {self.sign.gloss or '(no gloss)'}" + (f" ({self.sign.source})" if self.sign.source else ""),
                 f"% avatar '{self.h.name}': wrist targets and hand rotations computed from its geometry.",
                 "% Timings (beats): " + ", ".join(f"{k} {v:g}" for k, v in P.DEFAULTS.items()) + "."]
        for p in self.problems:
            lines.append(f"% not performed: {p.message}")
        body = []
        for i, (_, actions, comment) in enumerate(self.steps):
            action = actions[0] if len(actions) == 1 else "par([" + ",\n         ".join(actions) + "])"
            comma = "," if i < len(self.steps) - 1 else ""
            body.append(f"    % {comment}\n    {action}{comma}" if comment else f"    {action}{comma}")
        manual = "seq([\n" + "\n".join(body) + "\n])"
        if nonmanual:
            indented = manual.replace("\n", "\n    ")
            program = "par([\n    " + indented + ",\n    % non-manual tiers\n    " + ",\n    ".join(nonmanual) + "\n])"
        else:
            program = manual
        return "\n".join(lines) + "\n", program


def _key_timing(plans: dict[str, P.Path], n: int, total: float) -> list[tuple[float, float | str]]:
    """(beats, the duration as written) of each of a movement's n steps. Each step takes total / n,
    except that the keys of a run through which the hands' paths flow (`paths.flows`: no stop, no
    corner; a hand holding still does not count) share one ease over the run, each written path_part(RunTotal, I, M) (motion.timing), so
    the hand moves on through them. A movement whose moving hands have different key counts keeps a
    stop at every key, as does a single key (written exactly as before)."""
    step = total / n
    votes = []
    for p in plans.values():
        if len(p.keys) == n:
            votes.append(P.flows(p))
        elif p.keys and not P.holds_still(p):  # resampled to n keys it would wait at some: no flow
            votes.append([False] * (n - 1))
    # a join flows when no hand stops there and one moves on through it (a hand still on both sides abstains)
    joins = [False not in vs and True in vs for vs in zip(*votes)]
    out: list[tuple[float, float | str]] = []
    k = 0
    while k < n:
        m = 1
        while k + m < n and joins[k + m - 1]:
            m += 1
        if m == 1:
            out.append((step, step))
        else:
            run = step * m
            for i in range(m):
                a, b = path_part(i, m)
                out.append((run * (b - a), f"path_part({_num(run)}, {i}, {m})"))
        k += m
    return out


def realise(sign: m.Sign, humanoid: Humanoid, *, in_utterance: bool = False) -> Realisation:
    """The STEP script performing `sign` on `humanoid`, the symbols left out and the movements (module docstring).

    `in_utterance`: the sign is one of a phrase (`step2vrml sign --lexicon`): it starts from wherever
    the hands are, a hand it does not use goes back to rest meanwhile (stdlib/gsl/signing.step
    `hand_rest_moving`), and it ends at its held posture, not at rest, so the next sign goes straight on."""
    return Realiser(humanoid, sign, in_utterance).run()
