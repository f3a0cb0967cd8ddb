"""The static checker: a parsed STEP program (its libraries, optionally an avatar) in, every diagnostic at once out.

It walks the top-level actions and the user's clauses without running
anything, dispatching on the vocabulary's argument roles, and reports:
unknown actions and scripts, wrong arities, unknown predicates in goals
(each with a did-you-mean), unknown joints (an error for a name that is no
H-Anim joint; a warning for a standard joint the given avatar lacks),
unknown direction words, durations and time units, moving a joint other
than HumanoidRoot, malformed `object/2` facts, and variables in motion
arguments (joint, direction, duration, count, text) that nothing before
them can have bound.

Binding flow is approximated the way the evaluator runs: a variable counts
as bound once it appears in the clause head, in a goal before the action,
or in any earlier action of the sequence (a `do`, a script call or a
predicate call may bind it); `par` children count in order; the branches of
`if_then_else`, `choice` and `disjunct` each start from what was bound
before them.
"""

from __future__ import annotations

from typing import Iterable, Mapping, Sequence

from .avatar.model import Humanoid
from .avatar.names import ALIASES, JOINT_NAMES_11, ROOT_ALIASES, is_standard_joint
from .diagnostics import Diagnostic, Span, StepError, did_you_mean, warning
from .motion.directions import direction, direction_problem
from .motion.timing import DURATION_WORDS, MAX_PATH_KEYS, SPEED_BEATS, UNIT_SECONDS, BEAT_WORDS
from .step import vocabulary as voc
from .step.arith import ARITH_FUNCTORS
from .step.engine import Engine
from .step.library import Combined, combine, conjuncts, script_key
from .step.syntax import NIL, Atom, Number, Program, Struct, Term, Var, format_term, list_items

_GOAL_CONTROL = {(",", 2), (";", 2), ("->", 2), ("\\+", 1), ("not", 1), ("once", 1), ("ignore", 1),
                 ("forall", 2)}


def _vars(term: Term) -> list[Var]:
    out: list[Var] = []
    stack = [term]
    while stack:
        t = stack.pop()
        if isinstance(t, Var):
            out.append(t)
        elif isinstance(t, Struct):
            stack.extend(reversed(t.args))
    return out


def _var_name(v: Var) -> str:
    return "the anonymous variable '_'" if v.name.startswith("_G") and v.name[2:].isdigit() else f"'{v.name}'"


