"""Greek text (or timed subtitle cues) and a humanoid in, a signed GSL utterance out: the plan of signs and fingerspelled words, the STEP program, the Animation and a per-cue report.

- Normalisation (`normalize_words`, gsllexicon.py beside the lexicon it
  keys): NFD, combining accents (tonos, dialytika) stripped, lower case,
  final sigma to sigma, punctuation removed; the lexicon's keys are
  normalised the same way.
- Lookup (`plan_words`): at each word the longest lexicon key (in words)
  wins, so multi-word entries come first; a word with no entry is
  fingerspelled (`fingerspell/3`, stdlib/gsl/alphabet.step). With a
  notation lexicon (`--lexicon`, signlex.py) its glosses are looked up
  first and win over the built-in lexicon; such a sign is realised from its
  HamNoSys/SiGML on the humanoid (notation/realise.py), and its source (the
  lexicon's name and the entry's id) goes to the metadata, not the caption.
- Grammar markers (`analyse`, gsl-reference §4): the text is cut into
  sentences (. ! ? ; …) and clauses (, · :). A sentence ending in '?' or
  the Greek question mark ';' gets the question brows over all its signs:
  furrowed for a wh-question (it starts with a [grammar] question word of
  lexicon.toml), raised otherwise (both unverified for GSL, §4.2). A
  future particle («θα») is not signed: the rest of its clause gets the
  forward lean (unverified: plausible, the thesis states it, no GSL
  source, §4.4). A negator («δεν», «όχι») gives the NEG head tilt back
  over the predicate that follows it in its clause and over its own sign,
  which moves after the predicate (S9, documented, §4.1). Each marker is a
  `nm_on` at its first sign and a `nm_off` after its last
  (stdlib/gsl/nonmanual.step), so it spans the constituent whatever its
  length; signs inside use `sign_under`, which leaves out their own
  non-manual part on a channel the marker holds.
- Co-articulation is the scripts' own: each sign starts with `place_moving`
  from wherever the hand is, its time growing with the distance, so there
  is no return to rest between signs; `sign_rest` only at the end (the
  avatar starts at rest). A hand the next sign does not use (the left after
  a two-handed sign, both for NEG) goes back to rest, arm and fingers,
  during that sign's transition (`rest_unused`, stdlib/gsl/signing.step).
- Captions: each item's caption is its words as the text writes them
  (accents and case kept: Greek for a Greek text), with no gloss,
  certainty or English; `SignResult.info` gives each item's certainty and
  sources for the file's metadata (WorldInfo, JSON "info") and the comment
  lines at the top of the program (which the gallery page shows).
- `--speed` is the evaluator's tempo (60 x speed beats per minute): every
  duration of the signs is in beats.
- Subtitles (`fit_cues`): each cue's items are measured at speed 1 (one
  evaluation with a caption before each item gives its duration); a cue
  whose signing exceeds its window is compressed (a faster tempo for that
  cue, by at most MAX_COMPRESSION), and when that is not enough the
  lowest-priority items are dropped (function words first, then by the
  lexicon's priority, later items before earlier ones on ties) until it fits.
  The final program waits for each cue's start and sets each cue's tempo.
"""

from __future__ import annotations

import re
import unicodedata
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Sequence

from .avatar.model import Humanoid
from .diagnostics import SOURCES, fail
from .greektext import PUNCTUATION, normalize
from .gsllexicon import Lexicon, normalize_words
from .motion.tracks import Animation

if TYPE_CHECKING:  # subtitles' module is imported by the caller that reads them (commands/sign.py)
    from .srt import Cue

MAX_COMPRESSION = 1.6  # signing may be played at most this much faster to fit a cue
HAND = "right"  # the dominant hand
_PUNCT = PUNCTUATION


# ---------------------------------------------------------------- planning


