"""A parsed HamNoSys tree (hamnosys.lark) in, the model `Sign` out: the runs of symbols between brackets given their meaning.

A sign part is read left to right: first its posture (hand configuration:
handshape with thumb, bending, finger selection and between-shape, then
extended-finger direction and palm orientation; then location with side,
between-place and contact, or the two hands' constellation), then its
motions. Decisions, where HamNoSys leaves the reading to context:
- A bracket before the first motion whose branches start with handshape or
  orientation symbols is a `SplitHandConfig`; with body places a
  `SplitLocation`; with hand parts (then a contact) a `HandConstellation`.
  After a motion, such a posture (or a plain location/contact) is the
  motion's target (`TgtMotion`).
- A motion bracket with `hamplus` is a `SplitMotion` (dominant +
  non-dominant), without it a `ParMotion`; `hamseqbegin` a `SeqMotion`,
  `hamfusionbegin` a fused one. A seq bracket in the posture is the part of
  the hand that touches the location (`LocationBodyArm.hand`).
- `hamreplace` + hand configuration is a `TgtMotion(ChangePosture,
  HandConfig)`. A repetition wraps the motions read so far at its level
  (a second repetition symbol fills `second_repetition`).
- Consecutive direction symbols join into one value ("u" + "o" = "uo"), as
  the gestural values do. `hamlrat`/`hamlrbeside` give "right_at"/
  "right_beside" (the dominant hand's side, right for a right-handed signer).
- A symbol not understood where it stands is a warning naming it and its
  index, and is skipped.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from lark import Token, Tree

from . import model as m
from .symbols import Tok

_HANDCONFIG = {"handshape", "thumb", "bend", "extfidir", "palmor"}
_LOCATION = {"place", "side", "handpart", "digit", "fingerpart", "contact"}
_ARM = {"upperarm", "elbow", "elbowinside", "lowerarm"}
_MOTION = {"move", "circle", "wrist", "fingerplay", "nomotion", "replace"}


@dataclass
class Group:
    """A bracket: `kind` "par" / "seq" / "fusion", its `branches` (split by hamplus), the opening `tok`."""

    kind: str
    branches: list[list["Group | Tok"]]
    tok: Tok


def _elements(node: Tree, toks: list[Tok]) -> list["Group | Tok"]:
    """The tree as symbols and bracket groups (a lark token's `start_pos` is its symbol index)."""
    out: list[Group | Tok] = []
    for child in node.children:
        if isinstance(child, Token):
            continue
        if child.data == "atom":
            out.append(toks[child.children[0].start_pos])
        elif child.data in ("par", "seq", "fusion"):
            branches = [_elements(b, toks) for b in child.children if isinstance(b, Tree)]
            out.append(Group(child.data, branches, toks[child.children[0].start_pos]))
        else:
            out.extend(_elements(child, toks))
    return out


def _first_cls(els: list) -> str:
    for e in els:
        if isinstance(e, Tok):
            return e.sym.cls if e.sym.cls != "between" else "?"
        return "group:" + _first_cls(e.branches[0]) if e.branches else "?"
    return ""


@dataclass
class _Reader:
    """Reads one level of elements into model items; warnings collect on the shared list."""

    warnings: list
    els: list = field(default_factory=list)
    i: int = 0

    def warn(self, tok: Tok, why: str) -> None:
        self.warnings.append(m.Problem(f"{tok.label}: {why}; ignored", tok.sym.name, pos=tok.index))

    def peek(self) -> "Tok | Group | None":
        return self.els[self.i] if self.i < len(self.els) else None

    def peek_cls(self, *classes: str) -> bool:
        e = self.peek()
        return isinstance(e, Tok) and e.sym.cls in classes

    def take(self) -> Tok:
        tok = self.els[self.i]
        self.i += 1
        return tok

    # ------------------------------------------------------------ postures

    def handconfig(self) -> m.HandConfig:
        """Handshape (+ between-shape), then extended-finger direction and palm orientation, each optional."""
        start = self.peek()
        d: dict = {}
        if self.peek_cls("handshape", "thumb", "bend"):
            self._handshape(d, "")
            if self.peek_cls("between") and self._next_cls() in ("handshape", "thumb", "bend"):
                self.take()
                self._handshape(d, "second_")
        for key in ("extfidir", "palmor"):
            if self.peek_cls(key):
                d[key] = self._direction(key)
                if self.peek_cls("between") and self._next_cls() == key:
                    self.take()
                    d["second_" + key] = self._direction(key)
        if self.peek_cls("misc") and self.peek().sym.value == "orirelative":
            self.take()
            d["rel_palmor"] = True
        return m.HandConfig(**d, pos=start.index if isinstance(start, Tok) else None)

    def _next_cls(self) -> str:
        e = self.els[self.i + 1] if self.i + 1 < len(self.els) else None
        return e.sym.cls if isinstance(e, Tok) else ""

    def _handshape(self, d: dict, pre: str) -> None:
        """Base shape, thumb, bending, finger selection (the `second_` shape of a between-form takes no digits).

        A digit followed by a bending symbol bends that digit (`bendN`); digit,
        finger part, digit is a crossing (`contactpair`, `contactkind`); other
        digits select fingers (`specialfingers`), or, after a main bending,
        exempt them from it (`exempteddigits`); a finger part alone is where
        the thumb touches (`thumbcontact`). Digits after a between-shape
        belong to the whole handshape (HamNoSys gives the second shape only
        its class, bending and thumb). On a cee shape the thumb symbol gives
        the opening (across "tight", opposed "slack").
        """
        if self.peek_cls("handshape"):
            d[pre + "handshape"] = self.take().sym.value
        cee = d.get(pre + "handshape", "").startswith("cee")
        while self.peek_cls("thumb", "bend", "digit", "fingerpart", "size"):
            tok = self.take()
            cls, value = tok.sym.cls, tok.sym.value
            if cls == "thumb" and cee and value != "out" and pre + "ceeopening" not in d:
                d[pre + "ceeopening"] = "tight" if value == "across" else "slack"
            elif cls == "thumb" and pre + "thumbpos" not in d and not cee:
                d[pre + "thumbpos"] = value
            elif cls == "bend" and pre + "mainbend" not in d:
                d[pre + "mainbend"] = value
            elif cls == "digit":
                self._digit(d, tok)
            elif cls == "fingerpart" and "thumbcontact" not in d:
                d["thumbcontact"] = value  # the part of a finger the thumb touches
            elif cls == "size" and cee and pre + "ceeopening" not in d:
                d[pre + "ceeopening"] = "slack" if value == "big" else "tight"
            else:
                self.warn(tok, "not understood in this handshape")

    def _digit(self, d: dict, tok: Tok) -> None:
        """A digit in a handshape: its own bending, a crossing pair, or a finger selection / exemption."""
        value = tok.sym.value
        if self.peek_cls("bend") and f"bend{value}" not in d:
            d[f"bend{value}"] = self.take().sym.value
        elif self.peek_cls("fingerpart") and self._next_cls() == "digit" and "contactpair" not in d:
            d["contactkind"] = self.take().sym.value  # digit, part, digit: two fingers crossing
            d["contactpair"] = value + self.take().sym.value
        else:
            key = "exempteddigits" if "mainbend" in d or value == "1" else "specialfingers"
            d[key] = d.get(key, "") + value

    def _direction(self, cls: str) -> str:
        value = ""
        while self.peek_cls(cls):
            value += self.take().sym.value
        return value

    def location(self) -> "m.LocationBodyArm | m.LocationHand | m.HandConstellation":
        """Place, side, between-place, contact; or a hand part; or a contact alone (the hands' constellation)."""
        start = self.peek()
        if self.peek_cls("contact"):
            return m.HandConstellation(contact=self.take().sym.value, pos=start.index)
        if self.peek_cls("handpart", "digit", "fingerpart") or \
                (self.peek_cls("side") and self._next_cls() in ("handpart", "digit", "fingerpart")):
            return self._hand_location()
        d: dict = {}
        self._place(d, "")
        if self.peek_cls("between") and self._next_cls() in ("place", "side"):
            self.take()
            self._place(d, "second_")
        while self.peek_cls("contact") and "contact" not in d:
            tok = self.take()
            if tok.sym.value == "behind":
                d["behind"] = True
            else:
                d["contact"] = tok.sym.value
        if isinstance(self.peek(), Group) and self.peek().kind == "seq" and \
                _first_cls(self.peek().branches[0]) in _LOCATION:
            inner = _Reader(self.warnings, self.take().branches[0])
            if inner.peek_cls("contact") and "contact" not in d:
                d["contact"] = inner.take().sym.value  # the contact is the place's, the part the hand's
            d["hand"] = inner._two_part()
            inner.rest()
        return m.LocationBodyArm(**d, pos=start.index)

    def _place(self, d: dict, pre: str) -> None:
        while self.peek_cls("place", "side"):
            tok = self.take()
            if tok.sym.cls == "place" and pre + "location" not in d:
                if tok.sym.value != "neutralspace":
                    d[pre + "location"] = tok.sym.value
            elif tok.sym.cls == "side" and pre + "side" not in d:
                d[pre + "side"] = "right_" + tok.sym.value
            else:
                self.warn(tok, "a second place or side")
            if d.get(pre + "location") in _ARM and self.peek_cls("handpart") and \
                    self.peek().sym.value in ("palm", "handback") and pre + "side" not in d:
                d[pre + "side"] = "palmar" if self.take().sym.value == "palm" else "dorsal"  # of the arm

    def _hand_location(self) -> m.LocationHand:
        start = self.peek()
        d: dict = {}
        pre = ""
        while self.peek_cls("handpart", "digit", "fingerpart", "side", "contact", "between"):
            tok = self.take()
            cls, value = tok.sym.cls, tok.sym.value
            key = {"handpart": "location", "fingerpart": "location", "side": "side", "contact": "contact"}.get(cls)
            if cls == "between" and not pre:
                pre = "second_"
            elif cls == "digit":
                d[pre + "digits"] = d.get(pre + "digits", "") + value
            elif key == "side" and pre + "side" not in d:
                d[pre + "side"] = "right_" + value
            elif key == "contact" and "contact" not in d:
                d["contact"] = value
            elif key == "location" and pre + "location" not in d:
                d[pre + "location"] = value
            elif key == "location" or (cls == "digit" and pre + "location" in d):
                self.i -= 1  # a second hand part: the next location
                break
            else:
                self.warn(tok, "not understood in this hand location")
        return m.LocationHand(**d, pos=start.index if isinstance(start, Tok) else None)

    def posture_group(self, group: Group) -> m.Item:
        """A bracket of postures: split hand configurations, split locations or a hand constellation."""
        pos = group.tok.index
        first, second = (_Reader(self.warnings, b) for b in group.branches[:2])
        for extra in group.branches[2:]:
            if extra:
                self.warn(extra[0] if isinstance(extra[0], Tok) else extra[0].tok, "a third hand")
        kind = _first_cls(group.branches[0])
        if kind in _HANDCONFIG:
            split = m.SplitHandConfig(dominant=first.handconfig(), nondominant=second.handconfig(), pos=pos)
            first.rest(), second.rest()
            return split
        if kind in ("place", "side"):
            split = m.SplitLocation(dominant=first.location(), nondominant=second.location(), pos=pos)
            first.rest(), second.rest()
            return split
        dom, nondom = first._two_part(), second._two_part()
        first.rest(), second.rest()
        d: dict = {"dominant_part": dom, "nondominant_part": nondom}
        if self.peek_cls("contact"):
            d["contact"] = self.take().sym.value
        if self.peek_cls("place", "side"):
            d["location"] = self.location()
        return m.HandConstellation(**d, pos=pos)

    def _two_part(self) -> m.LocationHand:
        """A hand part, and a second one it lies on (`inner`: "middlefinger midjoint, palm")."""
        part = self._hand_location()
        if self.peek_cls("handpart", "digit", "fingerpart"):
            part = _replace(part, inner=self._hand_location())
        return part

    def rest(self) -> None:
        for e in self.els[self.i:]:
            self.warn(e if isinstance(e, Tok) else e.tok, "left over in this bracket")
        self.i = len(self.els)

    # ------------------------------------------------------------ motions

    def motion(self) -> m.Item:
        tok = self.take()
        cls, value, pos = tok.sym.cls, tok.sym.value, tok.index
        if cls == "move":
            d = self._modifiers({"direction": value}, "second_direction", "move")
            return m.DirectedMotion(**d, pos=pos)
        if cls == "circle":
            d = self._modifiers({"axis": value}, "second_axis", "circle")
            return m.CircularMotion(**d, pos=pos)
        if cls == "wrist":
            return m.WristMotion(**self._modifiers({"motion": value}, None, ""), pos=pos)
        if cls == "fingerplay":
            d: dict = {}
            while self.peek_cls("digit"):
                d["digits"] = d.get("digits", "") + self.take().sym.value
            return m.FingerPlay(**self._modifiers(d, None, ""), pos=pos)
        if cls == "nomotion":
            return m.NoMotion(pos=pos)
        # hamreplace: a new hand configuration (and/or hand location) as a target
        items: list[m.Item] = [m.ChangePosture(pos=pos)]
        if self.peek_cls(*_HANDCONFIG):
            items.append(self.handconfig())
        elif isinstance(self.peek(), Group) and _first_cls(self.peek().branches[0]) in _HANDCONFIG:
            items.append(self.posture_group(self.take()))
        else:
            self.warn(tok, "a replacement with no hand configuration after it")
            return m.NoMotion(pos=pos)
        return m.TgtMotion(items=tuple(items), pos=pos)

    def _modifiers(self, d: dict, second: str | None, cls: str) -> dict:
        """Size, arc, zigzag, ellipse, clock, manner and growth symbols after a motion."""
        while True:
            e = self.peek()
            if not isinstance(e, Tok):
                return d
            c, v = e.sym.cls, e.sym.value
            if c == "between" and second and self._next_cls() == cls and second not in d:
                self.take()
                d[second] = self.take().sym.value
            elif c == "size":
                d["curve_size" if "curve" in d and "curve_size" not in d else "size"] = self.take().sym.value
            elif c == "arc" and cls == "move" and "curve" not in d:
                d["curve"] = self.take().sym.value
            elif c == "zigzag" and cls == "move" and "zigzag_style" not in d:
                d["zigzag_style"] = "wavy" if self.take().sym.value == "wavy" else "zigzag"
            elif c == "ellipse" and cls in ("move", "circle") and "ellipse_direction" not in d:
                d["ellipse_direction"] = self.take().sym.value
            elif c == "clock" and cls == "circle":
                self._clock(d, self.take())
            elif c in ("manner", "growth", "alternating"):
                d[v if c != "alternating" else "alternating"] = True
                self.take()
            else:
                return d

    def _clock(self, d: dict, tok: Tok) -> None:
        v = tok.sym.value
        if v == "full":
            d["second_clockplus" if "clockplus" in d else "clockplus"] = True
        elif "start" not in d:
            d["start"] = v
        elif "end" not in d:
            d["end"] = v
        else:
            self.warn(tok, "a third clock position")

    def motion_group(self, group: Group) -> m.Item:
        pos = group.tok.index
        branches = [_Reader(self.warnings, b).read() for b in group.branches]
        if group.kind in ("seq", "fusion"):
            return m.SeqMotion(items=tuple(branches[0]), fused=group.kind == "fusion", pos=pos)
        if len(branches) == 1:
            return m.ParMotion(items=tuple(branches[0]), pos=pos)
        one = [b[0] if len(b) == 1 else m.SeqMotion(items=tuple(b), pos=pos) for b in branches[:2]]
        return m.SplitMotion(dominant=one[0], nondominant=one[1], pos=pos)

    # ------------------------------------------------------------ the level

    def read(self) -> list[m.Item]:
        """This level's items: postures first, then motions (a posture after a motion is its target)."""
        items: list[m.Item] = []
        started = None  # index in items where the motions start
        while self.i < len(self.els):
            e = self.peek()
            if isinstance(e, Group) and started is not None and _is_baseshift(e):
                self._baseshift(items, started, self.take())
                started = len(items) - 1
                continue
            if isinstance(e, Group):
                kind = _first_cls(e.branches[0]) if e.branches else ""
                if kind in _HANDCONFIG | _LOCATION and len(e.branches) > 1:
                    self._posture(items, started, self.posture_group(self.take()))
                else:
                    started = len(items) if started is None else started
                    items.append(self.motion_group(self.take()))
                continue
            cls = e.sym.cls
            if cls in _HANDCONFIG:
                self._posture(items, started, self.handconfig())
            elif cls in ("place", "side", "handpart", "digit", "fingerpart", "contact"):
                self._posture(items, started, self.location())
            elif cls in _MOTION:
                started = len(items) if started is None else started
                items.append(self.motion())
            elif cls == "repeat" and started is not None:
                self._repeat(items, started)
                started = len(items) - 1
            elif cls in ("alternating", "manner") and items and isinstance(items[-1], m.Manner):
                self.take()
                items[-1] = _replace(items[-1], **{e.sym.value if cls == "manner" else cls: True})
            else:
                self.warn(self.take(), "not understood here")
        return list(m.merge_configs(items))

    def _posture(self, items: list, started: "int | None", item: m.Item) -> None:
        """Before any motion a posture is part of the start; after one it is the last motion's target."""
        if started is None or not items:
            items.append(item)
            return
        last = items[-1]
        if isinstance(last, m.TgtMotion):
            items[-1] = _replace(last, items=m.merge_configs(last.items + (item,)))
        else:
            items[-1] = m.TgtMotion(items=(last, item), pos=last.pos)

    def _baseshift(self, items: list, started: int, group: Group) -> None:
        """`hamseqbegin repeat move hamseqend`: a repetition, each time shifted along the move."""
        inner = _Reader(self.warnings, group.branches[0])
        tok = inner.take()
        move = inner.take()
        while inner.peek_cls("size"):
            inner.take()
        inner.rest()
        body = tuple(items[started:])
        del items[started:]
        items.append(m.RptMotion(items=body, repetition=tok.sym.value, repetition_baseshift=move.sym.value,
                                 pos=tok.index))

    def _repeat(self, items: list, started: int) -> None:
        tok = self.take()
        value = tok.sym.value
        last = items[-1]
        if len(items) - started == 1 and isinstance(last, m.RptMotion) and last.second_repetition is None:
            items[-1] = _replace(last, second_repetition=value)
            return
        body = tuple(items[started:])
        del items[started:]
        items.append(m.RptMotion(items=body, repetition=value, pos=tok.index))


def _is_baseshift(group: Group) -> bool:
    els = group.branches[0] if group.kind == "seq" else []
    return len(els) >= 2 and all(isinstance(e, Tok) for e in els[:2]) and \
        els[0].sym.cls == "repeat" and els[1].sym.cls == "move"


def _replace(node, **changes):
    return dataclasses.replace(node, **changes)


def _sign_part(node: Tree, toks: list[Tok], warnings: list) -> m.SignManual:
    els = _elements(node, toks)
    flags: dict = {}
    head = node.children[0] if node.children and isinstance(node.children[0], Token) else None
    sym = toks[head.start_pos] if head is not None else None  # the symmetry operator
    if sym is not None:
        flags["both_hands"] = True
        if sym.sym.value == "lr":
            flags["lr_symm"] = True
    reader = _Reader(warnings, els)
    while reader.peek_cls("alternating", "nondominant", "size", "manner"):
        tok = reader.take()
        if tok.sym.cls == "alternating" and sym is not None:
            flags["outofphase"] = True
        elif tok.sym.cls == "nondominant":
            flags["nondominant"] = True
        else:
            reader.warn(tok, "not understood at the start of a sign")
    pos = sym.index if sym is not None else (els[0].index if els and isinstance(els[0], Tok) else None)
    return m.SignManual(items=tuple(reader.read()), **flags, pos=pos)


def build_sign(tree: Tree, toks: list[Tok], gloss: str, source: str) -> m.Sign:
    """The model of a parsed string: one `SignManual`, or a compound (a `SignManual` of parts)."""
    warnings: list = []
    parts = [_sign_part(child, toks, warnings) for child in tree.children if isinstance(child, Tree)]
    manual = parts[0] if len(parts) == 1 else m.SignManual(items=tuple(parts), pos=0)
    if gloss:
        warnings = [_replace(w, message=f"gloss {gloss}, {w.message}") for w in warnings]
    return m.Sign(gloss=gloss, manual=manual, source=source, warnings=tuple(warnings), pos=0)
