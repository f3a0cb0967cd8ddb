"""Shared clocks outside the command line: a clocked Animation in; the gallery's angle plot, the author page's through-the-body check and every front end's `clocks` option read it in the clip's seconds.

A track on a shared clock keys warped seconds (`Animation.baked()` gives the
clip's own), so anything that reads key times as seconds must read the baked
clip. The clip here is one eased move of three joints (one clock): its
right arm swings through the torso early in the move, which the plain clip
shows at 0.33 s.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from step2vrml.author.collide import body_passes
from step2vrml.avatar.loader import load_avatar
from step2vrml.evaluate import evaluate
from step2vrml.gallery.plots import angle_plot, joint_angles
from step2vrml.motion.reduce import Reduction
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse

SWING = ("par([turn(h, r_shoulder, left, 1.5), turn(h, r_elbow, front, 1.5), "
         "turn(h, l_shoulder, front_up2, 1.5)]).\n")


@lru_cache(maxsize=None)
def humanoid():
    return load_avatar("default")[1][0]


@lru_cache(maxsize=None)
def swing(clocks: str):
    return evaluate(parse(SWING, "swing.step"), humanoid(), library=stdlib_programs(),
                    reduction=Reduction(clocks=clocks))


def test_the_swing_is_on_one_clock():
    shared = swing("shared")
    assert list(shared.clocks) == ["Clock1"] and all(t.clock == "Clock1" for t in shared.tracks.values())
    assert not swing("none").clocks


def test_the_angle_plot_reads_clocked_tracks_in_the_clips_seconds():
    plain, shared = joint_angles(swing("none")), joint_angles(swing("shared"))
    assert set(plain) == set(shared)
    for name, (times, angles) in plain.items():
        got = np.interp(times, *shared[name])  # the clocked curve at the plain keys' seconds
        assert np.max(np.abs(got - angles)) < 3.0, name  # both within the 2 mm rule of one motion
    assert angle_plot(swing("shared"), "swing") == angle_plot(swing("shared").baked(), "swing")


def test_the_through_the_body_check_reads_clocked_tracks_in_the_clips_seconds():
    messages = lambda a: [d.message for d in body_passes(humanoid(), a)]
    plain = messages(swing("none"))
    assert plain and all(m.startswith("at 0.33 s ") for m in plain)
    assert messages(swing("shared")) == plain