@dataclass
class Item:
    """One unit of the utterance: a lexicon sign, or a fingerspelled word."""

    kind: str  # "sign" (built-in lexicon), "notation" (a --lexicon sign) or "spell"
    value: str  # the gloss, the notation entry's id, or the normalised word to spell
    words: tuple[str, ...]  # the text's words it stands for
    priority: int  # 0 = a function word (dropped first)
    certainty: str  # the sign's, or "fingerspelled"
    duration: float = 0.0  # seconds at speed 1, filled by measuring
    marks: tuple[tuple[str, int], ...] = ()  # the grammar markers over this item: (MARKERS key, span id)
    entry: object = None  # kind "notation": the notation LexEntry
    performed: str = ""  # kind "notation": its realised STEP action on the humanoid (`perform`)

    def action(self, h: str = "h", features: Sequence[str] = ()) -> str:
        """The item's STEP action; under markers holding `features`, a sign leaves out its own on their channels."""
        if self.kind == "notation":
            return self.performed  # notation signs carry no built-in non-manual part to leave out
        if self.kind == "sign":
            if features:
                return f"sign_under({h}, {self.value}, [{', '.join(features)}])"
            return f"sign({h}, {self.value})"
        return f"fingerspell({h}, {HAND}, '{self.value}')"

    def caption(self, written: dict[str, str]) -> str:
        """What the viewer reads while it is signed: the text's own words as written (Greek for a Greek
        text), nothing else; certainty and sources go to the report and the file's metadata (`info`)."""
        return " ".join(written.get(w, w) for w in self.words)

    def info(self, lexicon: Lexicon) -> str:
        """One metadata line: the words, what was signed, its certainty and sources."""
        if self.kind == "notation":
            return f"{' '.join(self.words)}: sign {self.entry.gloss} (source: {lexicon.notation.name}, {self.value})"
        if self.kind == "sign":
            entry = lexicon.entries[self.value]
            sources = ", ".join(entry.sources) or "none"
            return f"{' '.join(self.words)}: sign {normalize(entry.greek).upper()} ({self.certainty}; sources: {sources})"
        return f"{' '.join(self.words)}: fingerspelled {'-'.join(self.value)}"

    def label(self, lexicon: Lexicon) -> str:
        if self.kind == "notation":
            return f"{self.entry.gloss} ({lexicon.notation.name} {self.value})"
        if self.kind == "sign":
            entry = lexicon.entries[self.value]
            return f"{normalize(entry.greek).upper()} ({self.certainty})"
        return "-".join(self.value) + " (fingerspelled)"


def plan_words(words: Sequence[str], lexicon: Lexicon) -> list[Item]:
    """Longest lexicon key first at each word; unknown words fingerspelled."""
    items: list[Item] = []
    i = 0
    while i < len(words):
        found = _notation_item(words, i, lexicon)
        if found is not None:
            items.append(found)
            i += len(found.words)
            continue
        for n in range(min(lexicon.longest, len(words) - i), 0, -1):
            gloss = lexicon.index.get(tuple(words[i:i + n]))
            if gloss is not None:
                e = lexicon.entries[gloss]
                priority = 0 if e.function_word else e.priority
                items.append(Item("sign", gloss, tuple(words[i:i + n]), priority, e.certainty))
                i += n
                break
        else:
            word = words[i]
            spellable = "".join(c for c in word if "α" <= c <= "ω")
            if spellable:
                priority = 0 if word in lexicon.function_words else 1
                items.append(Item("spell", spellable, (word,), priority, "fingerspelled"))
            i += 1
    return items


def _notation_item(words: Sequence[str], i: int, lexicon: Lexicon) -> Item | None:
    """The notation lexicon's sign for the longest gloss starting at word i, if any."""
    signs = lexicon.notation
    if signs is None:
        return None
    for n in range(min(signs.longest, len(words) - i), 0, -1):
        entry = signs.index.get(tuple(words[i:i + n]))
        if entry is not None:
            priority = 0 if n == 1 and words[i] in lexicon.function_words else 3
            return Item("notation", entry.id, tuple(words[i:i + n]), priority, "lexicon", entry=entry)
    return None


def perform(items: Sequence[Item], lexicon: Lexicon, humanoid: Humanoid) -> list:
    """Realise the notation signs among `items` on the humanoid; the symbols they left out, as warnings."""
    notes: list = []
    for item in items:
        if item.kind == "notation":
            item.performed, left_out = lexicon.notation.perform(item.entry, humanoid)
            notes += [n for n in left_out if n not in notes]
    return notes


def plan_text(text: str, lexicon: Lexicon) -> list[Item]:
    """The items of a text in signing order, each with the grammar markers over it."""
    return analyse(text, lexicon)[0]


# ---------------------------------------------------------------- grammar markers


