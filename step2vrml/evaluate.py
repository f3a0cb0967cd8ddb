"""The evaluator: a parsed STEP program, its libraries and a humanoid in, an Animation (keyframe tracks, captions, warnings) out.

Actions run on a simulated timeline (timeline.py) with state: every joint's
rotation, the body's position and orientation, world objects, the tempo.
Evaluating an action at start time t returns its end time, or None when it
fails. The vocabulary (step/vocabulary.py) maps each primitive and operator
to a handler: primitives in actions.py, operators in operators.py.

- An action term is a primitive/operator by its handler; else a defined
  script: `script(Term, Action)` solved with the engine's `first` (the first
  clause whose head unifies and whose body succeeds), then Action is
  evaluated; else a predicate or builtin, run as `do(Term)`; else an
  "unknown action" error with a did-you-mean. A plain list is a sequence.
- Bindings made by one action (`do(X is ...)`, a pure-computation script)
  are visible to the actions after it (the loops' fresh copies: operators.py).
- The operators' meaning (seq, par, choice, disjunct, repeat, until, test,
  do, if_then_else) is written down in operators.py. A failed top-level
  action is an error naming the innermost action that failed (a `test`, a
  `do`, a script none of whose clauses applies), with a note pointing at
  the top-level action when that is elsewhere.
- Top-level action groups run one after another; each group has its own
  variables. With `entry` (a script name, or an action's text), that one
  action runs instead; a bare name of a script of arity 1 means `name(h)`.
  No top-level actions and no entry is an error listing the user's scripts.
- The primitives' meaning (directions, joints without a segment direction,
  move, turn_body, durations and tempo, resets, captions) is written down in
  actions.py; the world built-ins (getPosition/4, getRotation/5,
  setPosition/4, setRotation/5 and the avatar's geometry) in timeline.py.
- Every declared world object's position over the clip goes into
  Animation.objects (one key at t=0 unless a setPosition steps it).
- Warnings (a joint the avatar lacks, overlapping motions, a turn past the
  joint limits, a joint that cannot be moved, ...) go into
  Animation.warnings; with `strict` every warning is an error. A warning
  raised inside a stdlib script is reported at the user's innermost call
  that led to it (`user_span`), not at the library's line.
- Bounds (Limits): action nesting depth, inference steps (engine),
  repeat/until iterations, animation length and keyframe count, each a
  StepError at the action's span.
"""

from __future__ import annotations

import math
from dataclasses import replace
import random
import re
import sys
from typing import Callable, Mapping, Sequence

import numpy as np

from . import actions, agents, gaits
from .arguments import label, unbound
from .avatar.model import Humanoid
from .avatar.names import ALIASES, JOINT_NAMES_11, is_standard_joint
from .diagnostics import Diagnostic, Span, StepError, did_you_mean, fail, warning
from .motion.reduce import Reduction, chain_reach
from .motion.tracks import Animation, Caption, Clock, PositionTrack, RotationTrack
from .resources import STDLIB_DIR
from .step import vocabulary
from .step.engine import Bindings, Engine, Limits
from .step.library import Combined, TopLevel, combine, script_key
from .step.syntax import NIL, Atom, Program, Struct, Term, Var, format_term
from .operators import OPERATORS
from .timeline import Timeline
from .world_state import World

_STDLIB_PREFIX = str(STDLIB_DIR)  # spans in these files are the library's, not the user's

CAPTION_MIN_S = 1.5  # a caption stays at least this long...
CAPTION_PER_WORD_S = 0.35  # ...or this long per word, until the next caption
EMPTY_CLIP_S = 1.0  # length of a clip whose actions take no time and say nothing
_NAME_RE = re.compile(r"[^A-Za-z0-9_]")


