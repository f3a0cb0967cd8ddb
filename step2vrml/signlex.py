"""A notation lexicon (HamNoSys JSON or a folder of SiGML: `step2vrml sign --lexicon`) in; its signs looked up by the words of their glosses and performed on a humanoid out, for step2vrml.sign.

Glosses are normalised the way sign.py normalises the text (accents
stripped, case folded, final sigma as sigma), so «ευχαριστώ» in a text finds
the Dicta-Sign gloss ΕΥΧΑΡΙΣΤΩ; a gloss of several words is matched before
single words, like the built-in lexicon's keys. Several entries may share a
gloss: the first readable one in the lexicon's order is signed. Each sign is
realised once per humanoid (notation/realise.py, `in_utterance`: it starts
from where the hands are and ends at its held posture), so a phrase
co-articulates as the built-in signs do.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from .avatar.model import Humanoid
from .diagnostics import Diagnostic, fail, warning


def lexicon_name(path: Path) -> str:
    """How metadata and pages name the lexicon (the Dicta-Sign GSL one by its credit line)."""
    return "Dicta-Sign lexicon (GSL)" if "dicta" in path.name.lower() else path.name


@dataclass
class NotationSigns:
    """The signs of one notation lexicon, by the normalised words of their glosses."""

    name: str  # how metadata names the lexicon: "Dicta-Sign lexicon (GSL)"
    path: Path
    index: dict[tuple[str, ...], object]  # normalised gloss words -> the notation LexEntry
    longest: int  # the most words in a gloss
    _performed: dict[tuple[str, int], tuple[str, list[Diagnostic]]] = field(default_factory=dict)

    @classmethod
    def load(cls, path: str | Path, normalize_words) -> "NotationSigns":
        from .notation.lexicon import load_lexicon

        path = Path(path)
        if not path.exists():
            raise fail(f"--lexicon '{path}' does not exist",
                       hint="a HamNoSys JSON lexicon (like the Dicta-Sign GSL one) or a folder of .sigml files")
        index: dict[tuple[str, ...], object] = {}
        for entry in load_lexicon(path).entries:
            words = tuple(normalize_words(entry.gloss))
            if entry.sign is not None and words:
                index.setdefault(words, entry)
        return cls(lexicon_name(path), path, index, max((len(k) for k in index), default=1))

    def perform(self, entry, humanoid: Humanoid) -> tuple[str, list[Diagnostic]]:
        """The STEP action performing `entry` on `humanoid` in a phrase, and the symbols it left out."""
        key = (entry.id, id(humanoid))
        if key not in self._performed:
            from .notation.realise import realise

            result = realise(entry.sign, humanoid, in_utterance=True)
            notes = [warning(f"{self.name} {entry.id} ({entry.gloss}): {p.message}")
                     for p in (*entry.sign.warnings, *result.problems)]
            self._performed[key] = (result.action, notes)
        return self._performed[key]
