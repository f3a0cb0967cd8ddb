"""Arithmetic for the rule engine: a term and its bindings in, an int or float out (the `is` evaluator).

Semantics (documented choices where Prologs differ):
- int and float mix as in Python; results stay integers where both sides are.
- `/` gives an integer when the division is exact (6 / 2 = 3) and a float
  otherwise (7 / 2 = 3.5), as SWI-Prolog does without rationals.
- `//` and `mod` need integers; `//` floors (-7 // 2 = -4, unlike ISO's
  truncation) and `mod` takes the divisor's sign (7 mod -2 = -1), matching
  Python's `//` and `%`; `rem` takes the dividend's sign.
- `**` keeps integers for a non-negative integer exponent (2 ** 3 = 8) and is
  a float otherwise (2 ** -1 = 0.5); `^` is integer power and refuses a
  negative exponent.
- `integer` and `round` round half away from zero; `truncate`, `floor` and
  `ceiling` give integers.
- A float result that overflows or is undefined (sqrt(-1), log(0),
  asin(2)) is a StepError, not inf/nan; so is a division by zero.
"""

from __future__ import annotations

import math
import operator
from typing import Callable

from ..diagnostics import StepError, did_you_mean, fail
from .syntax import Atom, Number, Struct, Term, Var, format_term
from .terms import describe, plain_name

Num = int | float

# Results beyond this many bits are refused: 2 ** 10_000_000 would hang the compiler,
# and Python prints integers of at most 4,300 digits (14,000 bits is about 4,215).
MAX_INT_BITS = 14_000
# The functors that make a primitive's argument (a duration, a count) an expression to evaluate rather than
# a word: the evaluator (arguments.py) and the checker (check.py) read arguments alike.
ARITH_FUNCTORS = frozenset({"+", "-", "*", "/", "//", "mod", "**", "min", "max", "abs", "sqrt", "pi"})


class _Eval:
    """One `is` evaluation: remembers the goal so every error can quote it."""

    __slots__ = ("bindings", "goal")

    def __init__(self, bindings, goal: Term | None):
        self.bindings = bindings
        self.goal = goal

    def error(self, message: str, term: Term) -> StepError:
        span = (self.goal.span if self.goal is not None else None) or term.span
        where = f" in '{describe(self.goal)}'" if self.goal is not None else ""
        return fail(message + where, span)

    def value(self, term: Term) -> Num:
        kind = type(term)
        if kind is Var:
            term = self.bindings.deref(term)
            kind = type(term)
        if kind is Number:
            return term.value
        if kind is Struct:
            return self.call(term.functor, term.args, term)
        if kind is Atom:
            const = CONSTANTS.get(term.name)
            if const is not None:
                return const
            raise self.error(f"'{term.name}' is not a number{did_you_mean(term.name, CONSTANTS)}", term)
        if kind is Var:
            what = f" when '{describe(self.goal)}' is evaluated" if self.goal is not None else ""
            span = (self.goal.span if self.goal is not None else None) or term.span
            raise fail(f"'{plain_name(term.name)}' is not bound{what}", span)
        raise self.error(f"{format_term(term)} is not a number", term)

    def call(self, name: str, args: tuple[Term, ...], term: Term) -> Num:
        if name in _FLOAT_OPS and len(args) == 2:  # the bulk of the signing scripts: + - * on two floats
            a, b = self.value(args[0]), self.value(args[1])
            if type(a) is float and type(b) is float:
                result = _FLOAT_OPS[name](a, b)
                if result - result == 0.0:  # finite (inf - inf and nan - nan are nan)
                    return result
            return self.apply(FUNCTIONS[(name, 2)], (a, b), name, term)
        fn = FUNCTIONS.get((name, len(args)))
        if fn is None:
            arities = {n: a for n, a in sorted(FUNCTIONS, key=lambda k: (k[0], -k[1]))}
            hint = did_you_mean(name, [n for n in arities if n[0].isalpha()])
            close = hint.split("'")[1] if hint else None
            hint = f"; did you mean '{close}/{arities[close]}'?" if close else ""
            raise self.error(f"unknown arithmetic function '{name}/{len(args)}'{hint}", term)
        # the arguments in order (an error in the first is the one reported)
        return self.apply(fn, [self.value(a) for a in args], name, term)

    def apply(self, fn: Callable[..., Num], values, name: str, term: Term) -> Num:
        """fn on the evaluated arguments, its errors and a non-finite float result reported at the goal."""
        try:
            result = fn(*values)
        except ZeroDivisionError:
            raise self.error("division by zero", term) from None
        except _ArithError as exc:
            raise self.error(f"{exc.args[0]}: {describe(term)}", term) from None
        except (OverflowError, ValueError):
            raise self.error(f"arithmetic overflow or undefined result: {name}/{len(values)}", term) from None
        if type(result) is float and not math.isfinite(result):
            raise self.error(f"arithmetic overflow or undefined result: {name}/{len(values)}", term)
        return result


