"""Motions compiled onto the default avatar in; the animation-only bytes of each output format (.wrl, .x3d, .glb, .bvh), raw and gzipped, printed side by side out.

What counts as "animation only" in each format:
- .wrl / .x3d: the part the compiler adds after the avatar (`emit.animation_part`);
- .glb: the whole file less the same avatar written with no clip (the
  animation JSON, its accessors and buffer bytes); gzip: the difference of
  the two files' gzip sizes;
- .bvh: the MOTION section (the frames at 30 fps; the HIERARCHY is the avatar).

    python bench/formats_size.py
"""

from __future__ import annotations

import gzip

from step2vrml.avatar.loader import load_avatar
from step2vrml.emit import animation_part, emit
from step2vrml.emit.gltf import build
from step2vrml.evaluate import evaluate
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse

MOTIONS = {"walk, 4 steps": "walk_forward(h, 0.7, 4).\n", "sign ΚΑΛΗΜΕΡΑ": "sign(h, kalimera).\n",
           "fingerspelled word": "fingerspell(h, right, 'αθηνα').\n"}


def gz(data: bytes) -> int:
    return len(gzip.compress(data, 9, mtime=0))


def main() -> int:
    scene, humanoids = load_avatar("default")
    humanoid = humanoids[0]
    bare = b"".join(build(humanoid, [], []).save_to_bytes())
    print(f"{'motion':<20} {'s':>5}  " + "  ".join(f"{f:>17}" for f in (".wrl", ".x3d", ".glb", ".bvh")))
    print(f"{'':<20} {'':>5}  " + "  ".join(f"{'raw / gzip bytes':>17}" for _ in range(4)))
    ratios = []
    for label, text in MOTIONS.items():
        animation = evaluate(parse(text, "<bench>"), humanoid, library=stdlib_programs())
        sizes = []
        for fmt in ("wrl", "x3d"):
            part = animation_part(emit(fmt, scene, humanoid, [animation]), fmt).encode("utf-8")
            sizes.append((len(part), gz(part)))
        glb = emit("glb", scene, humanoid, [animation])
        sizes.append((len(glb) - len(bare), gz(glb) - gz(bare)))
        bvh = emit("bvh", scene, humanoid, [animation]).encode("utf-8")
        motion = bvh[bvh.index(b"MOTION"):]
        sizes.append((len(motion), gz(motion)))
        cells = "  ".join(f"{raw:>8} / {small:>6}" for raw, small in sizes)
        print(f"{label:<20} {animation.duration:>5.1f}  {cells}")
        ratios.append((label, [small / sizes[0][1] for _, small in sizes]))
    print("\ngzip bytes as a ratio to .wrl's:")
    for label, row in ratios:
        print(f"  {label:<20} " + "  ".join(f"{fmt} {r:.2f}x" for fmt, r in zip((".wrl", ".x3d", ".glb", ".bvh"), row)))
    print(f"the avatar alone: .glb {len(bare)} bytes ({gz(bare)} gzipped); .bvh samples every joint at 30 fps")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
