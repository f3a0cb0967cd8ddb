"""The typed sign model that both notation readers produce: frozen dataclasses whose string fields are SiGML gestural values.

The model *is* the content of a SiGML `hamgestural_sign`: each class is one
gestural element (its `TAG`), each plain field one attribute of that element
under the same name (a `bool` field is the attribute `"true"`, absent when
False; a `str | None` field is absent when None), and the fields typed as
model classes or tuples of them are the element's children. That makes the
gestural writer and reader two small generic walks (sigml.py) and the round
trip HamNoSys -> model -> gestural SiGML -> model exact.

Conventions of the values (SiGML gestural vocabulary):
- directions (`extfidir`, `direction`, circular `axis`) are strings of
  u/d (up/down), l/r (the signer's left/right), o/i (out from the body /
  in toward it): "u", "uo", "dl", ... A between-form (HamNoSys `hambetween`)
  is the first value plus a `second_...` field.
- palm orientation (`palmor`) uses u/d/l/r combined ("dl"), relative to the
  forearm as HamNoSys does; `rel_palmor` marks the relative form.
- handshapes: "fist", "flat", "finger2", "finger23", "finger23spread",
  "finger2345", "pinch12", "pinchall", "pinch12open", "cee12", "ceeall",
  "cee12open"; thumbpos "out" / "across" / "opposed"; bends "bent",
  "round", "hooked", "dblbent", "dblhooked"; digits are 1 (thumb) .. 5.
- locations: "head", "forehead", "chin", "shoulders", "chest", ...; side
  "left_at", "right_at", "left_beside", "right_beside", ...; contact
  "close", "touch", "armextended", ...

Canonical form: consecutive hand configurations that set different
attributes are one `HandConfig` (`merge_configs`; SiGML files often write
handshape, extended-finger direction and palm orientation as three
`<handconfig>`s), so both readers give the same shape.

Positions: every element keeps where it came from (`pos`, the 0-based index
of its first HamNoSys symbol; or `line`, the 1-based line of its SiGML
element). They are left out of equality (`compare=False`), so a sign read
from HamNoSys equals the same sign read back from the SiGML written from it.
"""

from __future__ import annotations

import dataclasses as dc
from dataclasses import dataclass, field
from typing import ClassVar, Union


def _pos() -> int | None:
    return field(default=None, compare=False, repr=False)  # type: ignore[return-value]


# every element: frozen, keyword-only, and shown by Node.__repr__ (only the fields it sets)
_element = dataclass(frozen=True, kw_only=True, repr=False)


@_element
class Node:
    """Base of every model element: its source position (not compared)."""

    TAG: ClassVar[str] = ""
    pos: int | None = _pos()  # 0-based symbol index in the HamNoSys string
    line: int | None = _pos()  # 1-based line of the SiGML element

    def __repr__(self) -> str:
        shown = ", ".join(f"{f.name}={getattr(self, f.name)!r}" for f in dc.fields(self)
                          if f.compare and getattr(self, f.name) != f.default)
        return f"{type(self).__name__}({shown})"


# ---------------------------------------------------------------- hand configuration


@_element
class HandConfig(Node):
    """`<handconfig>`: handshape, extended-finger direction and palm orientation (any subset).

    `second_*` fields are the other end of a HamNoSys between-form
    (`hamflathand hambetween hamfinger2345` = handshape "flat",
    second_handshape "finger2345"). `bend1`..`bend5` bend one digit,
    `mainbend` all the selected fingers; `specialfingers` / `exempteddigits`
    are digit strings ("23"); `contactpair`, `contactkind`, `thumbcontact`
    describe a pinch/contact between digits.
    """

    TAG: ClassVar[str] = "handconfig"
    handshape: str | None = None
    thumbpos: str | None = None
    mainbend: str | None = None
    ceeopening: str | None = None
    bend1: str | None = None
    bend2: str | None = None
    bend3: str | None = None
    bend4: str | None = None
    bend5: str | None = None
    specialfingers: str | None = None
    exempteddigits: str | None = None
    contactpair: str | None = None
    contactkind: str | None = None
    thumbcontact: str | None = None
    thumbenclosed: bool = False
    second_handshape: str | None = None
    second_thumbpos: str | None = None
    second_mainbend: str | None = None
    second_ceeopening: str | None = None
    extfidir: str | None = None
    second_extfidir: str | None = None
    palmor: str | None = None
    second_palmor: str | None = None
    rel_palmor: bool = False


@_element
class SplitHandConfig(Node):
    """`<split_handconfig>`: the two hands' configurations of a two-handed sign."""

    TAG: ClassVar[str] = "split_handconfig"
    dominant: HandConfig
    nondominant: HandConfig


# ---------------------------------------------------------------- locations


@_element
class LocationHand(Node):
    """`<location_hand>`: a part of a hand (`location` "tip", "palm", "thumbside" ...; `digits` "2").

    Inside a `HandConstellation` it is the touching part of each hand;
    inside `LocationBodyArm` it is the part of the active hand at that
    place; a nested `inner` is the second part of a between-form.
    """

    TAG: ClassVar[str] = "location_hand"
    location: str | None = None
    side: str | None = None
    digits: str | None = None
    contact: str | None = None
    second_location: str | None = None
    second_side: str | None = None
    second_digits: str | None = None
    inner: "LocationHand | None" = None


