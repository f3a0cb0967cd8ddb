"""Gait synthesis: a humanoid's legs at rest and a step length, count and time in, the sampled joint rotations and body offsets of a walk or a run out.

The feet come first. Each foot has plants (where it stands, from when to
when) and swings between them; step k (k = 1..N) puts a foot k*L ahead of
where the body started, the feet alternating from the right, and a last
closing step brings the trailing foot beside the leading one, so the body
advances exactly N*L and stops standing. The run splits its last step into
shortening strides (0.6 L, 0.4 L) over which the body's speed and the arms'
swing ease down to a stop, the elbows unbending later, as a runner brakes. A planted foot rolls over its heel
after it lands (heel strike) and over the ball of the foot (or its tip,
without a toe joint) before it lifts (toe-off), the toes staying on the
ground; in the air the foot's lowest point follows a clearance bump. The body
(the Humanoid node) moves at the walking speed between a constant-
acceleration start and a constant-deceleration (walk) or eased (run) stop; its height is the highest the legs allow
(each hip within reach of its ankle with a little knee flexion, the two-link
leg of the avatar's own thigh and shank), so the hips drop where the legs
spread, and in the run a stance compression lowers it further. The legs
are then solved by inverse kinematics (knee hinge about the hip's X axis,
the thigh turned the shortest way onto the hip-ankle line, the foot set to
its pitch), so the planted ankle stays where it was put. Pelvis rotation and
list, a lateral sway, the trunk's lean and the arms' counter-swing (with a
bent elbow; the run's forearms about 90 degrees forward) ride on top.
Every stage runs on all samples at once: the first pass (feet, hips,
height, pelvis, body offset) is motion/gaitplace.py, the IK and arms here.

Conventions: humanoid coordinates (+Z front, +Y up, +X the humanoid's left),
metres, seconds from the gait's start; rotations are local H-Anim joint
rotations, (4,) w x y z. Positive rotation about +X turns a segment that
hangs down toward the back: knee flexion is positive, hip flexion and the
forward arm swing negative.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from ..avatar.extent import foot_joints, segment_points, sole_height
from ..avatar.model import Humanoid
from ..diagnostics import fail
from . import quat
from .gaitplace import Placed, libm, place, pymax, rx

SAMPLE_RATE = 40.0  # samples per second before key reduction
X = np.array([1.0, 0.0, 0.0])
MAX_STEPS = 10_000


@dataclass(frozen=True)
class Style:
    """The numbers of one gait; times are fractions of the step time T, angles radians."""

    stance: float  # how long a foot is planted (walk > 1: double support; run < 1: flight)
    rise: float  # heel rise before the toe leaves
    roll: float  # heel rocker after the heel strikes
    heel_strike: float  # toe-up pitch at heel strike
    toe_off: float  # heel-up pitch when the toe leaves
    clearance: float  # peak lift of the swinging foot's lowest point, times the leg length
    behind: float  # how far behind the landing foot the body is at heel strike, times L
    knee: float  # knee flexion (from rest) the height rule leaves in a stance leg
    compression: float  # extra drop in mid-stance, times the leg length (the run's bounce)
    yaw: float  # pelvis rotation amplitude
    list_: float  # pelvis drop on the swing side
    sway: float  # lateral body shift toward the stance foot, times the hip width
    lean: float  # trunk lean forward (vl5)
    arm: float  # shoulder swing amplitude
    elbow: float  # elbow flexion at rest of the swing (forward, positive)
    elbow_swing: float  # extra flexion as the arm swings forward
    smooth: float  # the body's height is smoothed over +- twice this many step times
    # metres a planted foot stands above the floor: the run's keys are sparse and the player's
    # interpolation between them dips the rolling sole a few mm (measured 3-4 mm); 5 mm keeps it above
    hover: float = 0.0
    # the last step split into shortening strides (fractions of L, summing to 1) over which the body
    # eases from its speed to a stop: a runner brakes over a couple of strides, not in one step
    slowdown: tuple[float, ...] = ()


WALK = Style(stance=1.2, rise=0.3, roll=0.15, heel_strike=math.radians(12), toe_off=math.radians(40),
             clearance=0.07, behind=0.5, knee=math.radians(1), compression=0.0, yaw=math.radians(7),
             list_=math.radians(3), sway=0.12, lean=math.radians(2), arm=math.radians(24),
             elbow=math.radians(15), elbow_swing=math.radians(12), smooth=0.1)
RUN = Style(stance=0.7, rise=0.2, roll=0.08, heel_strike=math.radians(6), toe_off=math.radians(30),
            clearance=0.22, behind=0.3, knee=math.radians(8), compression=0.03, yaw=math.radians(7),
            list_=math.radians(2), sway=0.06, lean=math.radians(8), arm=math.radians(30),
            elbow=math.radians(90), elbow_swing=math.radians(10), smooth=0.04, hover=0.005,
            slowdown=(0.6, 0.4))
STYLES = {"walk": WALK, "run": RUN}


@dataclass(frozen=True, eq=False)
class Leg:
    """One leg at rest (humanoid coordinates) and the floor points its foot rolls over."""

    hip: str  # joint `name`s
    knee: str
    ankle: str
    toe: str | None  # the toe joint (l_metatarsal), or None: the foot is rigid
    hip_c: np.ndarray  # (3,) rest centers
    knee_c: np.ndarray
    ankle_c: np.ndarray
    heel: np.ndarray  # (3,) floor point the heel lands on
    ball: np.ndarray  # (3,) floor point the foot rolls over at toe-off (under the toe joint, or the tip)
    tip: np.ndarray  # (3,) floor point at the front of the foot
    toe_c: np.ndarray | None  # (3,) toe joint center
    sole: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))  # (n, 3) rest skin points of the
    # foot behind the toe joint that lie near the floor: a toe-off keeps them all above it

    def reach(self, knee: float) -> float:
        """Hip-to-ankle distance with the knee flexed by `knee` radians from rest."""
        return float(np.linalg.norm(self.leg_vector(knee)))

    def leg_vector(self, knee: float) -> np.ndarray:
        shank = _turn_x(self.ankle_c - self.knee_c, knee)
        return (self.knee_c - self.hip_c) + shank

    def leg_vectors(self, knees: np.ndarray) -> np.ndarray:
        """(n, 3) hip-to-ankle vectors for (n,) knee flexions (radians from rest)."""
        v = self.ankle_c - self.knee_c
        c, s = np.cos(knees), np.sin(knees)
        shank = np.column_stack([np.full(len(knees), v[0]), c * v[1] - s * v[2], s * v[1] + c * v[2]])
        return (self.knee_c - self.hip_c) + shank


@dataclass(frozen=True, eq=False)
class Plant:
    """A foot on the ground: z offset from where it stood at rest, from `land` to `lift` seconds."""

    z: float
    land: float  # -inf: standing there from the start
    lift: float  # +inf: stays to the end


@dataclass(frozen=True, eq=False)
class Gait:
    """Sampled gait, before it is put on a timeline."""

    times: np.ndarray  # (n,) seconds from the gait's start
    rotations: dict[str, np.ndarray]  # joint `name` -> (n, 4) w x y z local rotations
    offsets: np.ndarray  # (n, 3) body offset in the body's own frame at the start, metres
    duration: float  # seconds


# ---------------------------------------------------------------- the avatar's legs


def _need(humanoid: Humanoid, name: str, what: str):
    joint = humanoid.joint(name)
    if joint is None:
        raise fail(f"{what} needs the joint '{name}', which the avatar '{humanoid.name}' lacks")
    return joint


def legs(humanoid: Humanoid, what: str = "the gait") -> dict[str, Leg]:
    """The two legs, 'l' and 'r', with floor points from the feet's skin (or estimated from the leg)."""
    skins: dict = {}  # segment name -> its points: the feet are read once, not once per question
    floor = sole_height(humanoid, skins)
    out = {}
    for side in "lr":
        hip, knee, ankle = (_need(humanoid, f"{side}_{n}", what) for n in ("hip", "knee", "ankle"))
        toe = humanoid.joint(f"{side}_metatarsal")
        a = np.asarray(ankle.center, float)
        pts = segment_points(humanoid, foot_joints(humanoid, side), skins)
        toes = set(foot_joints_below(humanoid, toe.name)) if toe is not None else set()
        rigid = segment_points(humanoid, [j for j in foot_joints(humanoid, side) if j not in toes], skins)
        sole = rigid[rigid[:, 1] < floor + 0.02] if len(rigid) else rigid
        leg_len = float(hip.center[1]) - floor
        if len(pts):
            heel_z, tip_z = float(pts[:, 2].min()), float(pts[:, 2].max())
        else:
            heel_z = float(a[2]) - 0.07 * leg_len
            tip_z = heel_z + 0.28 * leg_len
        heel_z += 0.04 * (tip_z - heel_z)  # the rounded heel lands a little in front of its back
        toe_c = np.asarray(toe.center, float) if toe is not None else None
        ball_z = float(toe_c[2]) if toe_c is not None else tip_z
        out[side] = Leg(hip.name, knee.name, ankle.name, toe.name if toe else None,
                        np.asarray(hip.center, float), np.asarray(knee.center, float), a,
                        np.array([a[0], floor, heel_z]), np.array([a[0], floor, ball_z]),
                        np.array([a[0], floor, tip_z]), toe_c, sole)
    return out


