"""Utterances of N built-in lexicon signs in, lexicon signs per CPU-second of one warm process printed out.

The `step2vrml sign` path in one process: the text is planned against the
lexicon (stdlib/gsl/lexicon.toml), performed, evaluated and emitted to
VRML97 on the default avatar. The words are the lexicon's signs in file
order, cycled to N, leaving out function words and the grammar's question
words, negators and future particles (they add markers, not signs); every
planned item is checked to be a lexicon sign. One short utterance warms
the process first (imports, the parsed stdlib); then each N is signed
--runs times and the median CPU time (time.process_time) is taken. The
issue-12 goal is at least 50 signs per CPU-second. `--clocks` defaults to
the `sign` command's default (shared clocks, motion/clockmodes.py).

    python bench/sign_throughput.py [--runs 3] [--sizes 20,50,100] [--clocks none|shared]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from step2vrml.avatar.loader import load_avatar  # noqa: E402
from step2vrml.emit import emit  # noqa: E402
from step2vrml.emit.common import EmitOptions  # noqa: E402
from step2vrml.motion.clockmodes import CLOCK_MODES, DEFAULT_CLOCKS  # noqa: E402
from step2vrml.motion.reduce import Reduction  # noqa: E402
from step2vrml.sign import Lexicon, sign_text  # noqa: E402


def sign_words(lexicon: Lexicon) -> list[str]:
    """One Greek word form per lexicon sign that plans as a plain sign (no function or grammar word)."""
    skip = lexicon.function_words | lexicon.question_words | lexicon.negators | lexicon.future_particles
    words = []
    for entry in lexicon.entries.values():
        key = entry.keys[0] if entry.keys else ()
        if len(key) == 1 and key[0] not in skip and not entry.function_word:
            words.append(key[0])
    return words


def utterance(words: list[str], n: int) -> str:
    return " ".join(words[i % len(words)] for i in range(n))


def sign_once(text: str, scene, humanoid, lexicon: Lexicon, expect: int, clocks: str) -> tuple[float, int]:
    """(CPU seconds, output bytes) of signing `text` and emitting it as VRML97."""
    started = time.process_time()
    result = sign_text(text, humanoid, lexicon=lexicon, reduction=Reduction(clocks=clocks))
    out = emit("wrl", scene, humanoid, [result.animation], EmitOptions(title="GSL: bench"), [])
    cpu = time.process_time() - started
    signs = sum(1 for item in result.items if item.kind == "sign")
    if signs != expect:
        raise SystemExit(f"planned {signs} signs for {expect} words: {[i.value for i in result.items]}")
    return cpu, len(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--sizes", default="20,50,100")
    ap.add_argument("--clocks", choices=CLOCK_MODES, default=DEFAULT_CLOCKS["sign"])
    args = ap.parse_args()
    lexicon = Lexicon.load()
    scene, humanoids = load_avatar("default")
    words = sign_words(lexicon)
    print(f"{len(words)} lexicon signs cycled, e.g. {' '.join(words[:6])} ...; --clocks {args.clocks}")
    sign_once(utterance(words, 3), scene, humanoids[0], lexicon, 3, args.clocks)  # warm: imports, stdlib
    previous = None
    for n in (int(s) for s in args.sizes.split(",")):
        text = utterance(words, n)
        runs = [sign_once(text, scene, humanoids[0], lexicon, n, args.clocks) for _ in range(args.runs)]
        cpu = statistics.median(r[0] for r in runs)
        rate = n / cpu
        ratio = f"  {rate / previous:5.2f}x the line above" if previous else ""
        print(f"{n:4d} signs  {cpu:7.3f} s CPU  {rate:7.1f} signs/CPU-s  {runs[0][1] / 1024:7.0f} KiB .wrl{ratio}")
        previous = rate
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
