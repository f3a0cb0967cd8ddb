"""A caption plate (anchor, text height, lines) and the avatar's viewpoints in, the largest text height whose plate stays inside every viewpoint's frame out.

The plate is a screen-aligned Billboard (axisOfRotation 0 0 0: it faces the
viewer with the viewer's up, from the top view too). Its text starts
`offset` to the viewer's right of the anchor and runs on rightward (justify
BEGIN); the plate spans offset + [-size/2, width - size/2] across and height/2 either way, every extent in
proportion to the text height, so a smaller height shrinks it toward the
anchor. A viewpoint sees a point when it lies in front of it within
MARGIN x its half field of view both across and up: fieldOfView applies to
the smaller side of the window, so taking it for both is the conservative
square frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..motion import quat

CHAR_WIDTH = 0.6  # average glyph advance in text heights (players have no text-extent query)
MARGIN = 0.9  # of the half field of view: the plate keeps clear of the frame's edge
MIN_SHRINK = 0.35  # a caption is never made smaller than this fraction of the asked height
DEFAULT_FOV = math.pi / 4  # the Viewpoint default


@dataclass(frozen=True)
class View:
    """One viewpoint in world coordinates."""

    position: np.ndarray  # (3,) metres
    orientation: np.ndarray  # (4,) w x y z, unit: the camera looks along -Z of this frame, up +Y
    field_of_view: float = DEFAULT_FOV  # radians


def plate_extent(lines: list[str], size: float) -> tuple[float, float]:
    """(width, height) in metres of the plate behind `lines` at text height `size`."""
    width = CHAR_WIDTH * size * max((len(line) for line in lines), default=0) + size
    return width, size * (1.25 * len(lines) + 0.5)


def corners(lines: list[str], size: float, offset: float = 0.0) -> np.ndarray:
    """(4, 2) plate corners (across, up) relative to the anchor, metres; the text starts `offset` to the right."""
    width, height = plate_extent(lines, size)
    x0, x1 = offset - size / 2, offset + width - size / 2
    return np.array([(x0, -height / 2), (x1, -height / 2), (x0, height / 2), (x1, height / 2)])


def inside(view: View, anchor, lines: list[str], size: float, offset: float = 0.0) -> bool:
    """Whether the whole plate at text height `size` lies inside the view's frame."""
    return _plate_inside(_framing(view, anchor), lines, size, offset)


def _framing(view: View, anchor) -> tuple[float, float, float] | None:
    """(the anchor across and up in the view's frame, the frame's half extent there), or None behind it."""
    local = quat.rotate(quat.conj(view.orientation), np.asarray(anchor, float) - view.position)
    depth = -local[2]
    if depth <= 1e-6:
        return None
    return float(local[0]), float(local[1]), float(MARGIN * math.tan(view.field_of_view / 2) * depth)


def _plate_inside(framing: tuple[float, float, float] | None, lines: list[str], size: float, offset: float) -> bool:
    """`corners(...) + anchor` inside the frame, in Python floats (the same sums; the bisection calls it often)."""
    if framing is None:
        return False
    across, up, limit = framing
    width, height = plate_extent(lines, size)
    x0, x1 = offset - size / 2, offset + width - size / 2
    return all(abs(v) <= limit for v in (x0 + across, x1 + across, -height / 2 + up, height / 2 + up))


def fitted_size(anchor, lines: list[str], size: float, views: list[View], offset: float = 0.0) -> float:
    """The largest text height <= size (and >= MIN_SHRINK x size) whose plate every view sees whole.

    A view that cannot see even the smallest plate (the anchor outside its
    frame, or behind it) is left out: no height would help there.
    """
    # The anchor's place in each frame does not change with the height: found once, not per bisection step.
    framings = {id(v): _framing(v, anchor) for v in views}
    fits = lambda v, s: _plate_inside(framings[id(v)], lines, s, offset)  # noqa: E731
    low = MIN_SHRINK * size
    usable = [v for v in views if fits(v, low)]
    if all(fits(v, size) for v in usable):
        return size
    lo, hi = low, size
    for _ in range(30):  # bisection: a deterministic 1e-9 of the range
        mid = (lo + hi) / 2
        if all(fits(v, mid) for v in usable):
            lo = mid
        else:
            hi = mid
    return lo
