"""The text a writer once wrote for one node or statement in; a stand-in for it that the writers copy out as that text.

A process that writes the same avatar many times (emit/avatar_text.py) keeps
the avatar's written text and puts a `Prewritten` where the avatar's nodes
stood: `vrml_writer` copies its lines (the first one after the prefix the
writer puts before a node there), `x3d_writer` builds a placeholder element
(`PLACEHOLDER`, never an X3D node name: it has a hyphen, so no reader makes
one) and `serialize` writes the lines in its place. The text is for one
place only: its nesting `level` (VRML) or element depth (XML) and its style;
writing it elsewhere is a ValueError, never a silently shifted file.
"""

from __future__ import annotations

import itertools
import weakref
from dataclasses import dataclass, field

PLACEHOLDER = "step2vrml-prewritten"
_SERIAL = itertools.count(1)
_BY_TOKEN: "weakref.WeakValueDictionary[str, Prewritten]" = weakref.WeakValueDictionary()


@dataclass(eq=False)
class Prewritten:
    """Written lines of one node or statement, for `style` ('vrml97', 'x3dv', 'xml', 'xml-open') at `level`."""

    lines: list[str]  # VRML: the first line without its prefix; XML: whole lines with their indent
    level: int  # VRML nesting level (two spaces each) or XML element depth
    style: str  # 'xml-open': written with end tags (`<Box></Box>`, X3DOM pages)
    token: str = field(default="", init=False)

    def __post_init__(self) -> None:
        self.token = str(next(_SERIAL))
        _BY_TOKEN[self.token] = self

    def __setstate__(self, state: dict) -> None:  # read from the user cache: a token of this process
        self.__dict__.update(state)
        self.__post_init__()

    def check(self, level: int, style: str) -> None:
        if level != self.level or style != self.style:
            raise ValueError(f"prewritten text for {self.style} level {self.level} written at "
                             f"{style} level {level}")


def by_token(token: str) -> Prewritten:
    """The live Prewritten a placeholder element names."""
    return _BY_TOKEN[token]