class Evaluator:
    """The state of one evaluation; `run()` gives the Animation."""

    def __init__(self, combined: Combined, humanoid: Humanoid | Mapping[str, Humanoid], *, seed: int, tempo: float | None,
                 objects: Mapping[str, tuple[float, float, float]] | None, limits: Limits,
                 strict: bool, name: str, reduction: Reduction = Reduction()) -> None:
        if tempo is not None and not (tempo > 0 and math.isfinite(tempo)):
            raise fail(f"--tempo must be a positive number of beats per minute, not {tempo}")
        self.combined = combined
        self.humanoid = humanoid
        self.limits = limits
        self.strict = strict
        self.name = _NAME_RE.sub("_", name) or "clip"
        self.rng = random.Random(seed)
        self.tempo_bpm = 60.0  # the script's tempo (set_tempo)
        self.tempo_scale = 1.0 if tempo is None else tempo / 60.0  # --tempo on top of it
        self.agents, self.is_cast = agents.make_agents(humanoid)
        # how far each joint's chain reaches from its centre (the mm reduction's lever), by channel name
        reaches = {a.prefix + name: r for a in self.agents.values() for name, r in chain_reach(a.humanoid.joints).items()}
        self.timeline = Timeline(limits.max_keys, reduction, reaches)
        self.rotation_cache: dict[tuple, np.ndarray] = {}  # rotation(X, Y, Z, A) by its numbers' bits -> quaternion
        self.warnings: list[Diagnostic] = [d for d in combined.problems if d.severity != "error"]
        self._warned: set[tuple] = set()
        self.failure: tuple[str, Span | None] | None = None
        self.select(next(iter(self.agents.values())))
        self.engine = Engine(combined.clauses, limits=_scaled_steps(limits, combined.actions))
        self.world = World(self, combined.clauses, combined.actions, objects or {})
        self.world.register(self.engine)
        self.handlers = {**actions.PRIMITIVES, **gaits.PRIMITIVES, **OPERATORS}
        self.user_call: Span | None = None  # the innermost script call written outside the stdlib
        self.iterations = 0  # repeat/until iterations so far, all loops together (Limits.max_iterations)

    def select(self, agent: agents.Agent) -> None:
        """Make `agent` the humanoid the primitives drive (agents.py: a primitive selects its own)."""
        self.agent = agent
        self.humanoid = agent.humanoid
        self.body_joints, self.finger_joints = agent.body_joints, agent.finger_joints
        self.initial_body_translation = agent.initial_body_translation
        self.initial_body_rotation = agent.initial_body_rotation
        self.direction_cache = agent.direction_cache

    def select_for(self, term: Term, b: Bindings, span: Span | None) -> agents.Agent:
        """Select the humanoid an action's first argument names; it is returned."""
        agent = agents.resolve(self.agents, self.is_cast, term, b, span)
        self.select(agent)
        return agent

    # ------------------------------------------------------------ reporting

    def warn(self, message: str, span: Span | None, key: tuple | None = None) -> None:
        key = key or (message, span)
        if key not in self._warned:
            self._warned.add(key)
            self.warnings.append(warning(message, span))

    def missing_joint(self, name: str, span: Span | None) -> None:
        """A joint the avatar lacks: a warning for a standard H-Anim name, an error for anything else."""
        known = self.humanoid.script_names()
        if not (is_standard_joint(name) or name in ALIASES or name.startswith("x_")):
            hint = did_you_mean(name, known) or did_you_mean(name, JOINT_NAMES_11)
            raise fail(f"unknown joint '{name}'{hint}", span)
        self.warn(f"the avatar '{self.humanoid.name}' has no joint '{name}'; the action only takes its time",
                  span, ("joint", name, span))

    def user_span(self, span: Span | None) -> Span | None:
        """Where to report something a stdlib script did: the user's call that led to it."""
        if span is not None and not span.file.startswith(_STDLIB_PREFIX):
            return span
        return self.user_call or span

    def undefined_direction(self, joint, source: str, span: Span | None) -> None:
        how = "the direction from its parent toward it" if source == "parent" else "up (+Y)"
        self.warn(f"the avatar does not define where the segment of '{joint.name}' points; "
                  f"named directions take {how} as its rest direction", span, ("rest", joint.name))

    def check_end(self, end: float, span: Span | None) -> float:
        if end > self.limits.max_duration_s:
            raise fail(f"the animation would last more than {self.limits.max_duration_s:g} s (the limit)", span)
        return end

    def failed(self, message: str, span: Span | None) -> None:
        self.failure = (message, span)
        return None

    # ------------------------------------------------------------ evaluation

    def eval(self, term: Term, t: float, b: Bindings, depth: int, where: Span | None = None) -> float | None:
        """Run one action starting at t; its end time, or None when it fails."""
        term = b.deref(term)
        span = term.span or where
        self.engine.tick(span, "an action")  # every action is a step, a zero-length one too
        if depth > self.limits.max_depth:
            raise fail(f"actions nested deeper than {self.limits.max_depth} levels (a script that never stops "
                       f"calling itself?)", span, hint="the limit is Limits.max_depth")
        if isinstance(term, Var):
            raise fail(unbound("the action", term), span)
        if term == NIL or (isinstance(term, Struct) and term.functor == "[|]"):
            return self.run_seq(self.action_list(term, b, span), t, b, depth, span)
        key = script_key(term)
        if key is None:
            raise fail(f"'{format_term(term)}' is not an action", span)
        args = term.args if isinstance(term, Struct) else ()
        handler = self.handlers.get(key)
        if handler is not None:
            if args and key in actions.PRIMITIVES and key not in agents.NO_HUMANOID:
                self.select_for(args[0], b, span)
            return handler(self, args, span, t, b, depth)
        if key in self.combined.scripts:
            return self.run_script(term, t, b, depth, span)
        if self.engine.has_predicate(*key):
            return self.run_goal(term, t, b, span, lambda: f"{label(b.resolve(term))} failed")
        raise self.unknown_action(key, span)

    def unknown_action(self, key: tuple[str, int], span: Span | None) -> StepError:
        name, arity = key
        forms = vocabulary.forms_named(name)
        if forms:
            takes = " or ".join(str(f.arity) for f in forms)
            return fail(f"'{name}' takes {takes} argument{'s' if takes != '1' else ''}, not {arity}: "
                        f"{vocabulary.signatures(name)}", span)
        scripts = sorted(a for n, a in self.combined.scripts if n == name)
        if scripts:
            defined = ", ".join(f"{name}/{a}" for a in scripts)
            return fail(f"script '{name}' is not defined with {arity} argument{'s' if arity != 1 else ''} "
                        f"(defined: {defined})", span)
        known = vocabulary.indicators() + [f"{n}/{a}" for n, a in self.combined.scripts]
        return fail(f"unknown action '{name}/{arity}'{did_you_mean(f'{name}/{arity}', known)}", span)

    def action_list(self, term: Term, b: Bindings, span: Span | None) -> list[Term]:
        items: list[Term] = []
        term = b.deref(term)
        while isinstance(term, Struct) and term.functor == "[|]" and len(term.args) == 2:
            items.append(term.args[0])
            term = b.deref(term.args[1])
        if term != NIL:
            what = "ends in an unbound variable" if isinstance(term, Var) else "is not a list"
            raise fail(f"the list of actions {what}", span)
        return items

    def run_seq(self, items: Sequence[Term], t: float, b: Bindings, depth: int, span) -> float | None:
        for item in items:
            end = self.eval(item, t, b, depth + 1, span)
            if end is None:
                return None
            t = end
        return t

    def run_script(self, term: Term, t: float, b: Bindings, depth: int, span) -> float | None:
        action = self.engine.fresh_var("Action")
        if not self.engine.first(Struct("script", (term, action), span), b):
            return self.failed(f"no clause of script '{script_key(term)[0]}' applies to "
                               f"{label(b.resolve(term))}", span)
        outer = self.user_call
        if span is not None and not span.file.startswith(_STDLIB_PREFIX):
            self.user_call = span
        try:
            return self.eval(action, t, b, depth + 1, span)
        finally:
            self.user_call = outer

    def run_goal(self, goal: Term, t: float, b: Bindings, span, message: str | Callable[[], str]) -> float | None:
        """Solve a goal at time t; world changes of a failed goal are taken back. `message` (or what it
        returns: made only on failure, when the bindings are back to what they were before the goal)."""
        mark = self.timeline.mark()
        self.world.now = t
        if self.engine.first(goal, b):
            return t
        self.timeline.rollback(mark)
        return self.failed(message if isinstance(message, str) else message(), span)

    def fresh_copy(self, term: Term, b: Bindings, span) -> Term:
        """The term with its bound variables substituted and its unbound ones renamed apart."""
        return b.copy(term, self.engine)

    # ------------------------------------------------------------ running

    def run(self, entry: str | None) -> Animation:
        groups = self._groups(entry)
        # a few Python frames per nesting level (evaluate() puts the old limit back)
        sys.setrecursionlimit(max(sys.getrecursionlimit(), min(50_000, 4 * self.limits.max_depth + 4_000)))
        try:
            t = 0.0
            for group in groups:
                t = self._run_group(group, t)
        except RecursionError:
            raise fail(f"actions nested too deeply (more than Python can follow; the limit is "
                       f"{self.limits.max_depth})") from None
        return self._animation(t)

    def _groups(self, entry: str | None) -> list[TopLevel]:
        if entry is not None:
            return [entry_group(entry, self.combined)]
        if not self.combined.actions:
            raise StepError(nothing_to_run(self.combined))
        return self.combined.actions

    def _run_group(self, group: TopLevel, t: float) -> float:
        head = self.fresh_copy(Struct("$group", tuple(group.items)), Bindings(), group.span)
        b = Bindings()
        for item, original in zip(head.args, group.items):
            self.failure = None
            try:
                end = self.eval(item, t, b, 0, original.span or group.span)
            except RecursionError:  # a term built at run time nested past what Python can walk
                raise fail(f"actions or terms nested too deeply (more than Python can follow; the limit is "
                           f"{self.limits.max_depth})", original.span or group.span) from None
            if end is None:
                message, span = self.failure or (f"{label(original)} failed", None)
                where = original.span or group.span
                hint = None
                if span is not None and where is not None and span.line != where.line:
                    hint = f"in the top-level action at {where}"
                raise fail(f"action failed: {message}", span or where, hint=hint)
            t = end
        return t

    def _animation(self, end: float) -> Animation:
        duration = end if end > 0 else 0.0
        captions = _captions(self.timeline.captions, duration)
        if duration <= 0:
            duration = max([c.end for c in captions], default=EMPTY_CLIP_S)
        built = self.timeline.build(duration, clocks=not self.is_cast)
        self.warnings.extend(built.warnings)
        if self.strict and self.warnings:
            raise StepError([Diagnostic("error", d.message + " (--strict)", d.span, d.hint) for d in self.warnings])
        if not self.is_cast:
            clocks = {n: Clock(n, ts, tau, k) for n, (ts, tau, k) in built.clocks.items()}
            return Animation(duration=duration, **_humanoid_tracks(built, ""), captions=captions,
                             warnings=list(self.warnings), name=self.name, keys_before_reduction=built.keys_before,
                             objects=self._object_tracks(built.positions), clocks=clocks)
        cast = {name: Animation(duration=duration, **_humanoid_tracks(built, agent.prefix), name=self.name)
                for name, agent in self.agents.items()}
        return Animation(duration=duration, tracks={}, captions=captions, warnings=list(self.warnings),
                         name=self.name, keys_before_reduction=built.keys_before,
                         objects=self._object_tracks(built.positions), cast=cast)

    def _object_tracks(self, positions: dict[str, tuple[np.ndarray, np.ndarray]]) -> dict[str, PositionTrack]:
        """Each object's track: its built keys when setPosition moved it, else one key at t=0."""
        out = {}
        for name, ch in self.world.objects.items():
            keys = positions.get(ch.target) or (np.zeros(1), ch.initial.reshape(1, 3))
            out[name] = PositionTrack(name, *keys)
        return out