@_element
class LocationBodyArm(Node):
    """`<location_bodyarm>`: a place on the body, head or arm, or neutral space (`location` None).

    `side` is "left_at" / "right_at" / "left_beside" / "right_beside" (at or
    beside that side of the place) ...; `contact` the distance or contact
    ("close", "touch", "armextended", "brushing", "interlock", "cross");
    `second_location`/`second_side` the other end of a between-form;
    `hand` the part of the active hand in contact with the place (HamNoSys
    `hamseqbegin contact handpart hamseqend` after the place).
    """

    TAG: ClassVar[str] = "location_bodyarm"
    location: str | None = None
    side: str | None = None
    contact: str | None = None
    second_location: str | None = None
    second_side: str | None = None
    approx_location: bool = False
    behind: bool = False  # HamNoSys hambehind: behind the place
    hand: LocationHand | None = None


@_element
class SplitLocation(Node):
    """`<split_location>`: a separate location for each hand."""

    TAG: ClassVar[str] = "split_location"
    dominant: "LocationBodyArm | LocationHand"
    nondominant: "LocationBodyArm | LocationHand"


@_element
class HandConstellation(Node):
    """`<handconstellation>`: how the two hands are placed to each other (and where the pair is).

    `dominant_part`/`nondominant_part` are the hand parts that face or
    touch; `contact` "touch"/"close"/...; `location` where the pair is.
    """

    TAG: ClassVar[str] = "handconstellation"
    contact: str | None = None
    dominant_part: LocationHand | None = None
    nondominant_part: LocationHand | None = None
    location: LocationBodyArm | None = None


# ---------------------------------------------------------------- motions


@_element
class Manner(Node):
    """Shared motion manner flags: `fast`, `slow`, `tense`, `halt` (sudden stop), `rest`, `alternating`, `speed`."""

    fast: bool = False
    slow: bool = False
    tense: bool = False
    halt: bool = False
    rest: bool = False
    alternating: bool = False
    speed: str | None = None  # a tempo factor as written in SiGML ("1.2")


@_element
class DirectedMotion(Manner):
    """`<directedmotion>`: a straight move in `direction` ("u", "do", ...), `size` "small"/"big".

    `curve` ("u"/"d"/"l"/"r") and `curve_size` make it an arc;
    `zigzag_style` "zigzag"/"wavy" with `zigzag_size`; `ellipse_direction`
    an elliptic arc; `second_direction` the other end of a between-form.
    """

    TAG: ClassVar[str] = "directedmotion"
    direction: str
    second_direction: str | None = None
    size: str | None = None
    curve: str | None = None
    curve_size: str | None = None
    ellipse_direction: str | None = None
    zigzag_style: str | None = None
    zigzag_size: str | None = None
    increasing: bool = False
    decreasing: bool = False


@_element
class CircularMotion(Manner):
    """`<circularmotion>`: a circle about `axis` (the direction it faces), from clock position `start` to `end`.

    `clockplus` adds a further half turn; `size` "small"/"big";
    `ellipse_direction` flattens it; `increasing`/`decreasing` spiral.
    """

    TAG: ClassVar[str] = "circularmotion"
    axis: str
    second_axis: str | None = None
    start: str | None = None
    end: str | None = None
    clockplus: bool = False
    second_clockplus: bool = False
    size: str | None = None
    ellipse_direction: str | None = None
    increasing: bool = False
    decreasing: bool = False


@_element
class WristMotion(Manner):
    """`<wristmotion>`: `motion` "nodding", "swinging", "twisting", "stircw", "stirccw"; `size`."""

    TAG: ClassVar[str] = "wristmotion"
    motion: str
    size: str | None = None


@_element
class FingerPlay(Manner):
    """`<fingerplay>`: the fingers wiggle (`digits`: which, None for all)."""

    TAG: ClassVar[str] = "fingerplay"
    digits: str | None = None


@_element
class NoMotion(Node):
    """`<nomotion>`: the hand stays (the other hand of a split motion moves)."""

    TAG: ClassVar[str] = "nomotion"


@_element
class ChangePosture(Node):
    """`<changeposture>`: in a target, the posture that follows replaces the current one (HamNoSys `hamreplace`)."""

    TAG: ClassVar[str] = "changeposture"


@_element
class TgtMotion(Manner):
    """`<tgt_motion>`: a motion (or none) ending in a target posture: its `items` in order.

    Items are a motion, `ChangePosture` then `HandConfig`s (a handshape or
    orientation change), and/or the target location / constellation.
    """

    TAG: ClassVar[str] = "tgt_motion"
    items: "tuple[Item, ...]" = ()


@_element
class ParMotion(Manner):
    """`<par_motion>`: its `items` happen at the same time (HamNoSys `hamparbegin ... hamparend`)."""

    TAG: ClassVar[str] = "par_motion"
    items: "tuple[Item, ...]" = ()


