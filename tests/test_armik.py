"""The numeric builtins behind the GSL library: arm_solve/9 (step/armik.py, gsl/signing.step arm_rotations) and finger_rotation/4, thumb_rotation/4 (step/fingers.py, gsl/handshapes.step): the same bits as the former STEP rules on a grid, and located errors on bad arguments."""

from __future__ import annotations

import functools
import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from step2vrml.avatar.loader import load_avatar
from step2vrml.cli import main
from step2vrml.diagnostics import StepError
from step2vrml.motion import quat as Q
from step2vrml.sign import gsl_library
from step2vrml.step import armik
from step2vrml.step.engine import Bindings, Engine
from step2vrml.step.library import combine
from step2vrml.step.parser import parse, parse_term
from step2vrml.step.syntax import Number, Struct

# signing.step's arm_rotations as it was before arm_solve (the lookups of side, shoulder and arm
# vectors taken out as arguments), with its helpers, renamed so the library's do not shadow them
FORMER = """
former_solve(Out, position(SX, SY, SZ), VA, VF, position(TX, TY, TZ), Q, RS, RE, RW) :-
    vector_length(VA, L1), vector_length(VF, L2),
    f_comfortable(vector(TX - SX, TY - SY, TZ - SZ), L1, L2, vector(DX, DY, DZ)),
    D0 is sqrt(DX * DX + DY * DY + DZ * DZ),
    D is min(D0, 0.995 * (L1 + L2)),
    normalize_vector(vector(DX, DY, DZ), vector(UX, UY, UZ)),
    f_elbow_pole(Out, vector(UX, UY, UZ), vector(PX, PY, PZ)),
    A is (L1 * L1 - L2 * L2 + D * D) / (2 * D),
    Hgt is sqrt(max(0.0, L1 * L1 - A * A)),
    EX is A * UX + Hgt * PX, EY is A * UY + Hgt * PY, EZ is A * UZ + Hgt * PZ,
    FX is D * UX - EX, FY is D * UY - EY, FZ is D * UZ - EZ,
    shortest_arc(VA, vector(EX, EY, EZ), RS),
    RS = rotation(RX, RY, RZ, RA),
    RA1 is -RA,
    position_rotation(vector(FX, FY, FZ), rotation(RX, RY, RZ, RA1), FL),
    shortest_arc(VF, FL, RE),
    quat_of(RS, QS), quat_of(RE, QE), quat_of(Q, QQ),
    quat_mul(QS, QE, QA), quat_conj(QA, QI), quat_mul(QI, QQ, QW),
    rotation_of(QW, RW).
f_comfortable(vector(X, Y, Z), L1, L2, vector(X, Y, Z)) :-
    X * X + Y * Y + Z * Z >= L1 * L1 + L2 * L2 - 2 * 0.8192 * L1 * L2, !.
f_comfortable(vector(X, Y, Z), L1, L2, vector(X1, Y1, Z1)) :-
    DMin2 is L1 * L1 + L2 * L2 - 2 * 0.8192 * L1 * L2,
    f_comfort_direction(vector(X, Y, Z), vector(GX, GY, GZ)),
    B is X * GX + Y * GY + Z * GZ,
    T is -B + sqrt(max(0.0, B * B + DMin2 - (X * X + Y * Y + Z * Z))),
    X1 is X + T * GX, Y1 is Y + T * GY, Z1 is Z + T * GZ.
f_comfort_direction(vector(X, Y, Z), G) :-
    X * X + Y * Y + Z * Z > 1.0e-12, !,
    normalize_vector(vector(X, Y, Z), vector(VX, VY, VZ)),
    C is 3.0 * (1.0 + VZ),
    normalize_vector(vector(VX, VY, VZ + C), G).
f_comfort_direction(_, vector(0.0, 0.0, 1.0)).
f_elbow_pole(Out, vector(UX, UY, UZ), P) :-
    f_elbow_low(Out, vector(UX, UY, UZ), vector(LX, LY, LZ)),
    KU is Out * UX, KL is Out * LX,
    OX is Out - KU * UX - KL * LX, OY is -KU * UY - KL * LY, OZ is -KU * UZ - KL * LZ,
    normalize_vector(vector(LX + 0.364 * OX, LY + 0.364 * OY, LZ + 0.364 * OZ), P).
f_elbow_low(Out, vector(UX, UY, UZ), L) :-
    B3 is UY * UY * UY,
    K is -UY + B3 * UZ,
    BX is -K * UX, BY is -1.0 - K * UY, BZ is B3 - K * UZ,
    BX * BX + BY * BY + BZ * BZ > 1.0e-12, !,
    normalize_vector(vector(BX, BY, BZ), L).
f_elbow_low(Out, _, vector(Out, 0.0, 0.0)).
"""
PALMS = ["up_forward", "up_back", "down_back", "side_back", "forward_in", "back_down"]