class _Checker:
    def __init__(self, combined: Combined, humanoid: Humanoid | Mapping[str, Humanoid] | None,
                 predicates: set[tuple[str, int]]):
        self.combined = combined
        # A cast: joints are checked against the member the action names (None: standard names only).
        self.cast = dict(humanoid) if isinstance(humanoid, Mapping) else None
        self.humanoid = None if self.cast is not None else humanoid
        self.predicates = predicates
        self.out: list[Diagnostic] = []

    def error(self, message: str, span: Span | None, hint: str | None = None) -> None:
        self.out.append(Diagnostic("error", message, span, hint))

    # ------------------------------------------------------------ actions

    def action(self, term: Term, bound: set[str], where: Span | None) -> None:
        span = term.span or where
        if isinstance(term, Var):
            if term.name not in bound:
                self.error(f"the action {_var_name(term)} is not bound by anything before it", span)
            return
        if term == NIL or (isinstance(term, Struct) and term.functor == "[|]"):
            self.actions(term, bound, span)
            return
        key = script_key(term)
        if key is None:
            self.error(f"'{format_term(term)}' is not an action", span)
            return
        form = voc.lookup(*key)
        if form is not None:
            self.form(form, term.args if isinstance(term, Struct) else (), bound, span)
        elif key in self.combined.scripts or key in self.predicates:
            bound.update(v.name for v in _vars(term))
        else:
            self.unknown_action(key, span)

    def unknown_action(self, key: tuple[str, int], span: Span | None) -> None:
        name, arity = key
        if voc.forms_named(name):
            takes = " or ".join(str(f.arity) for f in voc.forms_named(name))
            self.error(f"'{name}' takes {takes} argument{'s' if takes != '1' else ''}, not {arity}: "
                       f"{voc.signatures(name)}", span)
            return
        scripts = sorted(a for n, a in self.combined.scripts if n == name)
        if scripts:
            defined = ", ".join(f"{name}/{a}" for a in scripts)
            self.error(f"script '{name}' is not defined with {arity} argument{'s' if arity != 1 else ''} "
                       f"(defined: {defined})", span)
            return
        known = voc.indicators() + [f"{n}/{a}" for n, a in self.combined.scripts]
        self.error(f"unknown action '{name}/{arity}'{did_you_mean(f'{name}/{arity}', known)}", span)

    def actions(self, term: Term, bound: set[str], span: Span | None) -> None:
        items, tail = list_items(term)
        for item in items:
            self.action(item, bound, span)
        if isinstance(tail, Var):
            self.motion_vars(tail, bound, span, "the list of actions")
        elif tail != NIL:
            self.error("the list of actions is not a proper list", span)

    def form(self, form: voc.Form, args: tuple[Term, ...], bound: set[str], span: Span | None) -> None:
        if form.name in ("if_then_else", "choice", "disjunct"):
            self.branches(form, args, bound, span)
            return
        outer = self.humanoid
        for role, arg in zip(form.roles, args):
            self.ROLES[role](self, arg, bound, arg.span or span, form)
        if form.indicator == "move/4":
            self.moved_part(args[1], span)
        if self.cast is not None:
            self.humanoid = outer

    def branches(self, form: voc.Form, args: tuple[Term, ...], bound: set[str], span: Span | None) -> None:
        if form.name == "if_then_else":
            self.goal(args[0], bound, args[0].span or span)
            alternatives = [args[1], args[2]]
        else:
            alternatives, tail = list_items(args[0])
            if tail != NIL:
                self.motion_vars(args[0], bound, span, f"the list of {form.name}")
        after = set(bound)
        for alt in alternatives:
            own = set(bound)
            self.action(alt, own, alt.span or span)
            after |= own
        bound |= after

    # ------------------------------------------------------------ argument roles

    def motion_vars(self, term: Term, bound: set[str], span: Span | None, what: str) -> bool:
        """Report unbound variables in a motion argument; True when the argument has none."""
        clean = True
        for v in _vars(term):
            if v.name not in bound:
                self.error(f"variable {_var_name(v)} is not bound when {what} is used", v.span or span,
                           hint="bind it before, e.g. with do(X is ...) or a script that computes it")
                bound.add(v.name)
                clean = False
        return clean and not isinstance(term, Var)

    def role_joint(self, term, bound, span, form) -> None:
        if isinstance(term, Atom):
            self.joint(term.name, span)
        elif isinstance(term, Var):
            self.motion_vars(term, bound, span, f"the joint of {form.name}")
        else:
            self.error(f"expected a joint name in {form.name}, not '{format_term(term)}'", span)

    def joint(self, name: str, span: Span | None) -> None:
        if name in ROOT_ALIASES:
            return
        if self.humanoid is not None and self.humanoid.joint(name) is not None:
            return
        if is_standard_joint(name) or name in ALIASES or name.startswith("x_"):
            if self.humanoid is not None:
                self.out.append(warning(f"the avatar '{self.humanoid.name}' has no joint '{name}'; "
                                        "the action only takes its time", span))
            return
        known = self.humanoid.script_names() if self.humanoid is not None else []
        hint = did_you_mean(name, known) or did_you_mean(name, list(JOINT_NAMES_11) + list(ALIASES))
        self.error(f"unknown joint '{name}'{hint}", span)

    def moved_part(self, term: Term, span: Span | None) -> None:
        if not isinstance(term, Atom) or term.name in ROOT_ALIASES:
            return
        joint = self.humanoid.joint(term.name) if self.humanoid is not None else None
        if joint is not None and joint.parent is None:
            return
        if joint is not None or is_standard_joint(term.name) or term.name in ALIASES:
            self.out.append(warning(f"only the whole body or HumanoidRoot can be moved; "
                                    f"'{term.name}' is not translated", span))

    def role_direction(self, term, bound, span, form) -> None:
        if isinstance(term, Atom):
            self.direction_word(term, span)
        elif isinstance(term, Struct) and term.functor == "rotation" and len(term.args) == 4:
            self.motion_vars(term, bound, span, f"the rotation of {form.name}")
        elif isinstance(term, Var):
            self.motion_vars(term, bound, span, f"the direction of {form.name}")
        else:
            self.error(f"expected a direction word (front, left_front2, ...) or rotation(X, Y, Z, Angle) "
                       f"in {form.name}, not '{format_term(term)}'", span)

    def direction_word(self, term: Atom, span: Span | None) -> None:
        if direction(term.name) is None:
            self.error(*direction_problem(term.name)[:1], span, hint=direction_problem(term.name)[1])

    def role_move_direction(self, term, bound, span, form) -> None:
        if isinstance(term, Atom):
            self.direction_word(term, span)
        elif isinstance(term, Struct) and term.functor in ("position", "increment") and len(term.args) == 3:
            self.motion_vars(term, bound, span, f"the {term.functor} of {form.name}")
        elif isinstance(term, Var):
            self.motion_vars(term, bound, span, f"the direction of {form.name}")
        else:
            self.error(f"expected a direction word, position(X, Y, Z) or increment(X, Y, Z) in {form.name}, "
                       f"not '{format_term(term)}'", span)

    def role_duration(self, term, bound, span, form) -> None:
        if isinstance(term, Atom):
            if term.name not in SPEED_BEATS:
                self.error(f"unknown duration '{term.name}'{did_you_mean(term.name, SPEED_BEATS)}", span,
                           hint="a duration is a speed word (" + ", ".join(SPEED_BEATS)
                           + "), a number of beats, or time(N, second)")
        elif isinstance(term, Struct) and term.functor == "time" and len(term.args) == 2:
            unit = term.args[1]
            if isinstance(unit, Atom) and unit.name not in UNIT_SECONDS and unit.name not in BEAT_WORDS:
                self.error(f"unknown time unit '{unit.name}'{did_you_mean(unit.name, DURATION_WORDS)}",
                           unit.span or span, hint="write time(N, second), time(N, millisecond) or time(N, beat)")
            self.motion_vars(term, bound, span, f"the duration of {form.name}")
        elif isinstance(term, Number):
            if term.value < 0:
                self.error(f"a duration cannot be negative ({term.value:g} beats)", span)
        elif isinstance(term, Var) or (isinstance(term, Struct) and term.functor in ARITH_FUNCTORS):
            self.motion_vars(term, bound, span, f"the duration of {form.name}")
        elif isinstance(term, Struct) and term.functor == "path_part" and len(term.args) == 3:
            self.path_part(term, bound, span, form)
        else:
            self.error(f"'{format_term(term)}' is not a duration", span,
                       hint="a duration is a speed word (fast, slow, ...), a number of beats, time(N, second) "
                       "or path_part(T, K, N)")

    def path_part(self, term: Struct, bound, span, form) -> None:
        """path_part(T, K, N): T a duration (not a part), K and N whole numbers with 0 <= K < N (actions.py)."""
        whole, k, n = term.args
        if isinstance(whole, Struct) and whole.functor == "path_part":
            self.error("a path part's first argument is the whole path's duration, not another part",
                       whole.span or span)
        else:
            self.role_duration(whole, bound, whole.span or span, form)
        values = {}
        for arg, what, low in ((k, "key K", 0), (n, "number of keys N", 1)):
            if isinstance(arg, Number):
                v = arg.value
                if v != int(v) or not low <= v <= MAX_PATH_KEYS:
                    self.error(f"path_part's {what} must be a whole number from {low} to {MAX_PATH_KEYS}, "
                               f"not {v:g}", arg.span or span)
                else:
                    values[what] = int(v)
            else:
                self.motion_vars(arg, bound, arg.span or span, f"path_part's {what} in {form.name}")
        if len(values) == 2 and values["key K"] >= values["number of keys N"]:
            self.error(f"path_part's key K counts from 0 and must be below N = {values['number of keys N']}, "
                       f"not {values['key K']}", k.span or span)

    def role_value(self, term, bound, span, form) -> None:
        self.motion_vars(term, bound, span, f"the {'count' if form.name == 'repeat' else 'value'} of {form.name}")

    def role_body_dirs(self, term, bound, span, form) -> None:
        items, tail = list_items(term)
        for item in items:
            if isinstance(item, Struct) and item.functor == "body_direction" and len(item.args) == 2:
                self.role_joint(item.args[0], bound, item.args[0].span or span, form)
                self.role_direction(item.args[1], bound, item.args[1].span or span, form)
            else:
                self.error(f"expected body_direction(Joint, Direction) in par_turn, not '{format_term(item)}'",
                           item.span or span)
        if tail != NIL:
            self.motion_vars(tail, bound, span, "the list of par_turn")

    def role_action(self, term, bound, span, form) -> None:
        self.action(term, bound, span)

    def role_actions(self, term, bound, span, form) -> None:
        if isinstance(term, Var):
            self.motion_vars(term, bound, span, f"the list of {form.name}")
        else:
            self.actions(term, bound, span)

    def role_goal(self, term, bound, span, form) -> None:
        self.goal(term, bound, span)

    def role_none(self, term, bound, span, form) -> None:
        return

    def role_humanoid(self, term, bound, span, form) -> None:
        """In a cast the first argument names a member (agents.resolve's rules); alone it is not looked at."""
        if self.cast is None:
            return
        self.humanoid = None
        if isinstance(term, Var):
            self.motion_vars(term, bound, span, f"the humanoid of {form.name}")
            return
        name = term.name if isinstance(term, Atom) else format_term(term)
        if name in self.cast:
            self.humanoid = self.cast[name]
        elif name in voc.DEFAULT_NAMES:
            self.humanoid = next(iter(self.cast.values()))
        else:
            self.error(f"unknown humanoid '{name}'{did_you_mean(name, list(self.cast))}", span,
                       hint="the cast: " + ", ".join(self.cast))

    ROLES = {
        voc.HUMANOID: role_humanoid, voc.JOINT: role_joint, voc.DIRECTION: role_direction,
        voc.MOVE_DIRECTION: role_move_direction, voc.DURATION: role_duration, voc.ACTION: role_action,
        voc.ACTIONS: role_actions, voc.BODY_DIRS: role_body_dirs, voc.GOAL: role_goal,
        voc.COUNT: role_value, voc.NUMBER: role_value, voc.TEXT: role_value,
    }  # fmt: skip

    # ------------------------------------------------------------ goals and clauses

    def goal(self, term: Term, bound: set[str], span: Span | None) -> None:
        stack = [term]
        while stack:
            g = stack.pop()
            key = script_key(g)
            if key is None:
                if not isinstance(g, Var):
                    self.error(f"'{format_term(g)}' is not a goal", g.span or span)
                continue
            if key in _GOAL_CONTROL:
                stack.extend(reversed(g.args))
            elif key == ("call", 1):
                stack.append(g.args[0])
            elif key[0] == "call":
                continue  # call/N adds arguments to a goal built at run time
            elif key == ("findall", 3):
                stack.append(g.args[1])
            elif key not in self.predicates:
                self.unknown_predicate(key, g.span or span)
        bound.update(v.name for v in _vars(term))

    def unknown_predicate(self, key: tuple[str, int], span: Span | None) -> None:
        name = f"{key[0]}/{key[1]}"
        if key in self.combined.scripts or voc.lookup(*key):
            self.error(f"'{name}' is an action, not a predicate: run it as an action, not inside a goal", span)
            return
        known = sorted(f"{n}/{a}" for n, a in self.predicates if not n.startswith("$"))
        self.error(f"unknown predicate '{name}'{did_you_mean(name, known)}", span)

    def clause(self, head: Term, body: Term, span: Span) -> None:
        inner = head.args if isinstance(head, Struct) and head.functor == "script" and len(head.args) == 2 else None
        if inner is None:
            self.object_fact(head, body, span)
            if body != Atom("true"):
                self.goal(body, set(), span)
            return
        defined, action = inner
        bound = {v.name for v in _vars(defined)}
        if not isinstance(action, Var):
            self.action(action, bound, action.span or span)  # script(name(H), seq([...])).
            return
        for g in conjuncts(body):
            if isinstance(g, Struct) and g.functor == "=" and len(g.args) == 2 and g.args[0] == action:
                self.action(g.args[1], bound, g.args[1].span or span)
            elif g != Atom("true"):
                self.goal(g, bound, g.span or span)

    def object_fact(self, head: Term, body: Term, span: Span) -> None:
        if not (isinstance(head, Struct) and head.functor == "object" and len(head.args) == 2):
            return
        pos = head.args[1]
        ok = isinstance(pos, Struct) and pos.functor == "position" and len(pos.args) == 3 \
            and all(isinstance(a, Number) or (isinstance(a, Struct) and a.functor in ARITH_FUNCTORS)
                    for a in pos.args)
        if not ok:
            self.error(f"an object is declared as object(Name, position(X, Y, Z)), not with '{format_term(pos)}'",
                       pos.span or span)