# ---------------------------------------------------------------- helpers


def _humanoid_tracks(built, prefix: str) -> dict:
    """One humanoid's tracks out of the built timeline: its channels' targets start with `prefix`."""
    rotations = {n[len(prefix):]: v for n, v in built.rotations.items() if n.startswith(prefix)}
    positions = {n[len(prefix):]: v for n, v in built.positions.items() if n.startswith(prefix)}
    body, trans, root = rotations.get("body"), positions.get("body"), positions.get("root")
    return {"tracks": {n: RotationTrack(n, ts, qs, built.resolutions.get(prefix + n),
                                         built.on_clock.get(prefix + n))
                       for n, (ts, qs) in sorted(rotations.items()) if n != "body"},
            "translation": PositionTrack("body", *trans) if trans else None,
            "root_translation": PositionTrack("root", *root) if root else None,
            "body_rotation": RotationTrack("body", *body) if body else None}


def _captions(entries, duration: float) -> list[Caption]:
    ordered = sorted(entries, key=lambda e: e.start)
    out = []
    for i, entry in enumerate(ordered):
        end = entry.start + max(CAPTION_MIN_S, CAPTION_PER_WORD_S * len(entry.text.split()))
        if i + 1 < len(ordered):
            end = min(end, ordered[i + 1].start)
        if duration > 0:
            end = min(end, duration)
        out.append(Caption(entry.start, max(end, entry.start), entry.text, entry.span))
    return out