@pytest.fixture(scope="module")
def engine() -> Engine:
    combined = combine(parse(FORMER, "<former>"), gsl_library())
    return Engine(combined.clauses)


def _bits(term) -> list:
    """Every number of a resolved rotation(...) term, as its exact bits (so -0.0 differs from 0.0)."""
    assert isinstance(term, Struct) and term.functor == "rotation"
    return [struct.pack("<d", float(a.value)) if isinstance(a, Number) else a for a in term.args]


@functools.cache
def _arm(side: str):
    h = load_avatar("default")[1][0]
    s, e, w = (np.asarray(h.joint(f"{side}_{p}").center, float) for p in ("shoulder", "elbow", "wrist"))
    return s, e - s, w - e


def _term(functor: str, xyz) -> str:
    return f"{functor}({', '.join(repr(float(v)) for v in xyz)})"


@pytest.mark.parametrize("side,out", [("r", -1), ("l", 1)])
def test_arm_solve_is_bit_for_bit_the_former_step_rules(engine, side, out):
    """A grid of wrist targets about the shoulder: near it (moved out), in reach, beyond it, behind, above."""
    s, va, vf = _arm(side)
    reach = float(np.linalg.norm(va) + np.linalg.norm(vf))
    grid = np.linspace(-1.1, 1.1, 5) * reach
    targets = [s + np.array([x, y, z]) for x in grid for y in grid for z in grid]
    near = np.linspace(-0.17, 0.17, 4)  # inside the sphere the elbow cannot fold into (radius ~0.18 m)
    targets += [s + np.array([x, y, z]) for x in near for y in near for z in near]
    targets += [s, s + np.array([0.0, 0.06, 0.0]), s + np.array([0.0, 0.0, 1e-7])]
    for k, t in enumerate(targets):
        # the library's palms, and now and then one written out (integers too: `is` keeps them exact)
        palm = "rotation(0, 1, 0, 2)" if k % 7 == 0 else "Q"
        pre = "" if k % 7 == 0 else f"palm({PALMS[k % len(PALMS)]}, {side}, Q), "
        args = f"{out}, {_term('position', s)}, {_term('vector', va)}, {_term('vector', vf)}, {_term('position', t)}"
        assert _run(engine, f"{pre}arm_solve({args}, {palm}, RS, RE, RW)") == \
            _run(engine, f"{pre}former_solve({args}, {palm}, RS, RE, RW)"), (k, t)


def _run(engine: Engine, text: str) -> list:
    goal = parse_term(text)
    b = Bindings()
    assert engine.first(goal, b), text
    return [_bits(b.lookup(name)) for name in ("RS", "RE", "RW")]


def test_arm_rotations_calls_the_builtin(engine):
    """The library's arm_rotations/7 reads the arm and calls arm_solve/9 (a builtin, not a clause)."""
    assert engine.has_predicate("arm_solve", 9) and not engine.clauses_for("arm_solve", 9)
    (clause,) = engine.clauses_for("arm_rotations", 7)
    assert "arm_solve(Out, Shoulder, VA, VF, position(TX, TY, TZ), Q, RS, RE, RW)" in str(clause.body)


def _q(rotation) -> np.ndarray:
    return Q.from_axis_angle(rotation[:3], rotation[3])


targets = st.tuples(*[st.floats(-0.9, 0.9, allow_nan=False)] * 3).map(np.array)


