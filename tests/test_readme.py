"""The README's STEP example compiles onto the default avatar, and the commands it names exist."""

from __future__ import annotations

import re

from conftest import ROOT
from step2vrml.cli import SUBCOMMANDS, build_parser
from step2vrml.evaluate import evaluate
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse

README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_readme_step_example_runs(humanoid):
    (example,) = re.findall(r"```prolog\n(.*?)```", README, re.S)
    anim = evaluate(parse(example, "README.md"), humanoid, library=stdlib_programs())
    assert {"r_elbow", "r_shoulder", "skullbase"} <= set(anim.tracks)
    assert [c.text for c in anim.captions] == ["Hello!"]
    assert not [w for w in anim.warnings if w.severity == "error"]


def test_every_subcommand_is_documented_and_built():
    parser = build_parser()
    choices = parser._subparsers._group_actions[0].choices
    for name in SUBCOMMANDS:
        assert name in choices, f"step2vrml {name} is not built"
        if name != "compile":
            assert f"step2vrml {name}" in README, f"README does not document step2vrml {name}"
