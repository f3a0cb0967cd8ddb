"""Compile requests in, per-request latency printed out: a cold `python -m step2vrml` process per request against the warm resident compiler (`step2vrml serve`) and the authoring page's compile.

Cases: one sign (`sign Καλημέρα -a default`, .wrl) and the walk
(gallery/body/walk.step on the default avatar, .wrl). For each:

- cold: a fresh `python -m step2vrml ... -o OUT.wrl` per request (the walk
  on standard input, as the server takes it), from .pyc
  files and a warm user cache (as bench/cold_compile.py runs it): wall time
  and the child's CPU (rusage);
- serve: POST /sign or /compile to a `step2vrml serve` server running in
  this process (serve.running), whose requests go to spares forked and
  pre-faulted ahead of them (author/spares.py);
- author: POST /api/compile of the same STEP program to the authoring
  server (the sign as the program `step2vrml sign --script` writes), whose
  compiles go to its own spares, forked from the same warm state;
- fork: the serve requests again, to a server that forks a child for each
  request (`step2vrml serve --spares 0`: the design before the spares).

Warm requests come --gap-ms apart (default 100, a user's pace: the pool
replaces the spare a request took before the next; 0 sends them back to
back, when a replacement's preparation runs beside the next request).

A warm line gives the wall time at the client (median, 90th percentile)
and the CPU per request (the mean over the runs, every child reaped):
"child CPU" is everything the request's children spent, the spare's
preparation included (fork aftermath, pre-faulted pages); "of it before
the call" is that preparation, done before the request came; "server CPU"
is this process's (HTTP, pickling, forks; it includes the client's share).
The ratio is the cold median's over the line's, for the wall time. The
bytes served are checked against the cold command's; the load average is
printed, since a shared machine's wall times follow it. The issue-12 goal:
a warm answer for one sign in under 50 ms.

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
from dataclasses import dataclass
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
         env: dict[str, str]) -> tuple[list[float], float, bytes]:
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
    return walls, statistics.mean(cpus), out.read_bytes()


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


@dataclass
class Warm:
    """One warm line's figures: wall seconds per request, and CPU seconds per request (means)."""

    walls: list[float]
    child_cpu: float  # every child's CPU, preparation included
    prepared_cpu: float  # of it, what the spares spent before their call
    server_cpu: float  # this process's
    data: bytes  # the last answer


def warm_requests(request, pool, runs: int, gap_s: float) -> Warm:
    """`runs` requests (request() answers one) `gap_s` apart, with the children's CPU measured once they are all reaped."""
    request()  # the first connection's one-off costs are not a request's
    if pool is not None:
        pool.reap(wait=True)
    walls = []
    c0, p0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.process_time()
    calls0, prepared0 = (pool.calls, pool.prepared_cpu_s) if pool is not None else (0, 0.0)
    for _ in range(runs):
        time.sleep(gap_s)  # a user's pace: the spare taken is replaced before the next request
        started = time.perf_counter()
        data = request()
        walls.append(time.perf_counter() - started)
    own = time.process_time() - p0
    if pool is not None:
        pool.reap(wait=True)  # a spare's exit (and its CPU) is reaped after its answer
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    prepared = (pool.prepared_cpu_s - prepared0) / max(pool.calls - calls0, 1) if pool is not None else 0.0
    return Warm(walls, (c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime) / runs, prepared, own / runs, data)


def line(label: str, walls, cpu: float, base: float | None, extra: str = "") -> float:
    wall_med, wall_p90 = stats(walls)
    ratio = f"  {base / wall_med:5.1f}x faster (wall)" if base else ""
    print(f"  {label:<6} wall {wall_med:6.1f} ms median {wall_p90:6.1f} p90   "
          f"child CPU {cpu * 1000:6.1f}{extra}{ratio}")
    return wall_med


def warm_line(label: str, warm: Warm, base: float, extra: str = "") -> None:
    line(label, warm.walls, warm.child_cpu, base,
         f" (of it before the call {warm.prepared_cpu * 1000:5.1f})   server CPU {warm.server_cpu * 1000:5.1f}{extra}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--cold-runs", type=int, default=10)
    ap.add_argument("--gap-ms", type=float, default=100.0,
                    help="pause before each warm request, as between a user's requests (0: back to back)")
    args = ap.parse_args()
    gap = args.gap_ms / 1000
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
        with serve_running() as serve, author_running() as author, serve_running(spares=0) as forking:
            print(f"servers warm after {time.process_time() - started:.2f} s CPU in this process; "
                  f"{serve.spares.count} spares each; {sum(n for _, n in serve.spares.pages)} pages pre-faulted "
                  f"by each; requests {args.gap_ms:g} ms apart; load average {os.getloadavg()[0]:.2f} "
                  f"on {os.cpu_count()} CPUs")
            for case, (argv, stdin, path, body, script) in cases.items():
                print(f"{case}:")
                walls, cpu, expected = cold(argv, stdin, Path(tmp) / "out.wrl", args.cold_runs, env)
                base = line("cold", walls, cpu, None)
                address = serve.server_address[:2]
                warm = warm_requests(lambda: post(address, path, body), serve.spares, args.runs, gap)
                same = "   same bytes" if warm.data == expected else "   DIFFERENT BYTES"
                warm_line("serve", warm, base, same)
                author_body = {"script": script, "avatar": "default", "format": "wrl"}
                warm = warm_requests(lambda: post(author.server_address[:2], "/api/compile", author_body),
                                     author.avatars.spares, args.runs, gap)
                if not json.loads(warm.data)["ok"]:
                    raise SystemExit(f"the author server did not compile {case}: {warm.data[:500]!r}")
                warm_line("author", warm, base)
                address = forking.server_address[:2]
                warm = warm_requests(lambda: post(address, path, body), None, args.runs, gap)
                warm_line("fork", warm, base, "   same bytes" if warm.data == expected else "   DIFFERENT BYTES")
            print(f"calls that found no spare: serve {serve.spares.forked_on_demand}, "
                  f"author {author.avatars.spares.forked_on_demand}; load average {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