@settings(max_examples=200, deadline=None)
@given(targets, st.sampled_from([("r", -1), ("l", 1)]), st.floats(0.0, 3.0))
def test_arm_solve_puts_the_wrist_on_the_target_or_as_near_as_the_arm_reaches(offset, arm, palm_angle):
    """Forward kinematics of the solve (the shoulder's rotation on the upper arm, the elbow's on top of it on
    the forearm): the wrist lands on the comfortable target within reach (the arm stretched to 99.5 % of
    its length toward it beyond), the elbow bends to the hanging pole's side, the hand ends at the palm."""
    side, out = arm
    s, va, vf = _arm(side)
    palm = (0.0, 1.0, 0.0, palm_angle)
    rs, re, rw = armik.solve(out, s, va, vf, s + offset, palm)
    l1, l2 = float(np.linalg.norm(va)), float(np.linalg.norm(vf))
    goal = np.array(armik.comfortable(*offset, l1, l2))
    d = float(np.linalg.norm(goal))
    if d > armik.REACH * (l1 + l2):
        goal *= armik.REACH * (l1 + l2) / d
    qs, qe = _q(rs), _q(re)
    elbow = Q.rotate(qs, va)
    wrist = elbow + Q.rotate(Q.mul(qs, qe), vf)
    assert np.linalg.norm(wrist - goal) < 1e-9
    aim = goal / np.linalg.norm(goal)
    bend = elbow - np.dot(elbow, aim) * aim
    assert np.linalg.norm(bend) < 1e-9 or np.dot(bend, armik.elbow_pole(out, *aim)) > 0
    assert abs(abs(float(np.dot(Q.mul(Q.mul(qs, qe), _q(rw)), _q(palm)))) - 1.0) < 1e-9


BAD = [
    (("arm_solve(-1, position(0, 0, 0), vector(0, -0.3, 0), vector(0, -0.3, 0), position(0.1, 0, 0.2), "
      "rotation(0, 1, 0, 0))"), "unknown predicate 'arm_solve/6'"),
    (("arm_solve(x, position(0, 0, 0), vector(0, -0.3, 0), vector(0, -0.3, 0), position(0.1, 0, 0.2), "
      "rotation(0, 1, 0, 0), A, B, C)"), "'x' is not a number"),
    (("arm_solve(2, position(0, 0, 0), vector(0, -0.3, 0), vector(0, -0.3, 0), position(0.1, 0, 0.2), "
      "rotation(0, 1, 0, 0), A, B, C)"), "should be the side, 1 or -1, not 2"),
    (("arm_solve(-1, position(0, foo, 0), vector(0, -0.3, 0), vector(0, -0.3, 0), position(0.1, 0, 0.2), "
      "rotation(0, 1, 0, 0), A, B, C)"), "'foo' is not a number"),
    (("arm_solve(-1, point(0, 0, 0), vector(0, -0.3, 0), vector(0, -0.3, 0), position(0.1, 0, 0.2), "
      "rotation(0, 1, 0, 0), A, B, C)"), "should be position(X, Y, Z), not 'point(0, 0, 0)'"),
    (("arm_solve(-1, position(0, 0, 0), vector(0, -0.3, 0), vector(0, -0.3, 0), position(0.1, 0, 0.2), "
      "rotation(0, 1, 0), A, B, C)"), "argument 6 of 'arm_solve(-1, position(0, 0, 0)"),
    (("arm_solve(-1, position(0, 0, 0), vector(0, 0, 0), vector(0, -0.3, 0), position(0.1, 0, 0.2), "
      "rotation(0, 1, 0, 0), A, B, C)"), "the upper arm and the forearm need non-zero lengths"),
    (("arm_solve(-1, position(0, 0, 0), vector(0, -0.3, 0), vector(0, -0.3, 0), position(Z, 0, 0.2), "
      "rotation(0, 1, 0, 0), A, B, C)"), "not bound"),
    (("arm_solve(-1, position(0, 0, 0), vector(0, -0.3, 0), vector(0, -0.3, 0), position(1.0e300, 0, 0), "
      "rotation(0, 1, 0, 0), A, B, C)"), "too far from the shoulder"),
    (("arm_solve(-1, position(0, 0, 0), vector(0, -0.3, 0), vector(0, -0.3, 0), position(10 ** 30, 0, 0), "
      "rotation(0, 1, 0, 0), A, B, C)"), "a number too large"),
]


