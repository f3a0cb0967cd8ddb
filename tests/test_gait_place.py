"""The gait's vectorised first pass (motion/gaitplace.py) against the per-sample code it replaced, bit for bit.

tests/cases/gait/place_scalar.npz was recorded with the per-sample
`_Solver.place(t)` of motion/gait.py before it was vectorised (commit
2a3d505): eleven gaits with random parameters (walk and run, 1-4 steps,
step lengths and times, elbow angles) on the default, second and loa1
avatars and the corpus's nancy (no foot joints, no vl5), each at 26 random
times and a few of its sample times. For each case it holds those times,
every field place() returned and the SHA-256 of the whole synthesized gait
(times, offsets, each joint's rotations).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from step2vrml.avatar.loader import load_avatar
from step2vrml.motion import gait, gaitplace

RECORDED = np.load(Path(__file__).parent / "cases" / "gait" / "place_scalar.npz")
CORPUS = Path(__file__).resolve().parents[1].parent / "shared" / "hanim-corpus"
CASES = sorted({int(k.split("/")[0]) for k in RECORDED.files})
_loaded: dict = {}


def _case(c: int):
    avatar, kind, step, n, T, elbow, digest = (str(v) for v in RECORDED[f"{c}/case"])
    path = str(CORPUS / "nancy" / "nancy.wrl") if avatar == "nancy" else avatar
    if path not in _loaded:
        _loaded[path] = load_avatar(path)[1][0]
    return _loaded[path], kind, float(step), int(n), float(T), None if elbow == "None" else float(elbow), digest


def _same(name: str, got: np.ndarray, want: np.ndarray) -> None:
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape, name
    # bitwise: NaN where NaN, and -0.0 apart from 0.0
    assert got.tobytes() == want.tobytes(), f"{name}: {np.flatnonzero(got.ravel() != want.ravel())[:5]}"


@pytest.mark.parametrize("c", CASES)
def test_vectorised_place_is_the_per_sample_code_bit_for_bit(c):
    h, kind, step, n, T, elbow, _ = _case(c)
    style = gait.STYLES[kind]
    solver = gait._Solver(h, style, n, step, T, style.elbow if elbow is None else elbow)
    got = gaitplace.place(solver, RECORDED[f"{c}/times"])
    want = {k.split("/", 1)[1]: RECORDED[k] for k in RECORDED.files if k.startswith(f"{c}/")}
    _same("env", got.env, want["env"])
    _same("phase", got.phase, want["phase"])
    _same("pelvis", got.pelvis, want["pelvis"])
    _same("offset", got.offset, want["offset"])
    _same("bent", np.full(len(got.env), np.nan) if got.bent is None else got.bent, want["bent"])
    for side in "lr":
        foot = got.feet[side]
        for field in ("ankle", "pitch", "toe", "planted"):
            _same(f"{side}_{field}", getattr(foot, field), want[f"{side}_{field}"])
        _same(f"{side}_hip", got.hips[side], want[f"{side}_hip"])


@pytest.mark.parametrize("c", CASES)
def test_synthesized_gait_is_the_recorded_one(c):
    h, kind, step, n, T, elbow, digest = _case(c)
    g = gait.synthesize(h, kind, step, n, T, elbow)
    sha = hashlib.sha256()
    sha.update(g.times.tobytes())
    sha.update(g.offsets.tobytes())
    for name, q in g.rotations.items():
        sha.update(name.encode())
        sha.update(q.tobytes())
    assert sha.hexdigest() == digest
