"""Timeline.schedule_run (a gait's keys scheduled in one go) against one `schedule(..., linear=True)` per key
interval: the same segments in the same order, the same values during evaluation, the same built tracks
and overlap warnings, the same state after a rollback, and the same key-limit error."""

from __future__ import annotations

import numpy as np
import pytest

from step2vrml.diagnostics import StepError
from step2vrml.motion import quat as Q
from step2vrml.motion.reduce import Reduction
from step2vrml.timeline import ROTATION, Timeline


def _keys(n: int, seed: int, t0: float) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    times = t0 + np.cumsum(rng.uniform(0.01, 0.05, n))
    angles = np.cumsum(rng.normal(0.0, 0.02, n))
    return times, np.array([Q.from_axis_angle((1.0, 0.2, 0.0), a) for a in angles])


def _build(bulk: bool, others: list[tuple[float, float, float]], after: list[tuple[float, float, float]],
           rollback: bool = False, max_keys: int = 1_000_000):
    """A timeline with eased turns `others` (start, end, angle) before the run and `after` it, on one channel."""
    tl = Timeline(max_keys=max_keys, reduction=Reduction("mm", 2.0), reaches={"knee": 0.3})
    ch = tl.channel("joint:knee", ROTATION, Q.identity(), "knee")

    def turns(items):
        for start, end, angle in items:
            tl.schedule(ch, start, end, Q.from_axis_angle((1, 0, 0), angle), None, f"turn {angle}")

    turns(others)
    mark = tl.mark()
    times, values = _keys(60, 3, 0.5)
    if bulk:
        tl.schedule_run(ch, times, values, None, "gait")
    else:
        for i in range(1, len(times)):
            tl.schedule(ch, float(times[i - 1]), float(times[i]), values[i], None, "gait", linear=True)
    turns(after)
    seen = [ch.value_at(float(t)) for t in np.linspace(0.0, 3.0, 37)]  # as a getRotation would ask
    if rollback:
        tl.rollback(mark)
    built = tl.build(4.0)
    state = [(s.start, s.end, s.target.tobytes(), s.label, s.linear) for s in ch.segments]
    return state, seen, built


CASES = {
    "alone": ([], []),
    "turns around it": ([(0.0, 0.3, 0.4), (3.0, 3.5, -0.2)], []),
    "a turn inside it, scheduled before": ([(1.0, 1.4, 0.6)], []),
    "a turn inside it, scheduled after": ([], [(1.0, 1.4, 0.6), (1.8, 1.8, 0.1)]),
}


@pytest.mark.parametrize("rollback", [False, True])
@pytest.mark.parametrize("case", sorted(CASES))
def test_schedule_run_is_one_linear_schedule_per_key_interval(case, rollback):
    before, after = CASES[case]
    one = _build(False, before, after, rollback)
    bulk = _build(True, before, after, rollback)
    assert bulk[0] == one[0]
    assert all(np.array_equal(a, b) for a, b in zip(bulk[1], one[1]))
    for name in one[2].rotations:
        for a, b in zip(bulk[2].rotations[name], one[2].rotations[name]):
            assert a.tobytes() == b.tobytes()
    assert sorted(bulk[2].rotations) == sorted(one[2].rotations)
    assert [w.message for w in bulk[2].warnings] == [w.message for w in one[2].warnings]
    assert (bulk[2].keys_before, bulk[2].keys_after) == (one[2].keys_before, one[2].keys_after)
    assert bool(one[2].warnings) == ("inside" in case and not rollback)


def test_schedule_run_stops_at_the_key_limit_like_the_per_segment_path():
    errors = []
    for bulk in (False, True):
        with pytest.raises(StepError) as err:
            _build(bulk, [(0.0, 0.3, 0.4)], [], max_keys=80)
        errors.append(str(err.value))
    assert errors[0] == errors[1] and "more than 80 keyframes" in errors[0]


def test_schedule_run_with_keys_out_of_order_sorts_them_as_schedule_does():
    def state(bulk: bool):
        tl = Timeline()
        ch = tl.channel("joint:knee", ROTATION, Q.identity(), "knee")
        times = np.array([0.0, 0.5, 0.2, 0.9])  # not a gait's, but the channel must stay ordered
        values = np.array([Q.from_axis_angle((1, 0, 0), a) for a in (0.0, 0.1, 0.2, 0.3)])
        if bulk:
            tl.schedule_run(ch, times, values, None, "keys")
        else:
            for i in range(1, len(times)):
                tl.schedule(ch, float(times[i - 1]), float(times[i]), values[i], None, "keys", linear=True)
        return [(s.start, s.end, s.order) for s in ch.segments]

    assert state(True) == state(False)
