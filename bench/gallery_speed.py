"""Nothing in, gallery build-time figures printed out: the shipped gallery serial and in a process pool, an unchanged rebuild, and generated galleries of more entries.

1. Shipped gallery, `step2vrml gallery -o SITE --no-thumbnails --force -q --jobs J`
   for J = 1 and J = the usable cores (or --jobs); the two sites are compared
   file by file (the bytes must not depend on J).
2. Unchanged rebuild: the same command without --force on the built site.
3. With stills (--thumbnails): the shipped gallery with thumbnails, a forced build.
4. Generated galleries: --sizes N entries (default 1000), each a copy of a shipped
   entry under a new id, built with every core, then rebuilt unchanged; and the
   growth: seconds per entry, and the extrapolation to 10,000 entries.

Each figure is wall-clock seconds and, in brackets, the CPU seconds of the
build and its worker processes (the steadier figure on a machine shared with
other jobs; wall ~ CPU / cores at best).

    python bench/gallery_speed.py [--jobs J] [--sizes 1000 ...] [--thumbnails] [--skip-shipped]
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GALLERY = ROOT / "gallery"


def build(site: Path, *extra: str, src: Path = GALLERY) -> tuple[float, float]:
    """(wall s, CPU s of the child and its workers) of one `step2vrml gallery` run."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "step2vrml", "gallery", str(src), "-o", str(site), "-q", *extra],
                         capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if run.returncode not in (0, 1):
        sys.exit(f"gallery build failed ({run.returncode}):\n{run.stderr}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def same_bytes(a: Path, b: Path) -> str:
    files = {p.relative_to(a) for p in a.rglob("*") if p.is_file()}
    other = {p.relative_to(b) for p in b.rglob("*") if p.is_file()}
    differ = [str(p) for p in sorted(files & other) if (a / p).read_bytes() != (b / p).read_bytes()]
    if files != other or differ:
        return f"DIFFER: {len(files ^ other)} files in one only, {len(differ)} with other bytes {differ[:5]}"
    return f"identical ({len(files)} files)"


def generated_gallery(folder: Path, size: int) -> Path:
    """A gallery of `size` entries, each a shipped entry (cycling through them) under a new id."""
    tables = []
    for manifest in sorted(GALLERY.glob("*.toml"), key=lambda p: (p.name != "manifest.toml", p.name)):
        data = tomllib.loads(manifest.read_text("utf-8"))
        for table in data.get("entry", []):
            table = dict(table)
            table["script"] = str(_resolve(manifest, table["script"]))
            table["include"] = [str(_resolve(manifest, i)) for i in data.get("include", []) + table.get("include", [])]
            tables.append(table)
    lines = []
    for n in range(size):
        table = dict(tables[n % len(tables)], id=f"e{n:05d}")
        lines.append("[[entry]]\n" + "".join(f"{k} = {_toml(v)}\n" for k, v in table.items()))
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "manifest.toml").write_text("\n".join(lines), "utf-8")
    return folder


def _resolve(manifest: Path, name: str) -> Path:
    return next((b / name for b in (manifest.parent, manifest.parent.parent) if (b / name).exists()),
                manifest.parent / name)


def _toml(value) -> str:
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(value)


def line(label: str, figures: tuple[float, float]) -> None:
    print(f"  {label:<46} {figures[0]:7.2f} s wall  ({figures[1]:7.2f} s CPU)", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=len(os.sched_getaffinity(0)))
    parser.add_argument("--sizes", type=int, nargs="*", default=[1000])
    parser.add_argument("--thumbnails", action="store_true", help="also time a build with stills")
    parser.add_argument("--skip-shipped", action="store_true")
    args = parser.parse_args()
    jobs, shipped_again = str(args.jobs), None
    print(f"cores usable: {len(os.sched_getaffinity(0))}; load average now {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory(prefix="gallery-speed-") as tmp:
        tmp = Path(tmp)
        if not args.skip_shipped:
            print("shipped gallery (109 entries), no thumbnails:")
            line("serial (--jobs 1)", build(tmp / "one", "--no-thumbnails", "--force", "--jobs", "1"))
            line(f"pool (--jobs {jobs})", build(tmp / "pool", "--no-thumbnails", "--force", "--jobs", jobs))
            print(f"  serial vs pool site bytes: {same_bytes(tmp / 'one', tmp / 'pool')}")
            shipped_again = build(tmp / "pool", "--no-thumbnails", "--jobs", jobs)
            line("unchanged rebuild", shipped_again)
            if args.thumbnails:
                line(f"with thumbnails (--jobs {jobs})", build(tmp / "thumbs", "--force", "--jobs", jobs))
                line("unchanged rebuild with thumbnails", build(tmp / "thumbs", "--jobs", jobs))
        for size in args.sizes:
            src = generated_gallery(tmp / f"src{size}", size)
            print(f"generated gallery of {size} entries, no thumbnails, --jobs {jobs}:")
            full = build(tmp / f"site{size}", "--no-thumbnails", "--force", "--jobs", jobs, src=src)
            line("full build", full)
            again = build(tmp / f"site{size}", "--no-thumbnails", "--jobs", jobs, src=src)
            line("unchanged rebuild", again)
            per = full[1] / size
            print(f"  {per * 1000:.0f} ms CPU an entry; 10,000 entries: about {per * 10_000 / 60:.0f} min CPU, "
                  f"{per * 10_000 / args.jobs / 60:.0f} min wall on {args.jobs} cores")
            if shipped_again is not None and size > 109:  # start-up is fixed; the checks grow per entry
                slope = (again[1] - shipped_again[1]) / (size - 109)
                print(f"  unchanged rebuild: {slope * 1000:.2f} ms CPU an entry over a fixed "
                      f"{shipped_again[1] - 109 * slope:.2f} s; 10,000 entries: about "
                      f"{shipped_again[1] + (10_000 - 109) * slope:.1f} s CPU")
            _size = sum(p.stat().st_size for p in (tmp / f"site{size}").rglob("*") if p.is_file())
            print(f"  site size {_size / 1e6:.0f} MB ({_size / size / 1e3:.0f} kB an entry; "
                  f"10,000 entries: {_size / size * 10_000 / 1e9:.1f} GB)")


if __name__ == "__main__":
    main()