@dataclass(frozen=True)
class MarkerKind:
    """A grammatical non-manual marker: which nonmanual.step feature, what it means, how sure we are."""

    feature: str  # nm_pose/2 name in stdlib/gsl/nonmanual.step
    meaning: str
    status: str  # its standing in gsl-reference.md, shown in the report


MARKERS: dict[str, MarkerKind] = {
    "question_yn": MarkerKind("brows_raised", "yes/no question",
                              "unverified for GSL: the cross-linguistic default (gsl-reference 4.2)"),
    "question_wh": MarkerKind("brows_furrowed", "wh-question",
                              "unverified for GSL: the cross-linguistic default (gsl-reference 4.2)"),
    "future": MarkerKind("lean_forward", "future (θα)",
                         "unverified: plausible, the thesis states it, no GSL source (gsl-reference 4.4)"),
    "neg": MarkerKind("head_tilt_back", "negation (NEG)",
                      "documented: the backward head tilt, S9 (gsl-reference 4.1)"),
}
_SENTENCE = re.compile(r"[^.!?;…]+(?:[.!?;…]+|$)")
_CLAUSE = re.compile(r"[,·:]")


@dataclass
class Marker:
    """One marker over a span of the utterance."""

    kind: str  # a MARKERS key
    span: int  # its id in Item.marks
    words: tuple[str, ...] = ()  # the normalised words of the items it spans, in signing order

    def line(self) -> str:
        m = MARKERS[self.kind]
        return f"{m.meaning} -> {m.feature} over '{' '.join(self.words)}' ({m.status})"


class _Spans:
    """Hands out span ids."""

    def __init__(self) -> None:
        self.kinds: dict[int, str] = {}

    def new(self, kind: str) -> tuple[str, int]:
        span = len(self.kinds)
        self.kinds[span] = kind
        return kind, span


def _marked(items: list[Item], marks: tuple[tuple[str, int], ...]) -> list[Item]:
    for item in items:
        item.marks = marks + item.marks
    return items


def _plan_future(words: list[str], lexicon: Lexicon, marks, spans: _Spans) -> list[Item]:
    """A future particle is not signed; the rest of the part leans forward."""
    k = next((i for i, w in enumerate(words) if w in lexicon.future_particles), None)
    if k is None:
        return _marked(plan_words(words, lexicon), marks)
    rest = _plan_future(words[k + 1:], lexicon, marks + (spans.new("future"),), spans)
    return _marked(plan_words(words[:k], lexicon), marks) + rest


def _plan_clause(words: list[str], lexicon: Lexicon, marks, spans: _Spans) -> list[Item]:
    """A negator's sign moves after the predicate that follows it; NEG spans both."""
    k = next((i for i, w in enumerate(words) if w in lexicon.negators), None)
    if k is None:
        return _plan_future(words, lexicon, marks, spans)
    neg = marks + (spans.new("neg"),)
    predicate = _plan_clause(words[k + 1:], lexicon, neg, spans)
    negator = _marked(plan_words(words[k:k + 1], lexicon), neg)
    return _plan_future(words[:k], lexicon, marks, spans) + predicate + negator


def analyse(text: str, lexicon: Lexicon, spans: _Spans | None = None) -> tuple[list[Item], list[Marker]]:
    """The items of a text, in signing order, and the grammar markers over them (span ids from `spans`)."""
    spans, items = spans or _Spans(), []
    for sentence in _SENTENCE.findall(unicodedata.normalize("NFC", text)):
        body = sentence.rstrip(".!?;… \t\n")
        first = normalize_words(body)[:1]
        marks: tuple[tuple[str, int], ...] = ()
        if "?" in sentence[len(body):] or ";" in sentence[len(body):]:
            wh = bool(first) and first[0] in lexicon.question_words
            marks = (spans.new("question_wh" if wh else "question_yn"),)
        for clause in _CLAUSE.split(body):
            items += _plan_clause(normalize_words(clause), lexicon, marks, spans)
    return items, markers_of(items, spans.kinds)


def markers_of(items: Sequence[Item], kinds: dict[int, str] | None = None) -> list[Marker]:
    """The markers that span at least one of `items`, in order of their first item."""
    found: dict[int, Marker] = {}
    for item in items:
        for kind, span in item.marks:
            found.setdefault(span, Marker(kind, span)).words += item.words
    return sorted(found.values(), key=lambda m: m.span)