class _ArithError(Exception):
    """A domain or type error inside one function; _Eval adds where it happened."""


def eval_arith(term: Term, bindings, goal: Term | None = None) -> Num:
    """Evaluate an arithmetic term; `goal` (the `is`/comparison goal) makes error messages quote it."""
    return _Eval(bindings, goal).value(term)


def _need_int(*values: Num) -> None:
    for v in values:
        if type(v) is not int:
            raise _ArithError(f"integer expected, got {v!r}")


def _div(a: Num, b: Num) -> Num:
    if type(a) is int and type(b) is int:
        if b == 0:
            raise ZeroDivisionError
        q, r = divmod(a, b)
        return q if r == 0 else a / b
    return a / b


def _floordiv(a: Num, b: Num) -> int:
    _need_int(a, b)
    return a // b


def _mod(a: Num, b: Num) -> int:
    _need_int(a, b)
    return a % b


def _rem(a: Num, b: Num) -> int:
    _need_int(a, b)
    r = abs(a) % abs(b)
    return r if a >= 0 else -r


def _check_bits(base: int, exponent: int) -> None:
    if abs(base) > 1 and exponent * base.bit_length() > MAX_INT_BITS:
        raise _ArithError(f"result too large (more than {MAX_INT_BITS} bits)")


def _times(a: Num, b: Num) -> Num:
    if type(a) is int and type(b) is int and a.bit_length() + b.bit_length() > MAX_INT_BITS:
        raise _ArithError(f"result too large (more than {MAX_INT_BITS} bits)")
    return a * b


def _power(a: Num, b: Num) -> Num:
    if type(a) is int and type(b) is int:
        if b >= 0:
            _check_bits(a, b)
            return a**b
        if a == 0:
            raise ZeroDivisionError
        return float(a) ** b
    if a < 0 and float(b) != math.floor(b):
        raise _ArithError("undefined (negative base, fractional exponent)")
    if a == 0 and b < 0:
        raise ZeroDivisionError
    return math.pow(a, b)


def _int_power(a: Num, b: Num) -> Num:
    if type(a) is int and type(b) is int:
        if b < 0 and a not in (1, -1):
            raise _ArithError("negative exponent for integer '^'")
        if b < 0:
            return a ** (-b)
        _check_bits(a, b)
        return a**b
    return _power(a, b)


def _sign(a: Num) -> Num:
    s = (a > 0) - (a < 0)
    return float(s) if type(a) is float else s


def _round(a: Num) -> int:
    if type(a) is int:
        return a
    return int(math.floor(a + 0.5)) if a >= 0 else -int(math.floor(-a + 0.5))


def _to_int(fn: Callable[[float], int]) -> Callable[[Num], int]:
    return lambda a: a if type(a) is int else fn(a)


