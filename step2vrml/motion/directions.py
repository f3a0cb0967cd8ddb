"""Named STEP directions (`front`, `left_front_up`, `front_down2`, ...) in, unit vectors in the humanoid frame out.

The humanoid frame (H-Anim, thesis 2.3.1.1): front +Z, back -Z, left +X,
right -X, up +Y, down -Y. A name is one to three of these words joined by `_`,
at most one per axis, in any order; a combination is the normalised sum of
its words (`left_front` = (1, 0, 1)/sqrt 2). That gives 6 + 12 + 8 = 26 base
directions. A trailing `2` interpolates (thesis: `left_front2` lies between
`left` and `left_front`): `W1_..._Wk2` is the bisector of the first word W1
and the whole combination, so word order matters only with the suffix
(`front_down2` is 22.5 degrees below front, `down_front2` 22.5 degrees in
front of down); a single word with the suffix (`front2`) is that word.
Contradictory names (`left_right`, the thesis typo `front_back2`) are unknown,
so the checker can report them with a did-you-mean.
"""

from __future__ import annotations

from itertools import combinations, permutations, product

import numpy as np

from ..diagnostics import did_you_mean

WORDS: dict[str, tuple[float, float, float]] = {
    "left": (1.0, 0.0, 0.0),
    "right": (-1.0, 0.0, 0.0),
    "up": (0.0, 1.0, 0.0),
    "down": (0.0, -1.0, 0.0),
    "front": (0.0, 0.0, 1.0),
    "back": (0.0, 0.0, -1.0),
}
# Canonical word order, the thesis's own spelling: side, then depth, then height
# (`left_front`, `front_up`, `back_down`, `left_front_up`).
_AXES: tuple[tuple[str, str], ...] = (("left", "right"), ("front", "back"), ("up", "down"))
_AXIS_OF = {w: i for i, pair in enumerate(_AXES) for w in pair}

# Default lengths of a `move` with a named direction (no position/increment given).
MOVE_STEP_M = 0.1  # a body part (hand, head): a small, clearly visible displacement
BODY_STEP_M = 0.7  # the whole body (`move_body(H, front, fast)`): the thesis's walking step, 2.4.1


def _words(base: str) -> list[str] | None:
    """The words of a suffix-free name, or None if it is not a valid combination."""
    words = base.split("_")
    if not 1 <= len(words) <= 3 or any(w not in WORDS for w in words):
        return None
    if len({_AXIS_OF[w] for w in words}) != len(words):
        return None  # two words on one axis: repeated (`up_up`) or contradictory (`left_right`)
    return words


def _sum_direction(words: list[str]) -> np.ndarray:
    v = np.sum([WORDS[w] for w in words], axis=0)
    return v / np.linalg.norm(v)


def _compute(name: str) -> np.ndarray | None:
    interpolated = name.endswith("2")
    words = _words(name[:-1] if interpolated else name)
    if words is None:
        return None
    combo = _sum_direction(words)
    if not interpolated or len(words) == 1:
        return combo
    v = np.asarray(WORDS[words[0]]) + combo  # two unit vectors: their sum bisects them
    return v / np.linalg.norm(v)


def _canonical_words(words: list[str]) -> list[str]:
    return sorted(words, key=lambda w: _AXIS_OF[w])


def canonical_direction(name: str) -> str | None:
    """The display spelling of a direction name (`up_front` -> `front_up`, `front2` -> `front`), None if unknown."""
    interpolated = name.endswith("2")
    words = _words(name[:-1] if interpolated else name)
    if words is None:
        return None
    if not interpolated or len(words) == 1:
        return "_".join(_canonical_words(words))
    return "_".join([words[0]] + _canonical_words(words[1:])) + "2"


def _all_names() -> tuple[str, ...]:
    """Canonical base names, then canonical `2` names, then every other accepted spelling."""
    bases: list[str] = []
    for k in (1, 2, 3):
        for axes in combinations(range(3), k):
            for pick in product(*(_AXES[a] for a in axes)):
                bases.append("_".join(pick))
    canon_interp = []
    spellings = []
    for base in bases:
        words = base.split("_")
        for perm in permutations(words):
            name = "_".join(perm)
            if name != base:
                spellings.append(name)
            if len(words) > 1:
                interp = name + "2"
                if canonical_direction(interp) == interp:
                    canon_interp.append(interp)
                else:
                    spellings.append(interp)
    singles2 = [w + "2" for w in bases if "_" not in w]
    return tuple(bases + canon_interp + spellings + singles2)


DIRECTION_NAMES: tuple[str, ...] = _all_names()
BASE_DIRECTIONS: tuple[str, ...] = DIRECTION_NAMES[:26]  # the 26 combinations, canonical spelling
_NAMES = frozenset(DIRECTION_NAMES)
# name -> unit vector, each made on its first use: a script names a handful of the
# ~200 spellings, and making them all cost every command ~4 ms at import
_TABLE: dict[str, np.ndarray] = {}


def direction(name: str) -> np.ndarray | None:
    """Unit (3,) vector for a direction name in the humanoid frame, or None if the name is not a direction."""
    v = _TABLE.get(name)
    if v is None:
        if name not in _NAMES:
            return None
        v = _compute(name)
        if v is None:
            return None
        _TABLE[name] = v  # two threads may both compute it: the same vector
    return v.copy()


def direction_problem(name: str) -> tuple[str, str | None]:
    """(message, hint) for a word that is not a direction."""
    words = name.rstrip("2").split("_")
    hint = None
    opposite = [(a, b) for a, b in (("left", "right"), ("front", "back"), ("up", "down")) if a in words and b in words]
    if opposite:
        a, b = opposite[0]
        hint = f"'{a}' and '{b}' point opposite ways: a direction takes at most one word of each pair"
    return f"unknown direction '{name}'{did_you_mean(name, DIRECTION_NAMES)}", hint
