"""An Animation (or a file's byte counts) in; small self-contained SVG figures out: joint angles over time, and file size against video bitrates.

The angle plot draws, for each driven joint, the angle of its rotation (the
axis-angle angle away from the zero rotation, in degrees, 0..180) at each key
in the clip's seconds (a track on a shared clock is baked back to them first),
joined by straight lines: the players slerp between keys, and the angle of
a slerp between two keys is close to linear for the small steps the
reducer leaves. Deterministic text (fixed decimals, sorted joints).

The bitrate comparison rests on an ASSUMPTION, stated on every page: sign
language video at 480p in H.264 needs about 500 kbit/s, at CIF (352x288)
about 200 kbit/s (typical streaming encoder settings for talking-head
video, not a measurement of ours); MPEG-4 BAP streams need 5-30 kbit/s
(MISSION.md section 5, the thesis's anchor).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from html import escape

import numpy as np

from ..motion.tracks import Animation

# assumed bitrates, kbit/s (see the module docstring)
VIDEO_KBPS = {"sign video, 480p H.264 (assumed)": 500.0, "sign video, CIF (assumed)": 200.0}
BAP_KBPS = (5.0, 30.0)
WIDTH, HEIGHT = 640, 260
MARGIN = (48, 16, 30, 150)  # left, top, bottom, right (legend) in px
PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2",
           "#7f7f7f", "#bcbd22")
MAX_LINES = 10  # more joints than this: the ten that move most


def joint_angles(animation: Animation) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Joint name -> (times in s, angle from rest in degrees) for every driven joint (a cast: `anna.r_elbow`);
    tracks on shared clocks are read baked (`Animation.baked`): their own keys are warped seconds."""
    out = {}
    for member, tracks in animation.cast.items():
        out.update({f"{member}.{name}": curve for name, curve in joint_angles(tracks).items()})
    for name, track in sorted(animation.baked().tracks.items()):
        w = np.clip(np.abs(track.rotations[:, 0]), 0.0, 1.0)
        out[name] = (track.times, np.degrees(2.0 * np.arccos(w)))
    return out


def angle_plot(animation: Animation, title: str) -> str:
    """The SVG text of the driven joints' angles over the clip."""
    curves = joint_angles(animation)
    ranked = sorted(curves, key=lambda n: (-float(np.ptp(curves[n][1])), n))[:MAX_LINES]
    shown = sorted(ranked)
    left, top, bottom, right = MARGIN
    pw, ph = WIDTH - left - right, HEIGHT - top - bottom
    peak = max([float(curves[n][1].max()) for n in shown] + [10.0])
    ymax = min(180.0, math.ceil(peak / 30.0) * 30.0)
    duration = animation.duration

    def xy(t: float, a: float) -> str:
        return f"{left + pw * t / duration:.1f},{top + ph * (1 - a / ymax):.1f}"

    parts = [_svg_open(WIDTH, HEIGHT, f"Joint angles of {title}"),
             f'<rect x="{left}" y="{top}" width="{pw}" height="{ph}" fill="#fff" stroke="#999"/>']
    parts += _axes(left, top, pw, ph, duration, ymax)
    for i, name in enumerate(shown):
        times, angles = curves[name]
        colour = PALETTE[i % len(PALETTE)]
        points = " ".join(xy(t, a) for t, a in zip(times, angles))
        if len(times) == 1:
            points += " " + xy(duration, angles[0])
        parts.append(f'<polyline fill="none" stroke="{colour}" stroke-width="1.5" points="{points}">'
                     f'<title>{escape(name)}</title></polyline>')
        ly = top + 12 + 16 * i
        parts.append(f'<line x1="{WIDTH - right + 10}" y1="{ly - 4}" x2="{WIDTH - right + 28}" '
                     f'y2="{ly - 4}" stroke="{colour}" stroke-width="3"/>')
        parts.append(f'<text x="{WIDTH - right + 32}" y="{ly}">{escape(name)}</text>')
    if len(curves) > len(shown):
        parts.append(f'<text x="{WIDTH - right + 10}" y="{top + 16 * len(shown) + 14}">'
                     f'+{len(curves) - len(shown)} more joints</text>')
    if not curves:
        parts.append(f'<text x="{left + 10}" y="{top + 20}">no joint rotates in this clip</text>')
    parts.append("</svg>\n")
    return "\n".join(parts)


