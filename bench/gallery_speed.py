"""Nothing in, gallery build-time figures printed out: the shipped gallery in a process pool (and serially), an unchanged rebuild, stills, and generated galleries of more entries.

1. Shipped gallery, `step2vrml gallery -o SITE --no-thumbnails --force -q --jobs J`
   with J = the usable cores (or --jobs); with --serial also J = 1, and the two
   sites compared file by file (the bytes must not depend on J).
2. Unchanged rebuild: the same command without --force on the built site.
3. With stills (--thumbnails): a forced build with thumbnails (one browser, one
   studio page swapping scenes: thumbnails.py), its unchanged rebuild, and a
   rebuild after one script changed (one entry and one still).
4. Generated galleries: --sizes N entries (default 100 300 1000), each a copy of
   a shipped entry under a new id, built with every core, then rebuilt unchanged;
   the growth side by side (each size against the one before: entries, wall,
   CPU), and 10,000 entries extrapolated from the measured sizes (a least-squares
   line through them) unless 10000 is among --sizes.

Each figure is wall-clock seconds and, in brackets, the CPU seconds of the
build and its worker processes and browser (the steadier figure on a machine
shared with other jobs; wall ~ CPU / cores at best). Targets (issue 12): 109
entries in 15 s wall without stills, 90 s with them; an unchanged rebuild
under 1 s.

    python bench/gallery_speed.py [--jobs J] [--sizes 100 300 1000 ...] [--thumbnails] [--serial] [--skip-shipped]
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

from childenv import installed_env  # bench/childenv.py: python puts this script's folder first on the path

ROOT = Path(__file__).resolve().parents[1]
GALLERY = ROOT / "gallery"
ENV = installed_env(Path(tempfile.gettempdir()) / "gallery-speed-pyc", OPENBLAS_NUM_THREADS="1")  # one BLAS thread


def build(site: Path, *extra: str, src: Path = GALLERY) -> tuple[float, float]:
    """(wall s, CPU s of the child and its workers) of one `step2vrml gallery` run."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "step2vrml", "gallery", str(src), "-o", str(site), "-q", *extra],
                         capture_output=True, text=True, env=ENV)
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


def line(label: str, figures: tuple[float, float], target: float | None = None) -> None:
    aim = f"   target {target:g} s wall: {figures[0] / target:.2f}x of it" if target else ""
    print(f"  {label:<46} {figures[0]:7.2f} s wall  ({figures[1]:7.2f} s CPU){aim}", flush=True)


def fit(points: list[tuple[int, float]]) -> tuple[float, float]:
    """(fixed, per entry) of the least-squares line through (entries, seconds)."""
    n = len(points)
    mx, my = sum(p[0] for p in points) / n, sum(p[1] for p in points) / n
    sxx = sum((p[0] - mx) ** 2 for p in points)
    slope = sum((p[0] - mx) * (p[1] - my) for p in points) / sxx if sxx else my / mx
    return my - slope * mx, slope


def shipped(tmp: Path, jobs: str, args) -> tuple[float, float]:
    print("shipped gallery, no thumbnails:")
    if args.serial:
        line("serial (--jobs 1)", build(tmp / "one", "--no-thumbnails", "--force", "--jobs", "1"))
    line(f"pool (--jobs {jobs})", build(tmp / "pool", "--no-thumbnails", "--force", "--jobs", jobs), 15)
    if args.serial:
        print(f"  serial vs pool site bytes: {same_bytes(tmp / 'one', tmp / 'pool')}")
    again = build(tmp / "pool", "--no-thumbnails", "--jobs", jobs)
    line("unchanged rebuild", again, 1)
    if args.thumbnails:
        print("shipped gallery with thumbnails:")
        line(f"forced build with stills (--jobs {jobs})", build(tmp / "thumbs", "--force", "--jobs", jobs), 90)
        line("unchanged rebuild", build(tmp / "thumbs", "--jobs", jobs), 1)
        script = GALLERY / "body" / "walk.step"
        text = script.read_bytes()
        try:  # a comment added to the shipped walk, for one build; put back whatever happens
            script.write_bytes(text + b"\n% edited\n")
            line("walk.step edited: its entry and its still again", build(tmp / "thumbs", "--jobs", jobs))
        finally:
            script.write_bytes(text)
    return again


def generated(tmp: Path, jobs: str, sizes: list[int]) -> None:
    print(f"generated galleries, no thumbnails, --jobs {jobs} (each row against the one before):")
    print(f"  {'entries':>8} {'wall s':>8} {'CPU s':>8} {'CPU ms/entry':>13} {'x entries':>10} {'x wall':>7} "
          f"{'x CPU':>6} {'unchanged wall s':>17} {'site MB':>8}", flush=True)
    rows = []
    for size in sizes:
        src = generated_gallery(tmp / f"src{size}", size)
        full = build(tmp / f"site{size}", "--no-thumbnails", "--force", "--jobs", jobs, src=src)
        again = build(tmp / f"site{size}", "--no-thumbnails", "--jobs", jobs, src=src)
        folder = tmp / f"site{size}"
        megabytes = sum(p.stat().st_size for p in folder.rglob("*") if p.is_file()) / 1e6
        shutil.rmtree(folder, ignore_errors=True)
        previous = rows[-1] if rows else None
        ratios = (f"{size / previous[0]:10.2f} {full[0] / previous[1][0]:7.2f} {full[1] / previous[1][1]:6.2f}"
                  if previous else f"{'':>10} {'':>7} {'':>6}")
        print(f"  {size:>8} {full[0]:8.1f} {full[1]:8.1f} {full[1] / size * 1000:13.0f} {ratios} "
              f"{again[0]:17.2f} {megabytes:8.0f}", flush=True)
        rows.append((size, full, again, megabytes))
    if 10_000 not in sizes and len(rows) >= 2:
        wall0, wall1 = fit([(r[0], r[1][0]) for r in rows])
        cpu0, cpu1 = fit([(r[0], r[1][1]) for r in rows])
        re0, re1 = fit([(r[0], r[2][0]) for r in rows])
        mb = fit([(r[0], r[3]) for r in rows])[1]
        print(f"  10,000 entries, EXTRAPOLATED (least squares through the sizes above, not measured): "
              f"{(wall0 + wall1 * 10_000) / 60:.0f} min wall, {(cpu0 + cpu1 * 10_000) / 60:.0f} min CPU; "
              f"unchanged rebuild {re0 + re1 * 10_000:.1f} s; site {mb * 10_000 / 1000:.1f} GB")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=len(os.sched_getaffinity(0)))
    parser.add_argument("--sizes", type=int, nargs="*", default=[100, 300, 1000])
    parser.add_argument("--thumbnails", action="store_true", help="also time builds with stills")
    parser.add_argument("--serial", action="store_true", help="also build serially and compare the bytes")
    parser.add_argument("--skip-shipped", action="store_true")
    args = parser.parse_args()
    jobs = str(args.jobs)
    print(f"cores usable: {len(os.sched_getaffinity(0))}; load average now {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory(prefix="gallery-speed-") as tmp:
        tmp = Path(tmp)
        if not args.skip_shipped:
            shipped(tmp, jobs, args)
        generated(tmp, jobs, args.sizes)
    print(f"load average at the end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
