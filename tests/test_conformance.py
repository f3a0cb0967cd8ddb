"""Every avatar we have (the shared corpus, the shipped models, small cases) compiled into every format: no validate error the input lacks.

A trivial script (one short wait) is compiled onto each avatar with
`compile`'s own steps (load the avatar with its Inlines, evaluate, emit) into
.wrl, .x3d and .x3dv, and `validate` reads the written file back. The
errors of the output, by message with the node names in it, must be among
the input's: a conversion may keep a flaw the author made, never add one.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from conftest import CORPUS_FILES, MODELS, ROOT
from step2vrml.avatar.loader import load_avatar
from step2vrml.avatar.validate import validate_file
from step2vrml.emit import EmitOptions, emit
from step2vrml.evaluate import evaluate
from step2vrml.step.parser import parse

AVATARS = CORPUS_FILES + sorted(MODELS.glob("*.wrl")) + sorted(MODELS.glob("*.x3d")) + [
    ROOT / "tests" / "cases" / "convert" / "inline_segments.wrl"]
FORMATS = ("wrl", "x3d", "x3dv")


def _errors(path: Path) -> list[str]:
    # "HAnimSegment 'skull' ..." and "Segment 'skull' ..." are one finding in two encodings
    return sorted(re.sub(r"\bHAnim(?=[A-Z])", "", d.message) for d in validate_file(path)
                  if d.severity == "error")


@pytest.fixture(scope="module")
def program():
    return parse("wait(0.2).\n", "trivial.step")


@pytest.mark.parametrize("avatar", AVATARS, ids=lambda p: p.name)
def test_every_format_of_a_compiled_avatar_keeps_its_conformance(avatar: Path, program, tmp_path):
    before = _errors(avatar)
    scene, humanoids = load_avatar(str(avatar))
    animation = evaluate(program, humanoids[0], name="clip")
    for fmt in FORMATS:
        out = tmp_path / f"out.{fmt}"
        out.write_text(emit(fmt, scene, humanoids[0], [animation], EmitOptions(), []), encoding="utf-8")
        added = [e for e in _errors(out) if e not in before]
        assert not added, f"{avatar.name} -> .{fmt}: new errors {added}"


def test_the_20_hierarchy_refines_the_11_one():
    """validate_hanim checks every humanoid's joint chain in the 2.0 hierarchy; that is sound for 1.1 ones
    because each 1.1 parent link is a 2.0 chain through joints 1.1 does not have."""
    from step2vrml.avatar import names as N

    only_20 = set(N.PARENTS_20) - {N.MAP_11_TO_20.get(j, j) for j in N.PARENTS_11}
    for joint, parent in N.PARENTS_11.items():
        mapped = N.MAP_11_TO_20.get(joint, joint)
        if parent is None or mapped not in N.PARENTS_20:
            continue  # the root, and the six 1.1-only foot joints (kept with their 1.1 parent)
        up = N.PARENTS_20[mapped]
        while up in only_20:
            up = N.PARENTS_20[up]
        assert up == N.MAP_11_TO_20.get(parent, parent), joint