def _predicates(combined: Combined, out: list[Diagnostic]) -> set[tuple[str, int]]:
    engine = Engine()
    for clause in combined.clauses:
        try:
            engine.add_clause(clause)
        except StepError as err:
            out.extend(err.diagnostics)
    return engine.predicates() | set(voc.WORLD_PREDICATES)


def _sorted(diags: Iterable[Diagnostic]) -> list[Diagnostic]:
    unique: dict[tuple, Diagnostic] = {}
    for d in diags:
        unique.setdefault((d.severity, d.message, d.span), d)

    def key(d: Diagnostic):
        s = d.span
        return (s is not None, s.file if s else "", s.line if s else 0, s.column if s else 0)

    return sorted(unique.values(), key=key)


def check(program: Program, humanoid: Humanoid | Mapping[str, Humanoid] | None = None, *, library: Sequence[Program] = ()) -> list[Diagnostic]:
    """Every diagnostic about the program (errors and warnings), in source order; never raises for bad input."""
    combined = combine(program, library)
    out: list[Diagnostic] = list(combined.problems)
    checker = _Checker(combined, humanoid, _predicates(combined, out))
    for group in combined.actions:
        bound: set[str] = set()
        for item in group.items:
            checker.action(item, bound, item.span or group.span)
    actions = {id(g.term) for g in combined.actions}
    for sentence in program.sentences:
        term = sentence.term
        if isinstance(term, Struct) and term.functor == ":-" and len(term.args) == 2:
            checker.clause(term.args[0], term.args[1], sentence.span)
        elif isinstance(term, Struct) and id(term) not in actions:
            checker.clause(term, Atom("true"), sentence.span)
    return _sorted(out + checker.out)
