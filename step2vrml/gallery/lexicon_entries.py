"""A notation lexicon (HamNoSys JSON or a folder of SiGML, step2vrml.notation.lexicon) in; one gallery entry per sign out, in the "dicta" category (`step2vrml gallery --lexicon`).

Each entry compiles by realising its sign on the page's avatar
(notation/realise.py) and evaluating the generated STEP script, which the
page shows. Pages credit the lexicon by name (`credit`): for the Dicta-Sign
GSL lexicon "Dicta-Sign lexicon (GSL)", as its licence note in
../shared/sign-notation asks; another lexicon is credited by its file name.
The lexicon itself is read where the user keeps it and never copied into
the site, except the one HamNoSys string each page shows.
"""

from __future__ import annotations

import re
from pathlib import Path

from ..diagnostics import Span, fail
from .manifest import DEFAULT_VIEWPOINTS, Entry

CATEGORY = "dicta"
DICTA_CREDIT = "Dicta-Sign lexicon (GSL)"


def credit_for(path: Path) -> str:
    """How a page names the lexicon its sign comes from."""
    return DICTA_CREDIT if "dicta" in path.name.lower() else path.name


def lexicon_entries(path: str | Path, glosses: list[str] | None = None) -> list[Entry]:
    """Gallery entries for the signs of the lexicon at `path` (only those glossed `glosses`, when given)."""
    from ..notation.lexicon import load_lexicon, normalize

    path = Path(path)
    if not path.exists():
        raise fail(f"--lexicon '{path}' does not exist")
    lexicon = load_lexicon(path)
    wanted = None if not glosses else {normalize(g) for g in glosses}
    credit = credit_for(path)
    out = []
    for entry in lexicon.entries:
        if wanted is not None and normalize(entry.gloss) not in wanted:
            continue
        ident = "dicta-" + (re.sub(r"[^a-z0-9_-]", "-", entry.id.lower()).strip("-") or "sign")
        item = Entry(id=ident, title=entry.gloss or entry.id, category=CATEGORY,
                     description=f"{entry.gloss}: {credit}, entry {entry.id}.", script=None,
                     span=Span(str(path), 1, 1), kind="notation", certainty="dicta",
                     viewpoint=DEFAULT_VIEWPOINTS.get(CATEGORY), greek=entry.gloss,
                     raw={"lexicon": str(path), "id": entry.id, "gloss": entry.gloss,
                          "notation": entry.notation})
        item.notation = entry
        item.credit = credit
        if entry.sign is None:
            item.problem = entry.error.diagnostics[0] if entry.error else None
        out.append(item)
    if wanted is not None:
        found = {normalize(e.greek) for e in out}
        missing = sorted(g for g in glosses if normalize(g) not in found)
        if missing:
            raise fail(f"no sign glossed {', '.join(repr(g) for g in missing)} in the lexicon '{path}'")
    return out
