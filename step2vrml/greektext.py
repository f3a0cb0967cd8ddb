"""Greek (or any) text in; the folded form that lookups compare out: accents stripped, lower case, final sigma as sigma, punctuation removed.

One rule for every stage that matches words: the sign planner (sign.py),
the notation lexicons' glosses (notation/lexicon.py), so «Ευχαριστώ!» in a
text finds the gloss ΕΥΧΑΡΙΣΤΩ whatever its accents and case.
"""

from __future__ import annotations

import re
import unicodedata

PUNCTUATION = re.compile(r"[^\w\s]|_", re.UNICODE)  # everything but letters, digits and spaces ('_' too)


def normalize(text: str) -> str:
    """Accents stripped, lower case, final sigma as sigma, punctuation removed, spaces collapsed."""
    decomposed = unicodedata.normalize("NFD", text)
    stripped = "".join(c for c in decomposed if not unicodedata.combining(c))
    lowered = unicodedata.normalize("NFC", stripped).lower().replace("ς", "σ")
    return " ".join(PUNCTUATION.sub(" ", lowered).split())
