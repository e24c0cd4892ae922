"""Arithmetic expressions and functions inside terms, and their evaluation.

An `Arith` node (`X + 1`, `-A`, `N div 2`) or a `Func` call (`math.sqrt(X)`) may stand
wherever a term may; it is evaluated as soon as its operands are bound (as Jason does when it
applies a substitution), so `!loop(N + 1)` posts the goal `loop(4)`, not `loop(3+1)`.
"""

from __future__ import annotations

import math

from .terms import Var, term_str


class EvalError(Exception):
    """An expression that cannot be computed (unbound variable, not a number, 1/0)."""


class Arith:
    """A binary (`op` in + - * / div mod **) or unary (`op` = 'neg') arithmetic node."""

    __slots__ = ("op", "left", "right", "ground")

    def __init__(self, op: str, left, right=None):
        self.op = op
        self.left = left
        self.right = right
        self.ground = False  # an expression is never a value: it must be evaluated

    def __repr__(self) -> str:
        if self.op == "neg":
            return f"(-{term_str(self.left)})"
        return f"({term_str(self.left)} {self.op} {term_str(self.right)})"


class Func:
    """A call of an arithmetic function such as `math.abs(X)` or `.length(L)` in a term."""

    __slots__ = ("name", "args", "ground")

    def __init__(self, name: str, args: tuple):
        self.name = name
        self.args = args
        self.ground = False  # a call is never a value: it must be evaluated

    def __repr__(self) -> str:
        return f"{self.name}({','.join(term_str(a) for a in self.args)})"


def _div(a: float, b: float) -> float:
    if b == 0:
        raise EvalError("division by zero")
    q = abs(int(a)) // abs(int(b))
    return float(q if (a >= 0) == (b >= 0) else -q)


def _mod(a: float, b: float) -> float:
    if b == 0:
        raise EvalError("modulo by zero")
    return float(math.fmod(int(a), int(b)))


def _real_div(a: float, b: float) -> float:
    if b == 0:
        raise EvalError("division by zero")
    return a / b


BINARY = {
    "+": lambda a, b: a + b,
    "-": lambda a, b: a - b,
    "*": lambda a, b: a * b,
    "/": _real_div,
    "div": _div,
    "mod": _mod,
    "**": lambda a, b: float(a**b),
}


def _round(x: float) -> float:
    return float(math.floor(x + 0.5))


# Functions: name -> (arity or None for any, implementation). `math.random` needs the
# agent's seeded generator and is bound by the runtime.
FUNCTIONS = {
    "math.abs": (1, abs),
    "math.ceil": (1, lambda x: float(math.ceil(x))),
    "math.floor": (1, lambda x: float(math.floor(x))),
    "math.round": (1, _round),
    "math.sqrt": (1, math.sqrt),
    "math.sin": (1, math.sin),
    "math.cos": (1, math.cos),
    "math.tan": (1, math.tan),
    "math.asin": (1, math.asin),
    "math.acos": (1, math.acos),
    "math.atan": (1, math.atan),
    "math.log": (1, math.log),
    "math.max": (2, max),
    "math.min": (2, min),
    "math.pi": (0, lambda: math.pi),
    "math.e": (0, lambda: math.e),
}


def number(t, where) -> float:
    """Returns `t` as a number, or raises EvalError naming the expression."""
    if type(t) is float:
        return t
    if isinstance(t, Var):
        raise EvalError(f"unbound variable {t.name} in {where!r}")
    raise EvalError(f"{term_str(t)} is not a number in {where!r}")
