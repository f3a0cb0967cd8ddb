"""Generated VRML97 files of a given size in, the reader's time and peak memory per MB of input printed out.

Each shape (the H-Anim avatar of parse_speed.py; one big Coordinate array of
floats; one big coordIndex of ints) is parsed in a fresh subprocess, which
reports its peak RSS growth (ru_maxrss after minus before the parse), so one
shape's garbage does not hide another's.

    python bench/parse_memory.py [--mb 4 17]
"""

from __future__ import annotations

import argparse
import json
import random
import subprocess
import sys
from pathlib import Path

_CHILD = """
import json, resource, sys, time
sys.path.insert(0, {bench!r})
from parse_memory import make
from step2vrml.avatar.vrml_reader import parse_vrml
text = make({shape!r}, {mb!r})
parse_vrml("#VRML V2.0 utf8\\nGroup {{}}\\n")  # build the parser first
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
start = time.perf_counter()
parse_vrml(text, "<bench>")
seconds = time.perf_counter() - start
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps([len(text.encode()) / 1e6, seconds, (after - before) / 1024]))
"""


def make(shape: str, megabytes: float) -> str:
    """The VRML97 text of one shape, about `megabytes` MB."""
    rng = random.Random(1)
    if shape == "avatar":
        from parse_speed import synthetic_avatar

        return synthetic_avatar(megabytes)
    if shape == "points":
        rows = (f"{rng.uniform(-1, 1):.5f} {rng.uniform(-1, 1):.5f} {rng.uniform(-1, 1):.5f}"
                for _ in range(int(megabytes * 1e6 / 27)))
        return ("#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate { point [\n"
                + ",\n".join(rows) + "\n] } } }\n")
    rows = (f"{rng.randrange(5000)} {rng.randrange(5000)} {rng.randrange(5000)} -1"
            for _ in range(int(megabytes * 1e6 / 20)))
    return "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coordIndex [\n" + ",\n".join(rows) + "\n] } }\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mb", type=float, nargs="+", default=[4.0, 17.0])
    args = ap.parse_args()
    bench = str(Path(__file__).parent)
    for mb in args.mb:
        for shape in ("avatar", "points", "indices"):
            code = _CHILD.format(bench=bench, shape=shape, mb=mb)
            out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
            size, seconds, mib = json.loads(out.stdout)
            print(f"{shape:8} {size:6.2f} MB: {seconds:6.2f} s, {size / seconds:5.2f} MB/s, "
                  f"peak +{mib:6.0f} MiB = {mib / size:5.1f} MiB per MB")


if __name__ == "__main__":
    main()