@_element
class SeqMotion(Manner):
    """`<seq_motion>`: its `items` one after the other; `fused` when HamNoSys fuses them (`hamfusionbegin`)."""

    TAG: ClassVar[str] = "seq_motion"
    items: "tuple[Item, ...]" = ()
    fused: bool = False


@_element
class RptMotion(Manner):
    """`<rpt_motion>`: its `items` repeated.

    `repetition` "fromstart" (once more), "fromstart_several", "continue",
    "continue_several", "reverse" (back and forth); `second_repetition` a
    further repetition mark; `repetition_baseshift` the direction each
    repetition is shifted by.
    """

    TAG: ClassVar[str] = "rpt_motion"
    items: "tuple[Item, ...]" = ()
    repetition: str = "fromstart"
    second_repetition: str | None = None
    repetition_baseshift: str | None = None


@_element
class SplitMotion(Node):
    """`<split_motion>`: a different motion for each hand (HamNoSys `hamnondominant` inside brackets)."""

    TAG: ClassVar[str] = "split_motion"
    dominant: "Item"
    nondominant: "Item"


Motion = Union[
    DirectedMotion, CircularMotion, WristMotion, FingerPlay, NoMotion,
    TgtMotion, ParMotion, SeqMotion, RptMotion, SplitMotion,
]
Posture = Union[HandConfig, SplitHandConfig, LocationBodyArm, LocationHand, SplitLocation, HandConstellation]
Item = Union[Motion, Posture, ChangePosture, "SignManual"]


# ---------------------------------------------------------------- the sign


@_element
class SignManual(Node):
    """`<sign_manual>`: the manual part: postures then motions, in order (`items`).

    Symmetry: `both_hands` (a two-handed sign), `lr_symm` (mirrored left/
    right: HamNoSys `hamsymmlr`), `oi_symm` / `ud_symm`, `outofphase` (the
    hands alternate: `hamalternatingmotion` after the operator), `nondominant`
    (the sign is made by the non-dominant hand only). A compound sign is a
    `SignManual` whose items are `SignManual`s.
    """

    TAG: ClassVar[str] = "sign_manual"
    items: tuple[Item, ...] = ()
    both_hands: bool = False
    lr_symm: bool = False
    oi_symm: bool = False
    ud_symm: bool = False
    outofphase: bool = False
    nondominant: bool = False


@_element
class NonManualAction(Node):
    """One non-manual action: `TAG` is its kind (e.g. "mouth_picture", "eye_brows", "head_movement").

    `picture` is a mouthing (SAMPA), `movement` a coded movement ("RB",
    "SH", "L06"); `speed`/`amount` are factors as written ("0.7").
    """

    kind: str
    picture: str | None = None
    movement: str | None = None
    direction: str | None = None
    speed: str | None = None
    amount: str | None = None


@_element
class NonManualGroup(Node):
    """A tier's parallel group (`mouthing_par`, `head_par`, `facial_expr_par`) or a tier itself (`kind` "head_tier" ...)."""

    kind: str
    items: "tuple[NonManualAction | NonManualGroup, ...]" = ()


@dataclass(frozen=True)
class Problem:
    """A warning about one symbol: what it is and where (`pos`, 0-based symbol index; or SiGML `line`)."""

    message: str
    symbol: str
    pos: int | None = None
    line: int | None = None


@_element
class Sign(Node):
    """One sign: its gloss, the manual part and the non-manual tiers (a `hamgestural_sign`).

    `source` names where it came from ("gsl.json: gsl_2", "ngt-sigml/1.sigml");
    `warnings` are symbols read but dropped (e.g. `hamversion40`, `hametc`);
    neither is compared.
    """

    TAG: ClassVar[str] = "hamgestural_sign"
    gloss: str
    manual: SignManual
    nonmanual: tuple[NonManualGroup, ...] = ()
    source: str = field(default="", compare=False)
    warnings: tuple[Problem, ...] = field(default=(), compare=False)


# ---------------------------------------------------------------- canonical form


def _set_fields(node: Node) -> dict:
    return {f.name: getattr(node, f.name) for f in dc.fields(node)
            if f.compare and getattr(node, f.name) != f.default}


def _merged(a: Node, b: Node) -> "Node | None":
    """`a` and `b` as one element when they set disjoint attributes (a handshape, then an orientation)."""
    if isinstance(a, HandConfig) and isinstance(b, HandConfig):
        fa, fb = _set_fields(a), _set_fields(b)
        return None if fa.keys() & fb.keys() else dc.replace(a, **fb)
    if isinstance(a, SplitHandConfig) and isinstance(b, SplitHandConfig):
        dom, nondom = _merged(a.dominant, b.dominant), _merged(a.nondominant, b.nondominant)
        return None if dom is None or nondom is None else dc.replace(a, dominant=dom, nondominant=nondom)
    return None


def merge_configs(items: list) -> tuple:
    """Consecutive hand configurations that complete each other as one (SiGML writes handshape,
    extended-finger direction and palm orientation as three `<handconfig>`s; the model has one)."""
    out: list = []
    for item in items:
        joined = _merged(out[-1], item) if out else None
        if joined is None:
            out.append(item)
        else:
            out[-1] = joined
    return tuple(out)
