"""Named directions: every name is a unit vector pointing where its words say."""

from __future__ import annotations

import math
from itertools import permutations

import numpy as np
import pytest

from step2vrml.diagnostics import did_you_mean
from step2vrml.motion import directions as D

AXIS = {"left": (1, 0, 0), "right": (-1, 0, 0), "up": (0, 1, 0), "down": (0, -1, 0), "front": (0, 0, 1), "back": (0, 0, -1)}


def _deg(u, v) -> float:
    return math.degrees(math.acos(np.clip(np.dot(u, v) / np.linalg.norm(u) / np.linalg.norm(v), -1, 1)))


@pytest.mark.parametrize(
    "name, expected",
    [
        ("front", (0, 0, 1)),
        ("back", (0, 0, -1)),
        ("left", (1, 0, 0)),
        ("right", (-1, 0, 0)),
        ("up", (0, 1, 0)),
        ("down", (0, -1, 0)),
        ("left_front", (1, 0, 1)),
        ("front_left", (1, 0, 1)),
        ("front_up", (0, 1, 1)),
        ("up_front", (0, 1, 1)),
        ("back_down", (0, -1, -1)),
        ("right_up", (-1, 1, 0)),
        ("left_front_up", (1, 1, 1)),
        ("up_front_left", (1, 1, 1)),
        ("right_back_down", (-1, -1, -1)),
        ("front2", (0, 0, 1)),
    ],
)
def test_direction_values(name, expected):
    e = np.asarray(expected, float)
    assert np.allclose(D.direction(name), e / np.linalg.norm(e), atol=1e-12)


def test_there_are_26_base_directions_all_distinct_and_unit():
    assert len(D.BASE_DIRECTIONS) == 26
    vecs = np.array([D.direction(n) for n in D.BASE_DIRECTIONS])
    assert np.allclose(np.linalg.norm(vecs, axis=1), 1.0)
    assert len({tuple(np.round(v, 9)) for v in vecs}) == 26


def test_every_accepted_name_is_unit_and_listed_once():
    assert len(set(D.DIRECTION_NAMES)) == len(D.DIRECTION_NAMES)
    for name in D.DIRECTION_NAMES:
        v = D.direction(name)
        assert v is not None and math.isclose(np.linalg.norm(v), 1.0), name
        assert D.canonical_direction(name) in D.DIRECTION_NAMES


@pytest.mark.parametrize("name", [n for n in D.BASE_DIRECTIONS if "_" in n])
def test_word_order_does_not_matter_without_suffix(name):
    words = name.split("_")
    for perm in permutations(words):
        other = "_".join(perm)
        assert np.allclose(D.direction(other), D.direction(name))
        assert D.canonical_direction(other) == name


@pytest.mark.parametrize("name", [n for n in D.BASE_DIRECTIONS if "_" in n])
def test_suffix_bisects_first_word_and_combination(name):
    for perm in permutations(name.split("_")):
        v = D.direction("_".join(perm) + "2")
        first, whole = np.array(AXIS[perm[0]], float), D.direction(name)
        half = _deg(first, whole) / 2
        assert math.isclose(_deg(v, first), half, abs_tol=1e-9)
        assert math.isclose(_deg(v, whole), half, abs_tol=1e-9)


@pytest.mark.parametrize(
    "name, start, toward, degrees",
    [
        ("left_front2", "left", "front", 22.5),
        ("front_left2", "front", "left", 22.5),
        ("down_front2", "down", "front", 22.5),
        ("front_down2", "front", "down", 22.5),  # the thesis's walking hip
        ("back_down2", "back", "down", 22.5),
    ],
)
def test_interpolated_angles(name, start, toward, degrees):
    v = D.direction(name)
    assert math.isclose(_deg(v, AXIS[start]), degrees, abs_tol=1e-9)
    assert math.isclose(_deg(v, AXIS[toward]), 90 - degrees, abs_tol=1e-9)


@pytest.mark.parametrize(
    "bad", ["left_right", "front_back2", "up_down", "up_up", "front_front2", "sideways", "", "_", "left_", "left_front_up_down", "Front", "front22", "2"]
)
def test_not_directions(bad):
    assert D.direction(bad) is None
    assert D.canonical_direction(bad) is None


def test_thesis_typo_gets_a_did_you_mean():
    assert "front_back" not in D.DIRECTION_NAMES
    assert did_you_mean("front_back2", D.DIRECTION_NAMES) != ""
    assert did_you_mean("frnt", D.DIRECTION_NAMES) == "; did you mean 'front'?"


@pytest.mark.parametrize(
    "name, canonical",
    [("up_front", "front_up"), ("front_left", "left_front"), ("up_left_front", "left_front_up"),
     ("up_left_front2", "up_left_front2"), ("up_front_left2", "up_left_front2"), ("front2", "front"),
     ("down_front2", "down_front2")],
)
def test_canonical_spelling(name, canonical):
    assert D.canonical_direction(name) == canonical


def test_returned_vectors_are_copies():
    D.direction("front")[2] = 5.0
    assert D.direction("front")[2] == 1.0


def test_move_defaults():
    assert D.MOVE_STEP_M == 0.1 and D.BODY_STEP_M == 0.7
