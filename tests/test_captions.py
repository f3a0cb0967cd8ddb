"""Captions of a signed phrase: the text's own words, certainty in the metadata only, and every caption plate inside the frame of each of the avatar's viewpoints."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from lxml import etree

from step2vrml.avatar.loader import load_avatar
from step2vrml.cli import main
from step2vrml.emit.caption_fit import CHAR_WIDTH
from step2vrml.motion import quat

PHRASE = "Καλημέρα φίλος ευχαριστώ"


@functools.lru_cache(maxsize=None)
def compiled(tmp: str) -> etree._Element:
    out = f"{tmp}/phrase.x3d"
    assert main(["sign", PHRASE, "-a", "default", "-o", out]) == 0
    return etree.parse(out).getroot()


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    return compiled(str(tmp_path_factory.mktemp("captions")))


def floats(el, name, default=None):
    text = el.get(name)
    return [float(v) for v in text.split()] if text is not None else default


def test_captions_are_the_greek_words_as_written_and_certainty_is_metadata(scene):
    texts = [t.get("string").strip('"') for t in scene.iter("Text")]
    assert texts == PHRASE.split()
    info = next(w for w in scene.iter("WorldInfo") if "ΦΙΛΟΣ" in (w.get("info") or ""))
    assert "unverified" in info.get("info") and "sources" in info.get("info")
    assert not any("unverified" in t or "(" in t for t in texts)


def test_every_caption_plate_is_inside_each_viewpoint_frame(scene):
    views = [(vp.get("description"), np.array(floats(vp, "position")), floats(vp, "orientation", [0, 0, 1, 0]),
              floats(vp, "fieldOfView", [math.pi / 4])[0]) for vp in scene.iter("Viewpoint")]
    assert {v[0] for v in views} >= {"Front_view", "Side_view", "Top_view", "Inclined_view", "Best_view"}
    captions = [t for t in scene.iter("Transform") if (t.get("DEF") or "").endswith(tuple(f"_Caption{i}" for i in (1, 2, 3)))]
    assert len(captions) == 3
    for cap in captions:
        anchor = np.array(floats(cap, "translation"))
        billboard = cap.find("Billboard")
        assert floats(billboard, "axisOfRotation") == [0, 0, 0]  # screen-aligned: upright from every view
        text = billboard.find("Transform/Shape/Text")
        size = float(text.find("FontStyle").get("size"))
        n = len(text.get("string").strip('"'))
        width, height = CHAR_WIDTH * size * n + size, 1.75 * size
        box = floats(billboard.find("Transform/Transform/Shape/Box"), "size")
        assert box[:2] == pytest.approx([width, height], abs=2e-4)  # the plate is what the check measures
        offset = floats(billboard.find("Transform"), "translation")[0]  # beside the head, in screen terms
        assert offset > 0.1
        for name, eye, (ax, ay, az, angle), fov in views:
            q = quat.from_axis_angle((ax, ay, az), angle)
            local = quat.rotate(quat.conj(q), anchor - eye)
            depth = -local[2]
            half = math.tan(fov / 2) * depth
            for dx, dy in ((offset - size / 2, -height / 2), (offset + width - size / 2, height / 2)):
                assert abs(local[0] + dx) <= half and abs(local[1] + dy) <= half, (name, text.get("string"))


def test_the_first_avatar_viewpoints_would_cut_the_old_full_size_caption(scene):
    # the fit is not idle: at the full 4.5 % text height, 'ευχαριστώ' runs off Best_view's right edge
    h = load_avatar("default")[1][0]
    best = next(v for v in h.viewpoints if v.description == "Best_view")
    size, anchor = 0.045 * 1.75, np.array(floats(next(t for t in scene.iter("Transform")
                                                         if (t.get("DEF") or "").endswith("_Caption3")), "translation"))
    local = quat.rotate(quat.conj(quat.from_axis_angle(best.orientation[:3], best.orientation[3])), anchor - best.position)
    right = local[0] + 0.09 * 1.75 + CHAR_WIDTH * size * len("ευχαριστώ") + size / 2
    assert right > math.tan(math.pi / 8) * -local[2]
