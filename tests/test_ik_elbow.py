"""The signing arm's elbow (gsl/signing.step arm_rotations): it hangs low and a little out, continuously, on high targets.

Measured the way a player shows it, by forward kinematics every 1/30 s: the
GSL signs ΚΑΛΗΜΕΡΑ and ΟΧΙ (`step2vrml sign`) and the Dicta-Sign HamNoSys
of the same glosses (`step2vrml notation`, read from ../shared), plus a
sweep of wrist targets from the chest over the shoulder's top. The swivel
is the elbow's angle about the shoulder-wrist line from the lowest point it
could take there, positive toward the hand's own side.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from animkit import state_at
from conftest import SHARED

from step2vrml.avatar.loader import load_avatar
from step2vrml.evaluate import evaluate
from step2vrml.motion.kinematics import world_positions
from step2vrml.notation.lexicon import load_lexicon
from step2vrml.notation.realise import realise
from step2vrml.notation.report import evaluate_script
from step2vrml.sign import gsl_library, sign_text
from step2vrml.step.armik import elbow_pole
from step2vrml.step.parser import parse

FPS = 30.0
BELOW_M = 0.05  # the elbow stays at least this far below the shoulder's height
SWIVEL_DEG = (-10.0, 35.0)  # human range while the hand is raised: from the lowest point, a little out
STEP_DEG = 4.0  # the most the swivel may change between two frames (no flips)
STEP_M = 0.07  # the most the elbow may move between two frames (a fast transition moves it 5 cm)
FLEX_MAX_DEG = 150.0  # a human elbow's flexion


@functools.cache
def humanoid():
    return load_avatar("default")[1][0]


def swivel(s: np.ndarray, e: np.ndarray, w: np.ndarray, out: float) -> float:
    u = (w - s) / np.linalg.norm(w - s)
    low = np.array([0.0, -1.0, 0.0]) - (-u[1]) * u
    low /= np.linalg.norm(low)
    side = np.cross(u, low)
    side *= math.copysign(1.0, float(np.dot(side, [out, 0.0, 0.0])) or 1.0)
    rel = (e - s) - np.dot(e - s, u) * u
    return math.degrees(math.atan2(float(np.dot(rel, side)), float(np.dot(rel, low))))


def flexion(s, e, w) -> float:
    a, b = e - s, w - e
    return math.degrees(math.acos(np.clip(np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b), -1.0, 1.0)))


def arm_frames(anim, side: str = "r"):
    """(shoulder, elbow, wrist) world positions, (n, 3) each, every 1/30 s."""
    h = humanoid()
    names = [h.joint(f"{side}_{p}").name for p in ("shoulder", "elbow", "wrist")]
    rows = []
    for t in np.arange(0.0, anim.duration + 1e-9, 1.0 / FPS):
        pose, _, _ = state_at(anim, t)
        p = world_positions(h, pose)
        rows.append([p[n] for n in names])
    a = np.array(rows)
    return a[:, 0], a[:, 1], a[:, 2]


def elevation(s, w) -> np.ndarray:
    """Degrees the shoulder-wrist line rises above level, per frame."""
    d = w - s
    return np.degrees(np.arcsin(d[:, 1] / np.linalg.norm(d, axis=1)))


def check_arm(s, e, w, out: float = -1.0, below: bool = True) -> None:
    gap = s[:, 1] - e[:, 1]
    assert not below or gap.min() > BELOW_M, f"the elbow comes within {gap.min():.3f} m of the shoulder's height"
    raised = w[:, 1] > s[:, 1] - 0.3  # the hand up at the chest or higher: the swivel is defined
    assert raised.sum() >= 5
    # within 50 degrees of level; steeper, the lowest point would be inside the head and the elbow goes
    # forward instead (the sweep test checks it stays continuous and below the hand there)
    ranged = raised & (elevation(s, w) < 50.0)
    sw = np.array([swivel(a, b, c, out) for a, b, c in zip(s[ranged], e[ranged], w[ranged])])
    assert SWIVEL_DEG[0] <= sw.min() and sw.max() <= SWIVEL_DEG[1], f"swivel {sw.min():.1f}..{sw.max():.1f} degrees"
    high = w[:, 1] > s[:, 1]
    assert np.all(e[high, 1] < w[high, 1]), "the elbow rises above the hand raised over the shoulder"
    moved = np.linalg.norm(np.diff(e, axis=0), axis=1)
    assert moved.max() < STEP_M, f"the elbow jumps {moved.max():.3f} m between frames"
    runs = np.split(np.arange(len(w)), np.flatnonzero(np.diff(ranged.astype(int))) + 1)
    for run in runs:  # frame to frame, within each stretch of raised frames
        if ranged[run[0]] and len(run) > 1:
            step = np.abs(np.diff([swivel(s[i], e[i], w[i], out) for i in run]))
            assert step.max() < STEP_DEG, f"the swivel jumps {step.max():.1f} degrees between frames"
    flex = max(flexion(a, b, c) for a, b, c in zip(s, e, w))
    assert flex < FLEX_MAX_DEG, f"the elbow flexes {flex:.0f} degrees"


@pytest.mark.parametrize("word", ["Καλημέρα", "Όχι"])
def test_gsl_sign_elbow_hangs_low_and_slightly_out(word):
    check_arm(*arm_frames(sign_text(word, humanoid()).animation))


@pytest.mark.parametrize("gloss", ["ΚΑΛΗΜΕΡΑ", "ΟΧΙ"])
def test_hamnosys_sign_elbow_hangs_low_and_slightly_out(gloss):
    lexicon = load_lexicon(SHARED / "sign-notation" / "gsl-dicta-sign-hamnosys.json")
    entry = next(e for e in lexicon.lookup(gloss) if e.sign is not None)
    h = humanoid()
    check_arm(*arm_frames(evaluate_script(realise(entry.sign, h).script, h)))


def test_a_sweep_over_the_shoulder_keeps_the_elbow_down_and_continuous():
    """Wrist targets from the chest up in front of the face to above the shoulder (where even a human's
    elbow rises: its height is then the swivel's, from the lowest it can be), then onto the shoulder's top."""
    h = humanoid()
    sh = np.asarray(h.joint("r_shoulder").center, float)
    angles = np.radians(np.linspace(-40.0, 100.0, 29))  # about the shoulder's X axis, 0 = straight ahead
    targets = [sh + np.array([0.08, 0.22 * math.sin(a), 0.22 * math.cos(a) + 0.05]) for a in angles]
    top = sh + np.array([0.0, 0.06, 0.0])  # the shoulder's top: closer than a human elbow folds
    targets += [targets[-1] + (top - targets[-1]) * f for f in np.linspace(0.1, 1.0, 10)]
    moves = ",\n".join(f"place_at(h, right, position({p[0]:.5f}, {p[1]:.5f}, {p[2]:.5f}), up_back, 0.1)"
                       for p in targets)
    anim = evaluate(parse(f"seq([{moves}]).\n", "<sweep>"), h, library=gsl_library())
    s, e, w = arm_frames(anim)
    check_arm(s[3:], e[3:], w[3:], below=False)  # from the first target on (frame 3 = 0.1 s)
    assert (s[-3:, 1] - e[-3:, 1]).min() > BELOW_M  # a hand on the shoulder's top: the elbow below, in front


def test_the_hanging_pole_is_perpendicular_and_continuous():
    """step/armik.py's elbow_pole (gsl/signing.step's rule): a unit side off the shoulder-wrist line, moving little
    for a little change of the line, forward for a hand straight above and back for one straight below."""
    rng = np.random.default_rng(7)
    for _ in range(200):
        aim = rng.normal(size=3)
        aim[2] = abs(aim[2])  # in front of the shoulder, where hands go
        aim /= np.linalg.norm(aim)
        p = np.array(elbow_pole(-1, *aim))
        assert abs(np.linalg.norm(p) - 1) < 1e-12 and abs(np.dot(p, aim)) < 1e-9
        nudged = aim + 1e-4 * rng.normal(size=3)
        assert np.linalg.norm(np.array(elbow_pole(-1, *(nudged / np.linalg.norm(nudged)))) - p) < 0.01
    assert elbow_pole(-1, 0.0, 1.0, 0.0)[2] > 0.9  # straight up: the elbow forward
    assert elbow_pole(1, 0.0, -1.0, 0.0)[2] < -0.9  # straight down: back


def test_a_target_crossing_the_fold_limit_behind_the_shoulder_moves_the_hand_continuously():
    """The too-near target moves out of the 145-degree sphere continuously, behind the shoulder too."""
    h = humanoid()
    sh = np.asarray(h.joint("r_shoulder").center, float)
    # beside the shoulder, behind it (straight behind, 56 degrees up, the pole turns fast: no hand goes there)
    targets = [sh + np.array([-0.1, y, -0.1]) for y in np.linspace(-0.3, 0.3, 31)]
    moves = ",\n".join(f"place_at(h, right, position({p[0]:.5f}, {p[1]:.5f}, {p[2]:.5f}), up_back, 0.1)"
                       for p in targets)
    anim = evaluate(parse(f"seq([{moves}]).\n", "<behind>"), h, library=gsl_library())
    _, e, w = arm_frames(anim)
    jumps = np.linalg.norm(np.diff(w[3:], axis=0), axis=1)
    assert jumps.max() < 0.03, f"the hand jumps {jumps.max():.3f} m between frames"
    assert np.linalg.norm(np.diff(e[3:], axis=0), axis=1).max() < STEP_M
