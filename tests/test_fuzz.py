"""Fuzz tests: mutated inputs in, for every reader (STEP, VRML, X3D, manifest, SRT); nothing but StepError may come out.

Deterministic (derandomize) and small, so CI runs the same inputs every time;
bench/fuzz.py runs 100,000 of them and prints what it finds.
"""

from __future__ import annotations

import random
import traceback

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fuzzkit import SEEDS, mutate, run_one
from step2vrml.cli import main

FUZZ = settings(max_examples=20, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


@pytest.mark.parametrize("kind", sorted(SEEDS))
@FUZZ
@given(data=st.data())
def test_readers_raise_only_step_errors(kind, data, tmp_path):
    seed = data.draw(st.sampled_from(SEEDS[kind]))
    rng = random.Random(data.draw(st.integers(0, 2**32)))
    mutated = mutate(seed, rng)
    escaped = run_one(kind, mutated, tmp_path)
    assert escaped is None, "".join(traceback.format_exception(escaped)) + f"\ninput: {mutated!r}"


@settings(max_examples=8, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.text(alphabet=st.sampled_from(list("()[],.'\"|-+*/\\ =:;!_xhX019\n")), max_size=60))
def test_compile_of_any_text_exits_0_or_2(text, tmp_path, capsys):
    script = tmp_path / "fuzz.step"
    script.write_text(text, encoding="utf-8")
    status = main([str(script), "default", "-o", str(tmp_path / "out.wrl"), "--max-steps", "20000"])
    err = capsys.readouterr().err
    assert status in (0, 2) and "Traceback" not in err