def written_words(text: str) -> dict[str, str]:
    """Normalised word -> the word as the text first writes it (accents and case kept), for captions."""
    out: dict[str, str] = {}
    for word in _PUNCT.sub(" ", unicodedata.normalize("NFC", text)).split():
        key = normalize(word)
        if key and " " not in key:
            out.setdefault(key, word)
    return out


def marked_actions(items: Sequence[Item], lexicon: Lexicon, h: str = "h",
                   written: dict[str, str] | None = None) -> list[str]:
    """Each item's caption and action, markers switched on at their first item and off after their last."""
    actions: list[str] = []
    active: list[tuple[str, int]] = []

    def off(marks) -> None:
        if marks:
            actions.append("par([" + ", ".join(f"nm_off({h}, {MARKERS[k].feature})" for k, _ in marks) + "])")

    for item in items:
        off([m for m in active if m not in item.marks])
        active = [m for m in active if m in item.marks]
        starting = [m for m in item.marks if m not in active]
        active += starting
        action = item.action(h, [MARKERS[k].feature for k, _ in active])
        if starting:
            action = "par([" + ", ".join(f"nm_on({h}, {MARKERS[k].feature})" for k, _ in starting) + f", {action}])"
        actions += [f"speak({_quote(item.caption(written or {}))})", action]
    off(active)
    return actions


# ---------------------------------------------------------------- programs and evaluation


def program_text(actions: Sequence[str], comment: str = "") -> str:
    """A STEP program: the actions in one sequence, then back to rest."""
    body = ",\n    ".join([*actions, "sign_rest(h)"])
    head = "".join(f"% {line}\n" for line in comment.splitlines())
    return f"{head}seq([\n    {body}\n]).\n"


def gsl_library() -> list:
    """The standard library, which holds the GSL scripts (stdlib/gsl/*.step)."""
    from .step.library import stdlib_programs

    return stdlib_programs()  # includes stdlib/gsl


def run_program(text: str, humanoid: Humanoid, *, speed: float = 1.0, name: str = "sign",
                reduction=None) -> Animation:
    """The program's Animation at `speed`; `reduction`: a motion.reduce.Reduction (None: the default)."""
    from .evaluate import evaluate
    from .step.parser import parse

    if not speed > 0:
        raise fail(f"--speed must be a positive number, not {speed:g}")
    SOURCES.add("<sign>", text)
    extra = {} if reduction is None else {"reduction": reduction}
    return evaluate(parse(text, "<sign>"), humanoid, tempo=60.0 * speed, library=gsl_library(), name=name, **extra)


def _quote(text: str) -> str:
    return "'" + text.replace("\\", "\\\\").replace("'", "\\'") + "'"


def measure(items: Sequence[Item], humanoid: Humanoid) -> None:
    """Each item's duration in seconds at speed 1, in context (one evaluation, a caption per item)."""
    if not items:
        return
    actions = []
    for i, item in enumerate(items):
        actions += [f"speak({_quote(f'#{i}')})", item.action()]
    anim = run_program(program_text(actions + ["speak('#end')"]), humanoid, name="measure")
    starts = {c.text: c.start for c in anim.captions}
    for i, item in enumerate(items):
        item.duration = starts[f"#{i + 1}" if i + 1 < len(items) else "#end"] - starts[f"#{i}"]


# ---------------------------------------------------------------- subtitles


@dataclass
class CueReport:
    """What fitting did to one cue."""

    cue: Cue
    items: list[Item]  # kept, in order
    dropped: list[Item] = field(default_factory=list)
    needed: float = 0.0  # seconds the cue's signing takes at the requested speed
    compression: float = 1.0  # extra speed factor applied to this cue (1 = none)

    def line(self, lexicon: Lexicon) -> str:
        head = f"cue {self.cue.index} ({self.cue.start:.2f}-{self.cue.end:.2f} s, {self.cue.window:.2f} s)"
        what = f"signing takes {self.needed:.2f} s"
        if self.compression > 1.0 + 1e-9:
            what += f"; compressed x{self.compression:.2f}"
        if self.dropped:
            what += "; dropped " + ", ".join(" ".join(d.words) for d in self.dropped)
        if self.compression <= 1.0 + 1e-9 and not self.dropped:
            what += "; fits"
        return f"{head}: {what}"


