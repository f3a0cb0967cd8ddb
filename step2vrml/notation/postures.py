"""One sign's postures (SiGML handconfig, locations, hand constellations) in; each hand's state (handshape, finger direction, palm, reference point) out, for realise.py.

`Postures` is the half of the realiser that reads postures into the two
`Hand`s; realise.py's `Realiser` adds the movements and writes the script.
The symbols a posture names but the realiser cannot perform become
`Problem`s (symbol and position) through `drop`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from ..motion import quat
from ..resources import STDLIB_DIR
from . import model as m
from . import space

HANDSHAPES = ("fist", "flat", "finger2", "finger23", "finger23spread", "finger2345", "pinch12", "pinchall",
              "pinch12open", "cee12", "ceeall", "cee12open")
THUMBS = ("out", "across", "opposed")
BENDS = ("bent", "round", "hooked", "dblbent", "dblhooked")
BEND_SYMBOL = {"bent": "hamfingerstraightmod", "round": "hamfingerbendmod", "hooked": "hamfingerhookmod",
               "dblbent": "hamdoublebent", "dblhooked": "hamdoublehooked"}
BASE_SYMBOL = {"flat": "hamflathand", "cee12open": "hamceeopen"}  # where the symbol is not ham + the SiGML name
GAP = {"touch": 0.08, "close": 0.2, None: 0.35}  # W between the two reference points of a constellation
CEE_OPENING = {"slack": "wide", "tight": "co"}  # SiGML ceeopening -> the curved fingers' state
_BASES = dict(re.findall(r"^ham_base\((\w+), \[([\w, ]+)\]", (STDLIB_DIR / "notation" / "hamnosys.step")
                         .read_text(encoding="utf-8"), re.MULTILINE))
BASE_FINGERS = {k: tuple(v.split(", ")) for k, v in _BASES.items()}  # base -> index..little states


@dataclass
class Hand:
    """What one hand is doing: its handshape, orientation and where its reference point is."""

    name: str  # "right" / "left"
    frame: space.HandFrame
    out: float  # +1 for the left hand (its own side is +X), -1 for the right
    base: str = "flat"
    thumb: str = "default"
    bend: str = "none"
    digits: tuple[tuple[int, str], ...] = ()
    fingers: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    palm: np.ndarray = field(default_factory=lambda: np.array([0.0, -1.0, 0.0]))
    point: np.ndarray | None = None
    turn: np.ndarray | None = None  # extra rotation from a wrist motion
    active: bool = False
    reference: np.ndarray | None = None  # (3,) wrist -> the hand part placed at the location, at rest; None: the palm
    where: str = "neutral space"  # the location as written, for the script's comments
    ext: str = "o"
    pal: str = "d"

    def describe(self) -> str:
        shape = " ".join(x for x in (BASE_SYMBOL.get(self.base, f"ham{self.base}"), "" if self.thumb == "default" else f"thumb {self.thumb}",
                                     "" if self.bend == "none" else self.bend) if x)
        return f"{self.name}: {shape}, hamextfinger{self.ext}, hampalm{self.pal}, {self.where}"

    def rotation(self) -> np.ndarray:
        q = self.frame.rotation(self.fingers, self.palm)
        return q if self.turn is None else quat.normalize(quat.mul(self.turn, q))


def _where(node) -> str:
    if getattr(node, "pos", None) is not None:
        return f"symbol {node.pos}"
    if getattr(node, "line", None) is not None:
        return f"line {node.line}"
    return "unknown position"


def _mirror_word(word: str) -> str:
    return word.translate(str.maketrans("lr", "rl"))


class Postures:
    """Reads postures into `self.hands` (the Realiser holds the state: hands, body, dominant, two)."""

    # ------------------------------------------------------------ problems

    def drop(self, symbol: str, node, what: str = "") -> None:
        msg = f"cannot perform {symbol} at {_where(node)}" + (f": {what}" if what else "")
        self.problems.append(m.Problem(msg, symbol, getattr(node, "pos", None), getattr(node, "line", None)))

    # ------------------------------------------------------------ postures

    def handconfig(self, hand: Hand, hc: m.HandConfig, mirror_of: bool = False) -> None:
        if hc.handshape is not None:
            if hc.handshape in HANDSHAPES:
                hand.base, hand.thumb, hand.bend, hand.digits = hc.handshape, "default", "none", ()
            else:
                self.drop(f"ham{hc.handshape}", hc, "unknown handshape")
        if hc.thumbpos is not None:
            if hc.thumbpos in THUMBS:
                hand.thumb = hc.thumbpos
            else:
                self.drop(f"hamthumb{hc.thumbpos}mod", hc)
        if hc.mainbend is not None:
            if hc.mainbend in BENDS:
                hand.bend = hc.mainbend
            else:
                self.drop(f"ham{hc.mainbend}", hc)
        digits = dict(hand.digits) if hc.handshape is None else {}
        for n in range(2, 6):
            bend = getattr(hc, f"bend{n}")
            if bend is not None:
                if bend in BENDS:
                    digits[n] = bend
                else:
                    self.drop(f"ham{bend}", hc)
        if hc.specialfingers:
            self.special(hand, hc, digits, mirror_of)
        if hc.exempteddigits:
            self.exempted(hand, hc, digits, mirror_of)
        if hc.ceeopening in CEE_OPENING:  # a C opened wider (slack) or closer (tight) than the base's
            for n, state in zip(range(2, 6), BASE_FINGERS.get(hand.base, ())):
                if state in ("cv", "wide"):
                    digits.setdefault(n, CEE_OPENING[hc.ceeopening])
        hand.digits = tuple(sorted(digits.items()))
        if hc.bend1 is not None and not mirror_of:
            self.drop(BEND_SYMBOL.get(hc.bend1, f"ham{hc.bend1}"), hc, "a bending of the thumb")
        if not mirror_of:
            for attr, symbol in (("thumbcontact", "hamthumb"), ("contactpair", "hamfinger")):
                if getattr(hc, attr) is not None:
                    self.drop(f"{attr} '{getattr(hc, attr)}'", hc, "selected or touching digits are not modelled")
        # (direction word, symbol prefix, Hand vector field, Hand word field)
        for word, prefix, vec_attr, word_attr in ((hc.extfidir, "hamextfinger", "fingers", "ext"),
                                                  (hc.palmor, "hampalm", "palm", "pal")):
            if word is None:
                continue
            v = space.direction(word)
            if v is None:
                self.drop(f"{prefix}{word}", hc)
            else:
                setattr(hand, vec_attr, self._mirrored(v, hand) if mirror_of else v)
                setattr(hand, word_attr, _mirror_word(word) if mirror_of else word)
        hand.turn = None
        if hc.handshape is not None or hc.mainbend is not None:
            hand.reference = None  # a new handshape: its fingers are no longer where the part was found

    def special(self, hand: Hand, hc: m.HandConfig, digits: dict, mirror_of: bool) -> None:
        """`specialfingers`: these digits take the base's selected state (its index's), the others its unselected one."""
        states = BASE_FINGERS.get(hand.base)
        wanted = {int(c) for c in hc.specialfingers if c in "2345"}
        if "1" in hc.specialfingers and not mirror_of:
            self.drop(f"specialfingers '{hc.specialfingers}'", hc, "the thumb as a selected finger is not modelled")
        if not states or not wanted:
            return
        chosen = states[0]
        others = next((s for s in states[1:] if s != chosen), "f" if chosen != "f" else "e")
        for n in range(2, 6):
            if n in wanted:
                digits[n] = digits.get(n) or (hand.bend if hand.bend != "none" else chosen)
            else:
                digits.setdefault(n, others)

    def exempted(self, hand: Hand, hc: m.HandConfig, digits: dict, mirror_of: bool) -> None:
        """`exempteddigits`: these fingers do not take part in the handshape: a selected one folds, a folded one stretches."""
        states = BASE_FINGERS.get(hand.base)
        if "1" in hc.exempteddigits and not mirror_of:
            self.drop(f"exempteddigits '{hc.exempteddigits}'", hc, "an exempted thumb is not modelled")
        if not states:
            return
        for c in hc.exempteddigits:
            if c in "2345":
                n = int(c)
                digits[n] = "e" if states[n - 2] == "f" else "f"

    def _mirrored(self, v: np.ndarray, hand: Hand) -> np.ndarray:
        return space.mirror(v)

    def location(self, hand: Hand, loc: m.LocationBodyArm, mirror_of: bool = False) -> None:
        name = loc.location
        if name is not None and name not in space.LOCATIONS:
            if not mirror_of:
                self.drop(f"ham{name}", loc, "not a place the realiser knows")
            name = None
        contact = "behind" if getattr(loc, "behind", False) else loc.contact
        if contact not in (None, "touch", "close", "armextended", "behind", "brushing", "interlock", "cross"):
            if not mirror_of:
                self.drop(f"ham{contact}", loc)
            contact = None
        side = loc.side
        if mirror_of and side:
            side = side.replace("left", "LEFT").replace("right", "left").replace("LEFT", "right")
        if self.two and side is None and name not in (None, "neutralspace") \
                and not (space.FACE.get(name) or space.BODY.get(name) or (0, 0, False))[2]:
            side = ("left" if hand.out > 0 else "right") + "_at"  # both hands at the midline: each at its side
        shoulder = np.asarray(self.h.joint(f"{hand.frame.side}_shoulder").center, float)
        reach = float(np.linalg.norm(hand.frame.wrist - shoulder))
        hand.point = space.target_point(self.body, name, hand.out, side, contact, reach, shoulder)
        hand.reference = self.part_offset(hand, loc.hand)
        part = "" if loc.hand is None or hand.reference is None else f"{loc.hand.location or ''}{loc.hand.digits or ''} at"
        hand.where = " ".join(x for x in (part, f"ham{name}" if name else "neutral space", side or "", contact or "")
                              if x)

    def part_offset(self, hand: Hand, part: m.LocationHand | None) -> np.ndarray | None:
        """Wrist -> the named part of the hand at rest; None (the palm's center) when it cannot be placed.

        A finger part is placed only when that finger is straight in the handshape
        (its rest geometry is then where it is); otherwise the palm's center stands in.
        """
        if part is None or part.location is None:
            return None
        frame = hand.frame
        if part.location in ("palm", "handback"):
            return frame.reference + frame.normal * (0.015 if part.location == "palm" else -0.015)
        digit = int(part.digits[0]) if part.digits and part.digits[0] in "2345" else 2
        states = BASE_FINGERS.get(hand.base, ())
        straight = len(states) == 4 and states[digit - 2] == "e" and hand.bend == "none" \
            and dict(hand.digits).get(digit, "e") == "e"
        joint = space.finger_point(self.h, frame.side, digit, part.location)
        if joint is None or not straight:
            return None
        return joint - frame.wrist

    def constellation(self, c: m.HandConstellation) -> None:
        dom, oth = self.hands[self.dominant], self.hands[self.other]
        loc = c.location
        name = loc.location if loc is not None else None
        if name is not None and name not in space.LOCATIONS:
            self.drop(f"ham{name}", loc, "not a place the realiser knows")
            name = None
        point, normal, _ = space.surface_point(self.body, name, 0.0)
        centre = point if name not in (None, "neutralspace") else np.array([self.body.shoulders[0], *point[1:]])
        if name not in (None, "neutralspace"):
            centre = centre + normal * space.DISTANCE[None] * self.w
        gap = GAP.get(c.contact if c.contact in GAP else None) * self.w
        for hand in (dom, oth):
            hand.point = centre + np.array([hand.out * gap / 2, 0.0, 0.0])
            hand.active = True
            hand.where = f"hands together ({c.contact or 'apart'}) at " + (f"ham{name}" if name else "neutral space")
        self.two = True

    def posture(self, item) -> bool:
        """Apply a posture item to the hands' state; False if `item` is not a posture."""
        dom, oth = self.hands[self.dominant], self.hands[self.other]
        if isinstance(item, m.HandConfig):
            self.handconfig(dom, item)
            if self.two:
                self.handconfig(oth, item, mirror_of=True)
        elif isinstance(item, m.SplitHandConfig):
            self.two = oth.active = True
            self.handconfig(dom, item.dominant)
            self.handconfig(oth, item.nondominant)
        elif isinstance(item, m.LocationBodyArm):
            self.location(dom, item)
            if self.two:
                self.location(oth, item, mirror_of=True)
        elif isinstance(item, m.SplitLocation):
            self.two = oth.active = True
            for hand, loc in ((dom, item.dominant), (oth, item.nondominant)):
                if isinstance(loc, m.LocationBodyArm):
                    self.location(hand, loc)
                else:
                    self.constellation(m.HandConstellation(contact=loc.contact, pos=loc.pos, line=loc.line))
        elif isinstance(item, m.HandConstellation):
            self.constellation(item)
        elif isinstance(item, m.LocationHand):  # the dominant hand at a part of the other hand
            self.constellation(m.HandConstellation(contact=item.contact, pos=item.pos, line=item.line))
        else:
            return False
        return True
