"""Chains of avatar files that each Inline the next twice in; the time to load (or to refuse) each chain printed out.

Level n holds 2**n copies of the leaf. Each file is read and parsed once
(avatar/inline.py), so the time grows with the nodes made, and a chain
deeper than MAX_INLINED_NODES allows stops with a located error instead of
hanging (before: 14 levels took 11.6 s, 30 levels never finished).

    python bench/inline_chain.py
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from step2vrml.avatar.inline import MAX_INLINED_NODES, load_inlined
from step2vrml.diagnostics import StepError


def chain(folder: Path, levels: int) -> Path:
    for i in range(levels + 1):
        body = (f'Inline {{ url "f{i + 1}.wrl" }} Inline {{ url "f{i + 1}.wrl" }}' if i < levels
                else "Shape { geometry Box { } }")
        (folder / f"f{i}.wrl").write_text(f"#VRML V2.0 utf8\nDEF N{i} Group {{ children [ {body} ] }}\n")
    return folder / "f0.wrl"


def main() -> None:
    print(f"bound: {MAX_INLINED_NODES} nodes added by Inlines")
    for levels in (8, 10, 12, 14, 30):
        with tempfile.TemporaryDirectory() as tmp:
            top = chain(Path(tmp), levels)
            started = time.perf_counter()
            try:
                scene = load_inlined(top)
                outcome = f"{sum(1 for _ in scene.nodes())} nodes"
            except StepError as err:
                outcome = f"refused: {err.diagnostics[0].message}"
            print(f"{levels:3d} levels: {time.perf_counter() - started:7.2f} s  {outcome}")


if __name__ == "__main__":
    main()