STEPS_PER_TERM = 1_000  # step budget added per term written in the top-level actions


def _scaled_steps(limits: Limits, groups: Sequence[TopLevel]) -> Limits:
    """The limits with max_steps grown by STEPS_PER_TERM for each term of the top-level actions.

    The step budget is one per evaluation, so a long program (a signed text
    of a thousand words runs ~900 steps a word) gets a budget in proportion to
    what it says, while a short runaway still stops at about max_steps."""
    terms = 0
    stack = [g.term for g in groups]
    while stack:
        term = stack.pop()
        terms += 1
        if type(term) is Struct:
            stack.extend(term.args)
    return replace(limits, max_steps=limits.max_steps + STEPS_PER_TERM * terms)


def nothing_to_run(combined: Combined) -> list[Diagnostic]:
    """The error for a program without top-level actions, at its lone fact (a mistyped action?) or line 1."""
    from .step.library import closest_action

    scripts = ", ".join(combined.user_scripts[:8]) or "none defined"
    use = f"use --entry NAME to run a defined script: {scripts}"
    if combined.lone_facts:
        fact = combined.lone_facts[0]
        key = script_key(fact.head)
        name = f"{key[0]}/{key[1]}"
        return [Diagnostic("error", f"nothing to run: '{name}' is neither a script nor a primitive"
                           f"{closest_action(key, combined.scripts)}", fact.head.span or fact.span,
                           hint=f"a term that names no action is read as a fact; {use}")]
    return [Diagnostic("error", f"nothing to run: the script has no top-level actions ({use})",
                       Span(combined.filename, 1, 1))]


