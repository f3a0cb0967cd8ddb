"""Cold command runs in, CPU-time figures printed out: one sign and the walk compiled to .wrl in fresh processes, cache off and on.

Each figure is the median CPU time (user + system, from the child's rusage)
of --runs fresh `python -m step2vrml ...` processes, beside the median of
`python -c "import numpy"` measured in the same run (the issue-12 yardstick:
a cold compile should cost at most 1.2x that, and at most 0.30 s). The
yardstick is printed both ways: plain, and with OPENBLAS_NUM_THREADS=1
(and OMP/MKL), since numpy's OpenBLAS spins one thread per core at import
for nothing and the command line asks for one thread (cli.py), so the fair
comparison is with the one-thread import; each line gives its ratio to both.
Cases:

- sign: `step2vrml sign Καλημέρα -a default -o OUT.wrl`
- walk: `step2vrml gallery/body/walk.step default -o OUT.wrl`

each with STEP2VRML_CACHE=off (everything parsed from source) and with a
fresh cache folder warmed by one run first (the parsed avatar, stdlib and
grammar table read from step2vrml/cache.py's pickles). Each line gives its
ratio to `import numpy` and to the line before it. The outputs of the two
modes are compared byte for byte. Every process runs from .pyc files (written
under a private PYTHONPYCACHEPREFIX by a first, unmeasured run), as an installed
package does.

    python bench/cold_compile.py [--runs 7]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from childenv import installed_env  # bench/childenv.py: python puts this script's folder first on the path

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "sign Καλημέρα": ["sign", "Καλημέρα", "-a", "default", "-o", "{out}"],
    "walk": [str(ROOT / "gallery" / "body" / "walk.step"), "default", "-o", "{out}"],
}


def cpu_of(argv: list[str], env: dict[str, str]) -> float:
    """CPU seconds (user + system) of one child process running argv; it must succeed."""
    proc = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    err = proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode:
        raise SystemExit(f"{' '.join(argv)} failed ({proc.returncode}):\n{err.decode(errors='replace')}")
    return usage.ru_utime + usage.ru_stime


def median_cpu(argv: list[str], env: dict[str, str], runs: int) -> float:
    cpu_of(argv, env)  # a first run writes the .pyc files (and fills the cache when it is on)
    return statistics.median(cpu_of(argv, env) for _ in range(runs))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=7)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="step2vrml-bench-") as tmp:
        base = installed_env(Path(tmp) / "pyc")
        numpy_cpu = median_cpu([sys.executable, "-c", "import numpy"], base, args.runs)
        one_thread = dict(base, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
        numpy_one = median_cpu([sys.executable, "-c", "import numpy"], one_thread, args.runs)
        label = 'python -c "import numpy"'
        print(f"{label:<34} {numpy_cpu:6.3f} s CPU")
        print(f"{'  the same, OPENBLAS_NUM_THREADS=1':<34} {numpy_one:6.3f} s CPU")
        print(f"{'goal':<34} {0.30:6.3f} s CPU and at most 1.2x import numpy")
        previous = numpy_cpu
        outputs: dict[tuple[str, str], bytes] = {}
        for case, template in CASES.items():
            for mode in ("off", "on"):
                env = dict(base, STEP2VRML_CACHE="off" if mode == "off" else str(Path(tmp) / f"cache-{case[:4]}"))
                out = Path(tmp) / f"{case[:4]}-{mode}.wrl"
                argv = [sys.executable, "-m", "step2vrml", *(a.format(out=out) for a in template)]
                cpu = median_cpu(argv, env, args.runs)
                outputs[case, mode] = out.read_bytes()
                print(f"{case + ', cache ' + mode:<34} {cpu:6.3f} s CPU  {cpu / numpy_cpu:5.2f}x import numpy  "
                      f"{cpu / numpy_one:5.2f}x one-thread import numpy  {cpu / previous:5.2f}x the line above")
                previous = cpu
            same = outputs[case, "off"] == outputs[case, "on"]
            print(f"{'':<34} output bytes cache off == on: {same}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
