"""SiGML XML in (`hns_sign`: HamNoSys as `<ham...>` elements; `hamgestural_sign`: gestural XML with non-manual tiers), model `Sign`s out; and model `Sign`s out as gestural SiGML.

The model classes are the gestural elements (model.py), so both ways are
one generic walk over the dataclass fields: plain fields are attributes
(bool as "true"), `items` the children in order, and the few single-child
fields (`CHILD_FIELDS`) named children. The writer is deterministic
(attributes in field order, two-space indentation, LF).

XML is read safely: no DTD (a DOCTYPE is an error), no entity expansion, no network, no huge-tree
mode, at most `MAX_BYTES`, elements nested at most `MAX_DEPTH` deep. A malformed file, an unknown element or
attribute is a `StepError` at `file:line:col` (did-you-mean on names).
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache
from pathlib import Path

from lxml import etree

from ..diagnostics import Span, StepError, did_you_mean, fail
from . import model as m
from .hamnosys import read_hamnosys

MAX_DEPTH = 32  # nesting of gestural elements; the NGT files nest at most 6 deep
MAX_BYTES = 16 << 20  # one sign is a few kB; a whole lexicon in one file about 1 MB
_NODE_TYPES = (
    m.HandConfig, m.SplitHandConfig, m.LocationHand, m.LocationBodyArm, m.SplitLocation,
    m.HandConstellation, m.DirectedMotion, m.CircularMotion, m.WristMotion, m.FingerPlay,
    m.NoMotion, m.ChangePosture, m.TgtMotion, m.ParMotion, m.SeqMotion, m.RptMotion,
    m.SplitMotion, m.SignManual,
)
BY_TAG = {cls.TAG: cls for cls in _NODE_TYPES}
# fields holding one child element, in document order
CHILD_FIELDS = {
    m.SplitHandConfig: ("dominant", "nondominant"),
    m.SplitLocation: ("dominant", "nondominant"),
    m.SplitMotion: ("dominant", "nondominant"),
    m.LocationBodyArm: ("hand",),
    m.LocationHand: ("inner",),
    m.HandConstellation: ("dominant_part", "nondominant_part", "location"),
}
_NONMANUAL_ATTRS = ("picture", "movement", "direction", "speed", "amount")


@lru_cache(maxsize=None)
def attributes(cls: type) -> tuple[str, ...]:
    """The attribute fields of a model class: all but positions, `items` and child fields."""
    skip = {"pos", "line", "items", *CHILD_FIELDS.get(cls, ())}
    return tuple(f.name for f in dataclasses.fields(cls) if f.name not in skip)


@lru_cache(maxsize=None)
def _bools(cls: type) -> frozenset[str]:
    return frozenset(f.name for f in dataclasses.fields(cls) if f.type == "bool")


@lru_cache(maxsize=None)
def _required(cls: type) -> tuple[tuple[str, ...], frozenset[str]]:
    """The fields without a default, and all field names."""
    fields = dataclasses.fields(cls)
    return (tuple(f.name for f in fields if f.default is dataclasses.MISSING
                  and f.default_factory is dataclasses.MISSING), frozenset(f.name for f in fields))


# ---------------------------------------------------------------- writing


def _node_xml(node: m.Node) -> etree._Element:
    el = etree.Element(node.TAG)
    for name in attributes(type(node)):
        value = getattr(node, name)
        if value is True:
            el.set(name, "true")
        elif isinstance(value, str):
            el.set(name, value)
    for name in CHILD_FIELDS.get(type(node), ()):
        child = getattr(node, name)
        if child is not None:
            el.append(_node_xml(child))
    for child in getattr(node, "items", ()):
        el.append(_node_xml(child))
    return el


def _nonmanual_xml(node: "m.NonManualGroup | m.NonManualAction") -> etree._Element:
    el = etree.Element(node.kind)
    if isinstance(node, m.NonManualAction):
        for name in _NONMANUAL_ATTRS:
            if getattr(node, name) is not None:
                el.set(name, getattr(node, name))
    else:
        for child in node.items:
            el.append(_nonmanual_xml(child))
    return el


def sign_xml(sign: m.Sign) -> etree._Element:
    el = etree.Element("hamgestural_sign", gloss=sign.gloss)
    nonmanual = etree.SubElement(el, "sign_nonmanual")
    for tier in sign.nonmanual:
        nonmanual.append(_nonmanual_xml(tier))
    el.append(_node_xml(sign.manual))
    return el


def write_gestural(signs: "list[m.Sign] | m.Sign") -> str:
    """Gestural SiGML text (`<sigml>` of `hamgestural_sign`s) for the signs."""
    root = etree.Element("sigml")
    for sign in [signs] if isinstance(signs, m.Sign) else signs:
        root.append(sign_xml(sign))
    etree.indent(root, space="  ")
    body = etree.tostring(root, encoding="unicode")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + body + "\n"


# ---------------------------------------------------------------- reading


def _span(source: str, el: etree._Element) -> Span:
    return Span(source, el.sourceline or 1, 1)


def _bool(value: str, el, source: str, name: str) -> bool:
    if value not in ("true", "false"):
        raise fail(f"<{el.tag}> {name}=\"{value}\": expected \"true\" or \"false\"", _span(source, el))
    return value == "true"


def _node(el: etree._Element, source: str, depth: int = 0) -> m.Node:
    if depth > MAX_DEPTH:
        raise fail(f"gestural elements nested more than {MAX_DEPTH} deep", _span(source, el))
    cls = BY_TAG.get(el.tag)
    if cls is None:
        raise fail(f"unknown gestural element <{el.tag}>{did_you_mean(el.tag, BY_TAG)}", _span(source, el))
    names = attributes(cls)
    kwargs: dict = {}
    for name, value in el.attrib.items():
        if name not in names:
            raise fail(f"<{el.tag}> has no attribute '{name}'{did_you_mean(name, names)}", _span(source, el))
        kwargs[name] = _bool(value, el, source, name) if name in _bools(cls) else value
    children = [_node(c, source, depth + 1) for c in el if isinstance(c.tag, str)]
    slots = CHILD_FIELDS.get(cls)
    if slots:
        kwargs.update(_fill(cls, slots, children, el, source))
    elif children and "items" not in _required(cls)[1]:
        raise fail(f"<{el.tag}> cannot hold <{el[0].tag}>", _span(source, el))
    elif children:
        kwargs["items"] = m.merge_configs(children)
    missing = [r for r in _required(cls)[0] if r not in kwargs]
    if missing:
        raise fail(f"<{el.tag}> lacks {', '.join(missing)}", _span(source, el))
    return cls(**kwargs, line=el.sourceline)


def _fill(cls, slots, children, el, source) -> dict:
    if cls is m.HandConstellation:
        hands = [c for c in children if isinstance(c, m.LocationHand)]
        places = [c for c in children if isinstance(c, m.LocationBodyArm)]
        if len(hands) not in (0, 2) or len(places) > 1 or len(hands) + len(places) != len(children):
            raise fail("<handconstellation> holds two <location_hand> and at most one <location_bodyarm>",
                       _span(source, el))
        out = dict(zip(("dominant_part", "nondominant_part"), hands))
        return out | ({"location": places[0]} if places else {})
    if len(children) > len(slots) or (len(slots) == 2 and len(children) != 2):
        raise fail(f"<{el.tag}> holds {len(slots)} element(s), not {len(children)}", _span(source, el))
    return dict(zip(slots, children))


def _nonmanual(el: etree._Element, source: str) -> "m.NonManualGroup | m.NonManualAction":
    if el.tag.endswith(("_tier", "_par")):
        return m.NonManualGroup(kind=el.tag, items=tuple(_nonmanual(c, source) for c in el if isinstance(c.tag, str)),
                                line=el.sourceline)
    for name in el.attrib:
        if name not in _NONMANUAL_ATTRS:
            raise fail(f"<{el.tag}> has no attribute '{name}'{did_you_mean(name, _NONMANUAL_ATTRS)}",
                       _span(source, el))
    return m.NonManualAction(kind=el.tag, **dict(el.attrib), line=el.sourceline)


def _gestural(el: etree._Element, source: str) -> m.Sign:
    manual = [c for c in el if c.tag == "sign_manual"]
    if len(manual) != 1:
        raise fail("<hamgestural_sign> needs one <sign_manual>", _span(source, el))
    tiers = [t for nm in el if nm.tag == "sign_nonmanual" for t in nm if isinstance(t.tag, str)]
    return m.Sign(gloss=el.get("gloss", ""), manual=_node(manual[0], source),
                  nonmanual=tuple(_nonmanual(t, source) for t in tiers), source=source, line=el.sourceline)


def _hns(el: etree._Element, source: str) -> m.Sign:
    """`hns_sign`: the `<ham...>` elements of `hamnosys_manual` read as a HamNoSys names string."""
    symbols = [s for part in el if part.tag == "hamnosys_manual" for s in part if isinstance(s.tag, str)]
    starts, text = [], ""
    for s in symbols:
        starts.append(len(text) + 1)
        text += s.tag + ","
    gloss = el.get("gloss", "")
    try:
        sign = read_hamnosys(text, gloss, source)
    except StepError as err:
        span = err.diagnostics[0].span
        at = next((s for s, c in zip(symbols, starts) if span and c == span.column), el)
        d = err.diagnostics[0]
        raise StepError(dataclasses.replace(d, span=_span(source, at))) from None
    skipped = tuple(m.Problem(f"<{part.tag}> is not read (only the manual HamNoSys)", part.tag, line=part.sourceline)
                    for part in el if isinstance(part.tag, str) and part.tag != "hamnosys_manual")
    return dataclasses.replace(sign, line=el.sourceline, warnings=sign.warnings + skipped)


def read_sigml_text(data: bytes, source: str = "<sigml>") -> list[m.Sign]:
    """The signs of a SiGML document (bytes), or a located `StepError`."""
    if len(data) > MAX_BYTES:
        raise fail(f"SiGML file of {len(data)} bytes, more than the limit of {MAX_BYTES}", Span(source, 1, 1))
    parser = etree.XMLParser(resolve_entities=False, no_network=True, huge_tree=False,
                             load_dtd=False, dtd_validation=False)
    try:
        root = etree.fromstring(data, parser)
    except etree.XMLSyntaxError as err:
        line, col = err.position if hasattr(err, "position") else (err.lineno, err.offset)
        raise fail(f"malformed SiGML: {err.msg}", Span(source, line or 1, col or 1)) from None
    if root.getroottree().docinfo.internalDTD is not None:  # entities could expand: SiGML needs no DTD
        raise fail("SiGML with a DOCTYPE is not read (no DTD or entities are needed)", Span(source, 1, 1))
    signs_el = [root] if root.tag != "sigml" else [c for c in root if isinstance(c.tag, str)]
    signs = []
    for el in signs_el:
        if el.tag == "hamgestural_sign":
            signs.append(_gestural(el, source))
        elif el.tag == "hns_sign":
            signs.append(_hns(el, source))
        else:
            raise fail(f"unknown SiGML sign <{el.tag}>; expected <hns_sign> or <hamgestural_sign>",
                       _span(source, el))
    return signs


def read_sigml(path: "str | Path") -> list[m.Sign]:
    """The signs of a SiGML file."""
    path = Path(path)
    with path.open("rb") as fh:
        data = fh.read(MAX_BYTES + 1)
    return read_sigml_text(data, str(path))