def foot_joints_below(humanoid: Humanoid, name: str) -> list[str]:
    """`name` and every joint below it."""
    out, stack = [], [name]
    while stack:
        joint = stack.pop()
        out.append(joint)
        stack.extend(humanoid.joints[joint].children)
    return out


# ---------------------------------------------------------------- the feet


def _rx_rows(angles: np.ndarray) -> np.ndarray:
    """(n, 4) turns about +X by (n,) angles (numpy's cos and sin): the gait's IK runs on all samples at once."""
    half = 0.5 * angles
    zero = np.zeros(len(angles))
    return np.column_stack([np.cos(half), np.sin(half), zero, zero])


def _turn_x(v: np.ndarray, angle: float) -> np.ndarray:
    """v turned about +X by angle (y toward z)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([v[0], c * v[1] - s * v[2], s * v[1] + c * v[2]])


def footsteps(n: int, step: float, style: Style) -> list[float]:
    """Where step k = 1..m lands (z, metres): k * L, the last one split into the style's shortening strides.

    The strides end at n * L whatever the split, so the body still advances
    N x L; a single step is not split (there is no speed to brake from).
    """
    zs = [k * step for k in range(1, n + 1)]
    if n >= 2 and style.slowdown:
        base = (n - 1) * step
        zs = zs[:-1] + [base + step * f for f in itertools.accumulate(style.slowdown)]
        zs[-1] = n * step
    return zs


def plants(n: int, step: float, T: float, style: Style) -> tuple[dict[str, list[Plant]], float, float]:
    """Each foot's plants, the first landing time and the last landing time."""
    swing = (2.0 - style.stance) * T
    first = style.rise * T + swing
    zsteps = footsteps(n, step, style)
    m = len(zsteps)
    out: dict[str, list[Plant]] = {"l": [], "r": []}
    lands = {"l": -math.inf, "r": -math.inf}
    zs = {"l": 0.0, "r": 0.0}
    for k in range(1, m + 2):
        side = "r" if k % 2 else "l"
        land = first + (k - 1) * T
        out[side].append(Plant(zs[side], lands[side], land - swing))
        lands[side], zs[side] = land, zsteps[min(k, m) - 1]
    for side in "lr":
        out[side].append(Plant(zs[side], lands[side], math.inf))
    return out, first, first + m * T