def _domain(fn: Callable[[float], float], ok: Callable[[float], bool], name: str):
    def checked(a: Num) -> float:
        if not ok(a):
            raise _ArithError(f"{name} is undefined here")
        return fn(a)

    return checked


def _shift(op: str) -> Callable[[Num, Num], int]:
    def shifted(a: Num, b: Num) -> int:
        _need_int(a, b)
        if op == "<<":
            if b > MAX_INT_BITS:
                raise _ArithError(f"result too large (more than {MAX_INT_BITS} bits)")
            return a << b if b >= 0 else a >> -b
        return a >> b if b >= 0 else a << -b

    return shifted


def _bitwise(fn: Callable[[int, int], int]) -> Callable[[Num, Num], int]:
    def checked(a: Num, b: Num) -> int:
        _need_int(a, b)
        return fn(a, b)

    return checked


def _log2(base: Num, x: Num) -> float:
    if base <= 0 or base == 1 or x <= 0:
        raise _ArithError("log is undefined here")
    return math.log(x) / math.log(base)


CONSTANTS: dict[str, Num] = {"pi": math.pi, "e": math.e}
# Two floats under these give what FUNCTIONS' entries give, without their integer checks.
_FLOAT_OPS: dict[str, Callable[[float, float], float]] = {"+": operator.add, "-": operator.sub, "*": operator.mul}

FUNCTIONS: dict[tuple[str, int], Callable[..., Num]] = {
    ("+", 2): lambda a, b: a + b,
    ("-", 2): lambda a, b: a - b,
    ("*", 2): _times,
    ("/", 2): _div,
    ("//", 2): _floordiv,
    ("mod", 2): _mod,
    ("rem", 2): _rem,
    ("**", 2): _power,
    ("^", 2): _int_power,
    ("min", 2): lambda a, b: b if b < a else a,
    ("max", 2): lambda a, b: b if b > a else a,
    ("atan2", 2): lambda y, x: math.atan2(y, x),
    ("atan", 2): lambda y, x: math.atan2(y, x),
    ("log", 2): _log2,
    (">>", 2): _shift(">>"),
    ("<<", 2): _shift("<<"),
    ("/\\", 2): _bitwise(lambda a, b: a & b),
    ("\\/", 2): _bitwise(lambda a, b: a | b),
    ("xor", 2): _bitwise(lambda a, b: a ^ b),
    ("-", 1): lambda a: -a,
    ("+", 1): lambda a: a,
    ("abs", 1): abs,
    ("sign", 1): _sign,
    ("sqrt", 1): _domain(math.sqrt, lambda a: a >= 0, "sqrt"),
    ("exp", 1): math.exp,
    ("log", 1): _domain(math.log, lambda a: a > 0, "log"),
    ("sin", 1): math.sin,
    ("cos", 1): math.cos,
    ("tan", 1): math.tan,
    ("asin", 1): _domain(math.asin, lambda a: -1 <= a <= 1, "asin"),
    ("acos", 1): _domain(math.acos, lambda a: -1 <= a <= 1, "acos"),
    ("atan", 1): math.atan,
    ("float", 1): float,
    ("integer", 1): _round,
    ("round", 1): _round,
    ("truncate", 1): _to_int(math.trunc),
    ("floor", 1): _to_int(math.floor),
    ("ceiling", 1): _to_int(math.ceil),
    ("pi", 0): lambda: math.pi,
    ("e", 0): lambda: math.e,
}


def compare_numbers(op: str, a: Num, b: Num) -> bool:
    """The arithmetic comparisons; ints and floats compare by value (1 =:= 1.0)."""
    return _COMPARE[op](a, b)


_COMPARE: dict[str, Callable[[Num, Num], bool]] = {
    "=:=": lambda a, b: a == b,
    "=\\=": lambda a, b: a != b,
    "<": lambda a, b: a < b,
    ">": lambda a, b: a > b,
    "=<": lambda a, b: a <= b,
    ">=": lambda a, b: a >= b,
}
COMPARISONS = tuple(_COMPARE)
