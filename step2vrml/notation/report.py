"""A lexicon (step2vrml.notation.lexicon) and a humanoid in; how many entries were realised fully, with dropped symbols, or not at all, and which symbols were dropped how often, out. Also `evaluate_script`: a realised script in, its Animation out.

An entry is *full* when neither the reader nor the realiser left a symbol
out, *partial* when some were (each counted in `dropped` by its HamNoSys
name, or by the SiGML attribute and value where no single symbol names it),
*failed* when the reader rejected it or the realiser could not make a
script. The report realises the scripts but does not evaluate them (that
is `evaluate_script`, about half a second per sign): the tests and
bench/notation.py evaluate samples.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

from ..avatar.model import Humanoid
from ..diagnostics import SOURCES, StepError
from .lexicon import Lexicon
from .realise import realise


@dataclass
class Report:
    entries: int = 0
    full: int = 0
    partial: int = 0
    failed: int = 0
    dropped: Counter = field(default_factory=Counter)  # symbol name -> how many times it was left out
    most_dropped: int = 0  # the most symbols left out of one realised entry
    per_entry: dict[str, int] = field(default_factory=dict)  # entry id -> symbols left out (-1: failed)

    def as_json(self) -> dict:
        return {"entries": self.entries, "full": self.full, "partial": self.partial, "failed": self.failed,
                "dropped": dict(sorted(self.dropped.items(), key=lambda kv: (-kv[1], kv[0])))}

    def lines(self) -> list[str]:
        share = (self.full + self.partial) / self.entries if self.entries else 0.0
        head = (f"{self.entries} entries: {self.full} realised fully, {self.partial} with dropped symbols, "
                f"{self.failed} not at all ({100 * share:.1f}% realised)")
        out = [head]
        out += [f"  {name}: dropped {n} time{'s' if n != 1 else ''}"
                for name, n in sorted(self.dropped.items(), key=lambda kv: (-kv[1], kv[0]))]
        return out


def report(lexicon: Lexicon, humanoid: Humanoid) -> Report:
    rep = Report()
    for entry in lexicon.entries:
        rep.entries += 1
        if entry.sign is None:
            rep.failed += 1
            rep.per_entry[entry.id] = -1
            continue
        try:
            result = realise(entry.sign, humanoid)
        except StepError:
            rep.failed += 1
            rep.per_entry[entry.id] = -1
            continue
        symbols = [p.symbol for p in (*entry.sign.warnings, *result.problems)]
        rep.per_entry[entry.id] = len(symbols)
        rep.dropped.update(symbols)
        rep.most_dropped = max(rep.most_dropped, len(symbols))
        if symbols:
            rep.partial += 1
        else:
            rep.full += 1
    return rep


def evaluate_script(script: str, humanoid: Humanoid, name: str = "sign", source: str = "<notation>",
                    reduction=None):
    """The Animation of a realised script (`Realisation.script`) on the humanoid it was made for (the standard
    library loaded); `reduction`: a motion.reduce.Reduction (None: the default)."""
    from ..evaluate import evaluate
    from ..step.library import stdlib_programs
    from ..step.parser import parse

    SOURCES.add(source, script)
    extra = {} if reduction is None else {"reduction": reduction}
    return evaluate(parse(script, source), humanoid, library=stdlib_programs(), name=name, **extra)
