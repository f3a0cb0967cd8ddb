"""Prints how many GSL HamNoSys entries and NGT SiGML files read into a model, with warnings, and the time to read them (wall and CPU: the machine is shared)."""

from __future__ import annotations

import collections
import sys
import time
from pathlib import Path

from step2vrml.notation.lexicon import load_lexicon
from step2vrml.notation.sigml import read_sigml_text, write_gestural

SHARED = Path(__file__).resolve().parents[1] / ".." / "shared" / "sign-notation"


def main() -> None:
    for name in ("gsl-dicta-sign-hamnosys.json", "ngt-sigml"):
        start, cpu = time.perf_counter(), time.process_time()
        lex = load_lexicon(SHARED / name)
        read, read_cpu = time.perf_counter() - start, time.process_time() - cpu
        warned = [s for s in lex.signs if s.warnings]
        kinds = collections.Counter(w.message.split(": ", 1)[-1] + " " + w.symbol for s in warned for w in s.warnings)
        start = time.perf_counter()
        same = read_sigml_text(write_gestural(lex.signs).encode()) == lex.signs
        trip = time.perf_counter() - start
        print(f"{name}: {len(lex.signs)}/{len(lex.entries)} read into a model, {len(lex.errors)} errors, "
              f"{len(warned)} with warnings; read {read:.2f} s ({read_cpu:.2f} s CPU); round trip {'equal' if same else 'DIFFERENT'} "
              f"({trip:.2f} s)")
        for what, count in kinds.most_common(int(sys.argv[1]) if len(sys.argv) > 1 else 8):
            print(f"  {count:4d} {what}")


if __name__ == "__main__":
    main()
