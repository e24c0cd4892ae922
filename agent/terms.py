"""AgentSpeak terms: literals (atoms are literals of arity 0), variables, numbers, strings, lists.

Representation, chosen for speed in the reasoning cycle:
- numbers are Python floats (Jason has one numeric type, a double);
- strings are Python `str`;
- a literal is a `Literal` (functor, args, annotations, strong negation); atoms are literals
  with no arguments, interned by `atom(name)`;
- a list is a `ListTerm` of items with an optional tail (`[H|T]`);
- a variable is a `Var`; a substitution is a plain dict `{Var: term}`.
"""

from __future__ import annotations

import itertools
import math

_fresh_ids = itertools.count()


class Var:
    """A logic variable; `_` and renamed variables are anonymous (`anon=True`)."""

    __slots__ = ("name", "anon")

    def __init__(self, name: str, anon: bool = False):
        self.name = name
        self.anon = anon

    def __repr__(self) -> str:
        return self.name


def fresh_var() -> Var:
    """A new anonymous variable, distinct from every other."""
    return Var(f"_{next(_fresh_ids)}", True)


def _all_ground(items: tuple) -> bool:
    for a in items:
        ta = type(a)
        if ta is float or ta is str:
            continue
        if ta is Var or not getattr(a, "ground", True):
            return False
    return True


_new_literal = object.__new__


class Literal:
    """A predicate `~f(a1, ..., an)[annots]`; immutable once built."""

    __slots__ = ("functor", "args", "annots", "neg", "ground", "indicator", "_key", "jhash")

    def __init__(self, functor: str, args: tuple = (), annots: tuple = (), neg: bool = False):
        self.functor = functor
        self.args = args
        self.annots = annots
        self.neg = neg
        self.ground = _all_ground(args) and (not annots or _all_ground(annots))
        self.indicator = (neg, functor, len(args))  # the predicate indicator
        self._key = None
        self.jhash = None  # Jason's hash code, computed on demand (agent.jason_percept_order)

    @property
    def arity(self) -> int:
        """The number of arguments."""
        return len(self.args)

    def with_annots(self, annots: tuple) -> Literal:
        """A copy with other annotations (indicator, structure key and hash carry over)."""
        lit = _new_literal(Literal)
        lit.functor, lit.args, lit.annots, lit.neg = self.functor, self.args, annots, self.neg
        args_ground = self.ground if not self.annots else _all_ground(self.args)
        lit.ground = args_ground and (not annots or _all_ground(annots))
        lit.indicator, lit._key, lit.jhash = self.indicator, self._key, self.jhash
        return lit

    def without_annots(self) -> Literal:
        """A copy with no annotations."""
        if not self.annots:
            return self
        return Literal(self.functor, self.args, (), self.neg)

    def key(self):
        """A hashable key for a ground literal, ignoring annotations."""
        k = self._key
        if k is None:
            k = self._key = (self.neg, self.functor, tuple(term_key(a) for a in self.args))
        return k

    def __eq__(self, other):
        return (
            isinstance(other, Literal)
            and self.functor == other.functor
            and self.neg == other.neg
            and self.args == other.args
            and set_of(self.annots) == set_of(other.annots)
        )

    def __hash__(self):
        return hash((self.functor, self.neg, len(self.args)))

    def __repr__(self) -> str:
        return term_str(self)


def set_of(annots: tuple) -> frozenset:
    """The annotations as a set of keys (for comparisons that ignore order)."""
    return frozenset(term_key(a) for a in annots)


class ListTerm:
    """A list `[a, b | T]`: items and an optional tail (a Var or another list)."""

    __slots__ = ("items", "tail", "ground")

    def __init__(self, items: tuple, tail=None):
        if isinstance(tail, ListTerm):
            items = items + tail.items
            tail = tail.tail
        self.items = items
        self.tail = tail
        self.ground = tail is None and all(is_ground(a) for a in items)

    def __eq__(self, other):
        return isinstance(other, ListTerm) and self.items == other.items and self.tail == other.tail

    def __hash__(self):
        return hash(len(self.items))

    def __repr__(self) -> str:
        return term_str(self)


_atoms: dict[str, Literal] = {}


def atom(name: str) -> Literal:
    """The interned atom `name`."""
    a = _atoms.get(name)
    if a is None:
        a = _atoms[name] = Literal(name)
    return a


TRUE = atom("true")
FALSE = atom("false")
EMPTY_LIST = ListTerm(())


def is_ground(t) -> bool:
    """True when the term holds no variables."""
    if isinstance(t, Var):
        return False
    if isinstance(t, (Literal, ListTerm)):
        return t.ground
    if hasattr(t, "ground"):
        return t.ground
    return True


def term_key(t):
    """A hashable, order-preserving key of a ground term (annotations ignored)."""
    if isinstance(t, Literal):
        return t.key()
    if isinstance(t, ListTerm):
        return ("[", tuple(term_key(a) for a in t.items))
    if isinstance(t, float):
        return t
    return ('"', t) if isinstance(t, str) else id(t)


def deref(t, s: dict):
    """Follows variable bindings in `s` until a non-variable or an unbound variable."""
    while isinstance(t, Var):
        v = s.get(t)
        if v is None:
            return t
        t = v
    return t


def format_number(x: float) -> str:
    """Prints a number as Jason does: integral values without a fraction."""
    if math.isfinite(x) and x == int(x) and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


def term_str(t) -> str:
    """The AgentSpeak text of a term."""
    if isinstance(t, float):
        return format_number(t)
    if isinstance(t, str):
        return '"' + t.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(t, Var):
        return t.name
    if isinstance(t, ListTerm):
        inner = ",".join(term_str(a) for a in t.items)
        if t.tail is not None:
            inner += "|" + term_str(t.tail)
        return "[" + inner + "]"
    if isinstance(t, Literal):
        text = ("~" if t.neg else "") + t.functor
        if t.args:
            text += "(" + ",".join(term_str(a) for a in t.args) + ")"
        if t.annots:
            text += "[" + ",".join(term_str(a) for a in t.annots) + "]"
        return text
    return str(t)


def plain_str(t) -> str:
    """Text for `.print`: strings without quotes, everything else as AgentSpeak text."""
    return t if isinstance(t, str) else term_str(t)
