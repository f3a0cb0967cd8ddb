"""Motions compiled onto the default avatar in; the size of their animation part (bytes, gzip bytes, kbps) printed beside the reference bitrates out.

The animation part is what the compiler adds to the avatar: the clip's
TimeSensor, interpolators, caption displays and ROUTEs (the text from our
first added node to the end of the scene), measured raw and gzipped (as a
server would send it, `Content-Encoding: gzip`), per second of motion, as a
bitrate. Beside it:

- the same motion written as 30 fps full-skeleton frames, the way BVH or a
  naive exporter writes it: every joint of the avatar, three Euler angles per
  joint and the root position per frame, 4 decimals, one frame a line;
- MPEG-4 body animation (FBA/BAP, BBA): 5-30 kbps compressed at 25 fps (the
  thesis, ch. 4), and 3.3-12 kbps measured on sign-language content at 20 fps
  in the literature.

    python bench/size.py
"""

from __future__ import annotations

import gzip

import numpy as np

from step2vrml.avatar.loader import load_avatar
from step2vrml.emit import animation_part, emit
from step2vrml.evaluate import evaluate
from step2vrml.motion.tracks import Animation
from step2vrml.resources import STDLIB_DIR
from step2vrml.step.library import load_programs, stdlib_programs
from step2vrml.step.parser import parse

MOTIONS = {
    "walk, 4 steps": "walk_forward(h, 0.7, 4).\n",
    "hand movement": "par([turn(h, r_shoulder, front_up2, 0.5), turn(h, r_elbow, front, 0.5)]),\n"
                     "par([turn(h, r_wrist, left, 0.5), turn(h, r_index1, front, 0.5)]).\n",
    "wave": "wave(h).\n",
    "fingerspelled word": "fingerspell(h, right, 'αθηνα').\n",
}
FRAME_RATE = 30
REFERENCES = ("MPEG-4 BAP/BBA, compressed, 25 fps (thesis ch. 4)   5 - 30 kbps",
              "MPEG-4 BAP on sign language, 20 fps (literature)    3.3 - 12 kbps")


def kbps(size: int, seconds: float) -> float:
    return size * 8 / seconds / 1000


def euler_xyz(q: np.ndarray) -> np.ndarray:
    """(n, 4) quaternions w x y z -> (n, 3) Euler angles in degrees (BVH-style channels)."""
    w, x, y, z = q.T
    rx = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    ry = np.arcsin(np.clip(2 * (w * y - z * x), -1, 1))
    rz = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.degrees(np.stack([rx, ry, rz], axis=1))


def sample(track, times: np.ndarray) -> np.ndarray:
    """A rotation track at `times` (linear in each component, renormalised: fine for sizes)."""
    q = np.stack([np.interp(times, track.times, track.rotations[:, k]) for k in range(4)], axis=1)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def frames_text(animation: Animation, joint_names: list[str]) -> bytes:
    """The motion as BVH MOTION lines: 30 fps, root position + 3 Euler channels for every joint."""
    times = np.arange(0, animation.duration + 1e-9, 1 / FRAME_RATE)
    channels = [np.zeros((len(times), 3))]  # root position
    if animation.translation is not None:
        channels[0] = np.stack([np.interp(times, animation.translation.times,
                                          animation.translation.positions[:, k]) for k in range(3)], 1)
    for name in joint_names:
        track = animation.tracks.get(name)
        channels.append(euler_xyz(sample(track, times)) if track is not None
                        else np.zeros((len(times), 3)))
    table = np.hstack(channels)
    lines = [f"Frames: {len(times)}", f"Frame Time: {1 / FRAME_RATE:.6f}"]
    lines += [" ".join(f"{v:.4f}" for v in row) for row in table]
    return ("\n".join(lines) + "\n").encode("ascii")


def main() -> None:
    scene, humanoids = load_avatar("default")
    humanoid = humanoids[0]
    library = stdlib_programs() + load_programs([STDLIB_DIR / "gsl"])
    joints = list(humanoid.joints)
    print(f"Size of the animation part per second of motion (default avatar, {len(joints)} joints)")
    header = (f"  {'motion':20} {'s':>5} {'tracks':>6} {'keys':>6} | {'.wrl B':>8} {'gz B':>7} "
              f"{'kbps':>6} {'gz kbps':>7} | {'.x3d gz kbps':>12} | {'30fps frames gz kbps':>20}")
    print(header)
    for label, text in MOTIONS.items():
        animation = evaluate(parse(text, "size.step"), humanoid, library=library, name="clip")
        d = animation.duration
        keys = sum(len(t.times) for t in animation.tracks.values())
        wrl = animation_part(emit("wrl", scene, humanoid, [animation]), "wrl").encode("utf-8")
        x3d = animation_part(emit("x3d", scene, humanoid, [animation]), "x3d").encode("utf-8")
        frames = frames_text(animation, joints)
        print(f"  {label:20} {d:5.2f} {len(animation.tracks):6d} {keys:6d} | {len(wrl):8d} "
              f"{len(gzip.compress(wrl, 9)):7d} {kbps(len(wrl), d):6.1f} "
              f"{kbps(len(gzip.compress(wrl, 9)), d):7.2f} | "
              f"{kbps(len(gzip.compress(x3d, 9)), d):12.2f} | "
              f"{kbps(len(gzip.compress(frames, 9)), d):20.2f}"
              f"  (raw {kbps(len(frames), d):.0f} kbps)")
    print("\nReference bitrates")
    for line in REFERENCES:
        print("  " + line)
    print("(the avatar itself is sent once and cached; these figures are the animation alone)")


if __name__ == "__main__":
    main()