@pytest.mark.parametrize("goal,message", BAD)
def test_bad_arguments_are_located_errors(tmp_path, capsys, goal, message):
    """Each bad call is one `file:line:col: error:` at the call, exit status 2, no traceback."""
    script = tmp_path / "bad.step"
    script.write_text(f"% a bad arm_solve\nseq([\n    do({goal})\n]).\n", encoding="utf-8")
    rc = main([str(script), "default", "-o", str(tmp_path / "out.wrl")])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert f"{script}:3:8: error:" in err and message in err, err
    assert "Traceback" not in err and not (tmp_path / "out.wrl").exists()


def test_a_degenerate_target_in_the_engine_is_a_step_error(engine):
    with pytest.raises(StepError, match="non-zero lengths"):
        _run(engine, "arm_solve(1, position(0, 0, 0), vector(0, 0, 0), vector(0, 0, 0), position(0, 0, 0), "
                     "rotation(0, 1, 0, 0), RS, RE, RW)")


# handshapes.step's finger and thumb rules as they were before step/fingers.py
FORMER_FINGERS = """
former_finger(S, A, F, rotation(RA, 0.0, RF, Angle)) :-
    RA0 is A * pi / 180, RF0 is S * F * pi / 180,
    Angle is sqrt(RA0 * RA0 + RF0 * RF0),
    Angle > 1.0e-9, !,
    RA is RA0 / Angle, RF is RF0 / Angle.
former_finger(_, _, _, rotation(0.0, 0.0, 1.0, 0.0)).
former_thumb(S, F, AB, rotation(X, Y, Z, Angle)) :-
    FX is -AB * pi / 180, FR is S * F * pi / 180,
    X0 is FX, Y0 is 0.54 * FR, Z0 is 0.84 * FR,
    Angle is sqrt(X0 * X0 + Y0 * Y0 + Z0 * Z0),
    Angle > 1.0e-9, !,
    X is X0 / Angle, Y is Y0 / Angle, Z is Z0 / Angle.
former_thumb(_, _, _, rotation(0.0, 0.0, 1.0, 0.0)).
"""


def _one(engine: Engine, text: str) -> list:
    goal = parse_term(text)
    b = Bindings()
    assert engine.first(goal, b), text
    return _bits(b.lookup("R"))


@pytest.mark.parametrize("new,old", [("finger_rotation", "former_finger"), ("thumb_rotation", "former_thumb")])
def test_finger_and_thumb_rotations_are_bit_for_bit_the_former_rules(new, old):
    """Every side, integer and float degrees (the library's states and spreads, and more), and the rest."""
    engine = Engine(combine(parse(FORMER_FINGERS, "<former>"), []).clauses)
    degrees = [0, 5, 10, 15, 40, 50, 55, 60, 85, 90, 100, 105, -10, 0.0, -0.0, 12.5, 1.0e-9, 179.99]
    for s in (1, -1):
        for x in degrees:
            for y in degrees:
                assert _one(engine, f"{new}({s}, {x!r}, {y!r}, R)") == _one(engine, f"{old}({s}, {x!r}, {y!r}, R)")
    # a bound R: the rest rotation always answers (the rule's second clause), another only when it is the one
    made = "rotation(0.4472135954999579, 0.0, 0.8944271909999159, 0.3902674850578181)"
    for r in ("rotation(0.0, 0.0, 1.0, 0.0)", made, "rotation(0.5, 0.0, 0.5, 1.0)", "rotation(1, 2, 3)"):
        for args in ("1, 0, 0", "1, 10, 20"):
            assert engine.first(parse_term(f"{new}({args}, {r})"), Bindings()) == \
                engine.first(parse_term(f"{old}({args}, {r})"), Bindings()), (args, r)