def _axes(left: int, top: int, pw: int, ph: int, duration: float, ymax: float) -> list[str]:
    out = []
    for a in np.arange(0.0, ymax + 1e-9, 30.0 if ymax > 60 else 10.0):
        y = top + ph * (1 - a / ymax)
        out.append(f'<line x1="{left}" y1="{y:.1f}" x2="{left + pw}" y2="{y:.1f}" stroke="#eee"/>')
        out.append(f'<text x="{left - 6}" y="{y + 4:.1f}" text-anchor="end">{a:.0f}°</text>')
    step = _nice_step(duration)
    for t in np.arange(0.0, duration + 1e-9, step):
        x = left + pw * t / duration
        out.append(f'<text x="{x:.1f}" y="{top + ph + 16}" text-anchor="middle">{t:g} s</text>')
    return out


def _nice_step(duration: float) -> float:
    for step in (0.25, 0.5, 1, 2, 5, 10, 20, 30, 60, 120, 300):
        if duration / step <= 10:
            return float(step)
    return duration / 10


def _svg_open(width: int, height: int, label: str) -> str:
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
            f'viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="11" role="img" '
            f'aria-label="{escape(label)}">')


@dataclass(frozen=True)
class SizeFigures:
    """One compiled file's size against the video the same seconds would need."""

    duration: float  # clip length, s
    bytes: int  # the file as written
    gzip_bytes: int  # gzip -9 of it (what a web server sends with Content-Encoding: gzip)

    @property
    def kbps(self) -> float:
        """The gzip'd file spread over the clip, kbit/s (a file sent once, played for `duration`)."""
        return self.gzip_bytes * 8 / 1000.0 / self.duration

    def video_bytes(self) -> dict[str, int]:
        """Bytes the assumed video bitrates need for the same seconds."""
        return {label: int(kbps * 1000 / 8 * self.duration) for label, kbps in VIDEO_KBPS.items()}


ENGLISH = {"with_avatar": "{label} with the avatar (gzip)", "animation_alone": "animation alone (gzip)",
           "bap_stream": "MPEG-4 BAP stream, {lo}-{hi}", "aria": "Bitrate of this animation against sign video",
           "videos": {}}


def bitrate_figure(figures: SizeFigures, label: str, animation: SizeFigures | None = None,
                   words: dict = ENGLISH) -> str:
    """SVG bars (log scale, kbit/s): this file, its animation part, MPEG-4 BAP streams, the assumed sign videos.

    `words` are the labels in the page's language (the catalogue's [plot] table); `videos`
    maps a VIDEO_KBPS label to its translation."""
    bars = [(words["with_avatar"].format(label=label), figures.kbps, "#2ca02c")]
    if animation is not None:
        bars.append((words["animation_alone"], animation.kbps, "#1f77b4"))
    bars.append((words["bap_stream"].format(lo=f"{BAP_KBPS[0]:g}", hi=f"{BAP_KBPS[1]:g}"), BAP_KBPS[1], "#999"))
    bars += [(words["videos"].get(name, name), kbps, "#d62728") for name, kbps in VIDEO_KBPS.items()]
    width, row, left = 640, 24, 230
    height = row * len(bars) + 30
    lo, hi = 0.1, 1000.0  # kbit/s range of the log axis
    scale = (width - left - 70) / math.log10(hi / lo)
    parts = [_svg_open(width, height, words["aria"])]
    for i, (name, kbps, colour) in enumerate(bars):
        y = 6 + i * row
        length = max(1.0, scale * math.log10(max(kbps, lo) / lo))
        parts.append(f'<text x="{left - 6}" y="{y + 14}" text-anchor="end">{escape(name)}</text>')
        parts.append(f'<rect x="{left}" y="{y}" width="{length:.1f}" height="{row - 8}" fill="{colour}"/>')
        parts.append(f'<text x="{left + length + 4:.1f}" y="{y + 14}">{kbps:.3g} kbit/s</text>')
    axis_y = 6 + len(bars) * row
    for tick in (0.1, 1, 10, 100, 1000):
        x = left + scale * math.log10(tick / lo)
        parts.append(f'<text x="{x:.1f}" y="{axis_y + 12}" text-anchor="middle" fill="#666">{tick:g}</text>')
    parts.append("</svg>\n")
    return "\n".join(parts)