# ---------------------------------------------------------------- the body


def slowdown_start(n: int, step: float, T: float, first: float, end: float, style: Style) -> float:
    """When the eased stop begins: the steady line v (t - tau0) plus v (end - start) / 2 reaches N*L."""
    tau0 = first - T + style.behind * T
    return 2.0 * (n * T + tau0) - end


class _Solver:
    """The gait's numbers for one avatar and the per-sample work on them: the first pass (gaitplace.place),
    leg IK and arms (solve_all), every sample at once."""

    def __init__(self, humanoid: Humanoid, style: Style, n: int, step: float, T: float, elbow: float,
                 the_legs: dict[str, Leg] | None = None) -> None:
        self.h, self.style, self.n, self.step, self.T = humanoid, style, n, step, T
        self.legs = legs(humanoid) if the_legs is None else the_legs
        self.plants, self.first, self.last = plants(n, step, T, style)
        self.end = self.last + 0.5 * T  # = duration(...)
        self.stop = slowdown_start(n, step, T, self.first, self.end, style) if style.slowdown and n >= 2 else None
        self.leg_len = float(np.mean([lg.hip_c[1] - lg.heel[1] for lg in self.legs.values()]))
        self.elbow = elbow
        self.sac = humanoid.joint("sacroiliac")
        self.hip_width = float(abs(self.legs["l"].hip_c[0] - self.legs["r"].hip_c[0]))
        # knee angle -> reach, for the inverse (reach decreases as the knee flexes from straight)
        self.table = {s: self._table(leg) for s, leg in self.legs.items()}
        self.reach = {s: leg.reach(self.table[s][0][0] + style.knee) for s, leg in self.legs.items()}

    @staticmethod
    def _table(leg: Leg) -> tuple[np.ndarray, np.ndarray]:
        ks = np.radians(np.linspace(-40.0, 150.0, 381))
        v = leg.leg_vectors(ks)
        ds = np.sqrt(np.sum(v * v, axis=1))
        i = int(np.argmax(ds))  # straight: the most a leg reaches; flex only from there on
        return ks[i:], ds[i:]

    def knee_for(self, side: str, d: np.ndarray) -> np.ndarray:
        """Knee flexions (radians) that put the ankles at hip distances d (metres), from the table."""
        ks, ds = self.table[side]
        return np.interp(d, ds[::-1], ks[::-1])

    def solve_all(self, placed: Placed, heights: np.ndarray) -> dict[str, np.ndarray]:
        """The second pass for every sample at once: joint `name` -> (n, 4) rotations, the body at `heights`."""
        pelvis = placed.pelvis
        offsets = np.column_stack([placed.offset[:, 0], heights, placed.offset[:, 2]])
        rots: dict[str, np.ndarray] = {self.sac.name: pelvis} if self.sac is not None else {}
        for side, leg in self.legs.items():
            foot = placed.feet[side]
            rots.update(self._leg(side, leg, placed.hips[side], foot.ankle - offsets, foot.pitch, foot.toe, pelvis))
        rots.update(self._arms(placed))
        return rots

    def _leg(self, side, leg: Leg, hip, ankle, pitch, toe, pelvis) -> dict[str, np.ndarray]:
        """One leg's rotations for all samples: hip, ankle (n, 3), pitch and toe (n,) radians, pelvis (n, 4)."""
        w = ankle - hip
        knee = self.knee_for(side, np.sqrt(np.sum(w * w, axis=1)))
        thigh = quat.between_rows(leg.leg_vectors(knee), w)
        rx_knee = _rx_rows(knee)
        shank = quat.mul(thigh, rx_knee)
        out = {leg.hip: quat.mul(quat.conj(pelvis), thigh), leg.knee: rx_knee,
               leg.ankle: quat.mul(quat.conj(shank), _rx_rows(pitch))}
        if leg.toe is not None:
            out[leg.toe] = _rx_rows(toe)
        return out

    def _arms(self, placed: Placed) -> dict[str, np.ndarray]:
        """Shoulder swing and elbow flexion (while braking, `placed.bent` of the held elbow angle), trunk lean."""
        s, h, env = self.style, self.h, placed.env
        out = {}
        swing = s.arm * env * libm(math.cos, placed.phase)  # the left arm forward when the right foot is
        braking = None if placed.bent is None else ~np.isnan(placed.bent)
        for side, sign in (("l", 1.0), ("r", -1.0)):
            shoulder, elbow = h.joint(f"{side}_shoulder"), h.joint(f"{side}_elbow")
            forward = sign * swing
            if shoulder is not None:
                out[shoulder.name] = rx(-forward)
            if elbow is not None:
                extra = s.elbow_swing * pymax(0.0, forward) / max(s.arm, 1e-9)
                bend = env * (self.elbow + extra)
                if braking is not None:
                    bend = np.where(braking, placed.bent * self.elbow + env * extra, bend)
                out[elbow.name] = rx(-bend)
        spine = h.joint("vl5")
        if spine is not None:
            out[spine.name] = rx(s.lean * env)
        return out


