"""Compile requests in, per-request latency printed out: a cold `python -m step2vrml` process per request against the warm resident compiler (`step2vrml serve`) and the authoring page's compile.

Cases: one sign (`sign Καλημέρα -a default`, .wrl) and the walk
(gallery/body/walk.step on the default avatar, .wrl). For each:

- cold: a fresh `python -m step2vrml ... -o OUT.wrl` per request (the walk
  on standard input, as the server takes it), from .pyc
  files and a warm user cache (as bench/cold_compile.py runs it): wall time
  and the child's CPU (rusage);
- serve: POST /sign or /compile to a `step2vrml serve` server running in
  this process (serve.running): wall time at the client, the forked child's
  CPU (RUSAGE_CHILDREN), and the server side's own CPU per request (this
  process's CPU: HTTP, fork, pipe; it includes the client's share);
- author: POST /api/compile of the same STEP program to the authoring
  server (the sign as the program `step2vrml sign --script` writes), which
  forks its workers from the same warm state (resident.warm).

Each line gives the median and the 90th percentile over --runs requests
(--cold-runs for the cold processes), and the ratio of the medians to the
cold line. The bytes served are checked against the cold command's. The
issue-12 goal: a warm answer for one sign in under 50 ms.

    python bench/resident.py [--runs 30] [--cold-runs 10]
"""

from __future__ import annotations

import argparse
import http.client
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from childenv import installed_env  # bench/childenv.py: python puts this script's folder first on the path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
WALK = ROOT / "gallery" / "body" / "walk.step"
SIGN = "Καλημέρα"


def stats(values: list[float]) -> tuple[float, float]:
    """(median, 90th percentile) in milliseconds."""
    ordered = sorted(values)
    return statistics.median(ordered) * 1000, ordered[min(len(ordered) - 1, round(0.9 * (len(ordered) - 1)))] * 1000


def cold(argv: list[str], stdin: Path | None, out: Path, runs: int,
         env: dict[str, str]) -> tuple[list[float], list[float], bytes]:
    walls, cpus = [], []
    for i in range(runs + 1):  # the first writes the .pyc files and fills the cache
        started = time.perf_counter()
        with open(stdin or os.devnull, "rb") as source:
            proc = subprocess.Popen([sys.executable, "-m", "step2vrml", *argv, "-o", str(out)], env=env,
                                    stdin=source, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            err = proc.stderr.read()
        _, status, usage = os.wait4(proc.pid, 0)
        if os.waitstatus_to_exitcode(status):
            raise SystemExit(f"{argv} failed:\n{err.decode(errors='replace')}")
        if i:
            walls.append(time.perf_counter() - started)
            cpus.append(usage.ru_utime + usage.ru_stime)
    return walls, cpus, out.read_bytes()


def post(address, path: str, body: dict) -> bytes:
    conn = http.client.HTTPConnection(*address, timeout=300)
    try:
        conn.request("POST", path, body=json.dumps(body).encode("utf-8"), headers={"Content-Type": "application/json"})
        resp = conn.getresponse()
        data = resp.read()
        if resp.status != 200:
            raise SystemExit(f"POST {path} answered {resp.status}: {data[:500]!r}")
        return data
    finally:
        conn.close()


def warm_requests(address, path: str, body: dict, runs: int):
    """(walls, child CPUs, this process's CPUs) per request, and the last answer."""
    walls, children, own = [], [], []
    post(address, path, body)  # the first connection's one-off costs are not a request's
    for _ in range(runs):
        c0, p0, started = resource.getrusage(resource.RUSAGE_CHILDREN), time.process_time(), time.perf_counter()
        data = post(address, path, body)
        walls.append(time.perf_counter() - started)
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        children.append(c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime)
        own.append(time.process_time() - p0)
    return walls, children, own, data


def line(label: str, walls, cpus, base: float | None, extra: str = "") -> float:
    wall_med, wall_p90 = stats(walls)
    cpu_med, cpu_p90 = stats(cpus)
    ratio = f"  {base / wall_med:6.1f}x faster (wall)" if base else ""
    print(f"  {label:<8} wall {wall_med:7.1f} ms median {wall_p90:7.1f} p90   "
          f"child CPU {cpu_med:7.1f} median {cpu_p90:7.1f} p90{extra}{ratio}")
    return wall_med


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--cold-runs", type=int, default=10)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="step2vrml-bench-") as tmp:
        env = installed_env(Path(tmp) / "pyc", STEP2VRML_CACHE=str(Path(tmp) / "cache"))
        os.environ["STEP2VRML_CACHE"] = env["STEP2VRML_CACHE"]  # the servers here use the same cache
        from step2vrml.author.server import running as author_running
        from step2vrml.serve import running as serve_running
        from step2vrml.sign import sign_text
        from step2vrml.avatar.loader import load_avatar

        program = sign_text(SIGN, load_avatar("default")[1][0]).program
        cases = {
            "sign Καλημέρα": (["sign", SIGN, "-a", "default"], None, "/sign", {"text": SIGN}, program),
            "walk": (["compile", "-", "-a", "default"], WALK, "/compile", {"script": WALK.read_text(encoding="utf-8")},
                     WALK.read_text(encoding="utf-8")),
        }
        started = time.process_time()
        with serve_running() as serve, author_running() as author:
            print(f"servers warm after {time.process_time() - started:.2f} s CPU in this process")
            for case, (argv, stdin, path, body, script) in cases.items():
                print(f"{case}:")
                walls, cpus, expected = cold(argv, stdin, Path(tmp) / "out.wrl", args.cold_runs, env)
                base = line("cold", walls, cpus, None)
                walls, children, own, data = warm_requests(serve.server_address[:2], path, body, args.runs)
                same = "same bytes" if data == expected else "DIFFERENT BYTES"
                line("serve", walls, children, base, f"   server CPU {stats(own)[0]:5.1f} median   {same}")
                walls, children, own, data = warm_requests(author.server_address[:2], "/api/compile",
                                                           {"script": script, "avatar": "default", "format": "wrl"},
                                                           args.runs)
                if not json.loads(data)["ok"]:
                    raise SystemExit(f"the author server did not compile {case}: {data[:500]!r}")
                line("author", walls, children, base, f"   server CPU {stats(own)[0]:5.1f} median")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