def _drop_order(items: Sequence[Item]) -> list[int]:
    """Indices in the order they are dropped: lowest priority first, later first on ties."""
    return sorted(range(len(items)), key=lambda i: (items[i].priority, -i))


def fit_cue(cue: Cue, items: list[Item], speed: float, max_compression: float = MAX_COMPRESSION) -> CueReport:
    """Compress up to max_compression, then drop lowest-priority items until the cue's signing fits."""
    report = CueReport(cue, list(items))
    report.needed = sum(i.duration for i in items) / speed
    kept = list(items)
    for index in _drop_order(items):
        total = sum(i.duration for i in kept) / speed
        if total <= cue.window * max_compression or len(kept) <= 1:
            break
        kept.remove(items[index])
        report.dropped.append(items[index])
    total = sum(i.duration for i in kept) / speed
    report.items = kept
    report.compression = max(1.0, total / cue.window) if cue.window > 0 else 1.0
    report.compression = min(report.compression, max_compression)
    return report


@dataclass
class SignResult:
    """The utterance: what was signed, as STEP text and as an Animation."""

    items: list[Item]  # everything planned (with durations when subtitles were fitted)
    program: str  # the STEP program evaluated
    animation: Animation
    cues: list[CueReport] = field(default_factory=list)
    markers: list[Marker] = field(default_factory=list)  # the grammar markers over what was signed

    def info(self, lexicon: Lexicon) -> tuple[str, ...]:
        """Metadata lines for the compiled file: each item's certainty and sources (not in the captions)."""
        kept = [i for c in self.cues for i in c.items] if self.cues else self.items
        return tuple(item.info(lexicon) for item in kept)


def sign_text(text: str, humanoid: Humanoid, *, speed: float = 1.0, lexicon: Lexicon | None = None,
              reduction=None) -> SignResult:
    """Sign a Greek text on the humanoid: lexicon signs, fingerspelling for unknown words (`reduction`: as run_program)."""
    lexicon = lexicon or Lexicon.load()
    items, markers = analyse(text, lexicon)
    if not items:
        raise fail(f"nothing to sign in {text!r}: no Greek word in it")
    notes = perform(items, lexicon, humanoid)
    head = "\n".join([f"step2vrml sign: {' '.join(normalize_words(text))}", *(i.info(lexicon) for i in items)])
    program = program_text(marked_actions(items, lexicon, written=written_words(text)), head)
    animation = run_program(program, humanoid, speed=speed, reduction=reduction)
    animation.warnings[:0] = notes
    return SignResult(items, program, animation, markers=markers)


def sign_cues(cues: Sequence[Cue], humanoid: Humanoid, *, speed: float = 1.0,
              lexicon: Lexicon | None = None, max_compression: float = MAX_COMPRESSION,
              reduction=None) -> SignResult:
    """Sign subtitle cues, each in its time window (compressed, then pruned, as fit_cue says)."""
    lexicon = lexicon or Lexicon.load()
    spans = _Spans()  # one numbering for every cue: a marker never runs from one cue into the next
    planned = [analyse(c.text, lexicon, spans)[0] for c in cues]
    everything = [item for items in planned for item in items]
    if not everything:
        raise fail("nothing to sign: the subtitles have no Greek word")
    notes = perform(everything, lexicon, humanoid)
    measure(everything, humanoid)
    reports = [fit_cue(c, items, speed, max_compression) for c, items in zip(cues, planned)]
    actions: list[str] = []
    clock = 0.0  # estimated seconds
    for report in reports:
        gap = report.cue.start - clock
        if gap > 1e-3:
            actions.append(f"wait(time({gap:.3f}, second))")
            clock = report.cue.start
        actions.append(f"set_tempo({60.0 * report.compression:.4f})")
        actions += marked_actions(report.items, lexicon, written=written_words(report.cue.text))
        clock += sum(i.duration for i in report.items) / (speed * report.compression)
    actions.append("set_tempo(60)")
    kept = [item for report in reports for item in report.items]
    program = program_text(actions, "\n".join([f"step2vrml sign --srt: {len(cues)} cues",
                                               *(i.info(lexicon) for i in kept)]))
    animation = run_program(program, humanoid, speed=speed, reduction=reduction)
    animation.warnings[:0] = notes
    return SignResult(everything, program, animation, reports, markers_of(kept))