def entry_group(entry: str, combined: Combined) -> TopLevel:
    """The action `--entry` names: a term text, or a bare script name (arity 1 means name(h))."""
    from .step.parser import parse_term

    term = parse_term(entry, "<entry>")
    span = term.span
    if isinstance(term, Atom):
        arities = sorted(a for n, a in combined.scripts if n == term.name)
        if 0 in arities or (term.name, 0) in vocabulary.VOCABULARY:
            pass
        elif 1 in arities:
            term = Struct(term.name, (Atom("h"),), span)
        elif arities:
            forms = ", ".join(f"{term.name}/{a}" for a in arities)
            raise fail(f"--entry {term.name}: the script takes arguments ({forms}); "
                       f"write them out, e.g. --entry '{term.name}(h, ...)'")
        else:
            known = [n for n, _ in combined.scripts]
            raise fail(f"--entry: no script named '{term.name}'{did_you_mean(term.name, known)}")
    return TopLevel([term], term, span or Span("<entry>", 1, 1))


def evaluate(
    program: Program,
    humanoid: Humanoid | Mapping[str, Humanoid],
    *,
    entry: str | None = None,
    seed: int = 0,
    tempo: float | None = None,
    objects: Mapping[str, tuple[float, float, float]] | None = None,
    library: Sequence[Program] = (),
    limits: Limits = Limits(),
    strict: bool = False,
    name: str = "clip",
    reduction: Reduction = Reduction(),
) -> Animation:
    """Run a program's top-level actions (or `entry`) on `humanoid`; the Animation, or StepError.

    `humanoid` may be a cast, name -> Humanoid (agents.py): the Animation's
    `cast` then holds each member's tracks and its own tracks are empty."""
    combined = combine(program, library)
    errors = [d for d in combined.problems if d.severity == "error"]
    if errors:
        raise StepError(errors)
    old_limit = sys.getrecursionlimit()  # the engine and run() raise it; leave the process as it was
    try:
        ev = Evaluator(combined, humanoid, seed=seed, tempo=tempo, objects=objects, limits=limits,
                       strict=strict, name=name, reduction=reduction)
        return ev.run(entry)
    finally:
        sys.setrecursionlimit(old_limit)