def duration(kind: str, n: int, step_time: float) -> float:
    """Seconds the gait of n steps takes: the first step's weight shift and swing, n steps, the settling."""
    style = STYLES[kind]
    _, _, last = plants(n, 1.0, step_time, style)
    return last + 0.5 * step_time


def synthesize(humanoid: Humanoid, kind: str, step: float, n: int, step_time: float,
               elbow: float | None = None, the_legs: dict[str, Leg] | None = None) -> Gait:
    """The gait `kind` ('walk' or 'run') of n steps of `step` metres, `step_time` seconds each.

    `elbow` is the elbows' forward flexion in radians (None: the style's);
    `the_legs` is `legs(humanoid)` when the caller has it already.
    """
    style = STYLES[kind]
    if not (0 < n <= MAX_STEPS):
        raise ValueError(f"the step count must be 1..{MAX_STEPS}")
    solver = _Solver(humanoid, style, n, step, step_time, style.elbow if elbow is None else elbow, the_legs)
    count = max(2, int(math.ceil(solver.end * SAMPLE_RATE)) + 1)
    times = np.linspace(0.0, solver.end, count)
    placed = place(solver, times)
    heights = smooth_below(placed.offset[:, 1], max(1, round(style.smooth * step_time * SAMPLE_RATE)))
    rotations = {name: quat.same_hemisphere(qs) for name, qs in solver.solve_all(placed, heights).items()}
    offsets = np.column_stack([placed.offset[:, 0], heights, placed.offset[:, 2]])
    return Gait(times, rotations, offsets, solver.end)


def smooth_below(y: np.ndarray, w: int) -> np.ndarray:
    """A smooth curve never above y: the moving minimum over +-2w samples, then two moving averages over +-w.

    The averages reach at most 2w samples away, and every value they take
    near i is a minimum over a window holding i, so the result is <= y[i]:
    the legs still reach, and the body's rises and falls are spread out
    instead of jumping where a foot lifts.
    """
    def padded(v: np.ndarray, k: int) -> np.ndarray:
        return np.concatenate([np.full(k, v[0]), v, np.full(k, v[-1])])

    n = len(y)
    pad = padded(y, 2 * w)
    low = np.lib.stride_tricks.sliding_window_view(pad, 4 * w + 1)[:n].min(axis=1)  # each window's minimum
    kernel = np.ones(2 * w + 1) / (2 * w + 1)
    for _ in range(2):
        low = np.convolve(padded(low, w), kernel, mode="valid")
    return np.minimum(low, y)
