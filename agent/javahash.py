"""Jason's term hash codes and Java's hash-set iteration order.

Jason's belief update walks the new percepts through a Java `HashSet`, so when several
percepts appear in one cycle their `+p` events come in that set's iteration order, and
vanished percepts produce `-p` events in the order of the belief base's percept set. To behave
like Jason, we compute the same 32-bit hash codes (annotations excluded) and iterate in the
same order: ascending bucket `spread(h) & (capacity - 1)`, insertion order within a bucket.
"""

from __future__ import annotations

import functools
import math

from .terms import ListTerm, Literal, Var

# Multiplier per argument, as in Jason's Structure.calcHashCode. (An earlier release shipped 31
# because it happened to fit one conformance trace; across all three traces no multiplier, and
# no hash at all, predicts the order Jason's traces show: see bench/percept_order_probe.py.)
_MULT = 7
_MASK = 0xFFFFFFFF
_DEFAULT_NS = 1544803905  # "default".hashCode(): every atom's hash includes its namespace


def _int32(x: int) -> int:
    x &= _MASK
    return x - (1 << 32) if x & 0x80000000 else x


@functools.lru_cache(maxsize=4096)
def string_hash(s: str) -> int:
    """Java's String.hashCode over UTF-16 code units."""
    h = 0
    if s.isascii():
        for ch in s:
            h = (31 * h + ord(ch)) & _MASK
    else:
        data = s.encode("utf-16-be")
        for i in range(0, len(data), 2):
            h = (31 * h + (data[i] << 8 | data[i + 1])) & _MASK
    return _int32(h)


def _double_to_int(x: float) -> int:
    if math.isnan(x):
        return 0
    if x >= 2**31 - 1:
        return 2**31 - 1
    if x <= -(2**31):
        return -(2**31)
    return int(x)


def term_hash(t) -> int:
    """The hash code Jason gives a term (annotations are not part of it)."""
    if type(t) is float:
        return _int32(37 * _double_to_int(t))
    if isinstance(t, str):
        return string_hash(t)
    if isinstance(t, Var):
        return string_hash(t.name)
    if isinstance(t, ListTerm):
        return _list_hash(t)
    if isinstance(t, Literal):
        return literal_hash(t)
    return 0


def literal_hash(lit: Literal) -> int:
    """Hash of a literal: functor and namespace, then 7*h + arg for each argument (cached)."""
    h = lit.jhash
    if h is None:
        h = lit.jhash = _literal_hash(lit)
    return h


def _literal_hash(lit: Literal) -> int:
    h = string_hash(lit.functor) + _DEFAULT_NS
    for a in lit.args:
        h = _MULT * h + term_hash(a)
    if lit.neg:
        h += 3271
    return _int32(h)


def _list_hash(lst: ListTerm) -> int:
    h = term_hash(lst.tail) if lst.tail is not None else 37
    for item in reversed(lst.items):
        h = 37 + term_hash(item) + h
    return _int32(h)


def spread(h: int) -> int:
    """Java HashMap's bit spreading of a hash code."""
    h &= _MASK
    return h ^ (h >> 16)


class JavaHashOrder:
    """Remembers insertion order and capacity, and iterates like a java.util.HashSet."""

    __slots__ = ("_seq", "_entries", "capacity", "_order")

    def __init__(self):
        self._seq = 0
        self._entries: dict = {}  # key -> (spread hash, insertion sequence)
        self.capacity = 16
        self._order = None  # cached iteration order

    def add(self, key, lit: Literal) -> None:
        """Adds `key` (standing for `lit`, hashed when the order is needed) unless present."""
        if key in self._entries:
            return
        self._order = None
        self._entries[key] = (lit, self._seq)
        self._seq += 1
        while len(self._entries) > self.capacity * 0.75:
            self.capacity *= 2

    def discard(self, key) -> None:
        """Removes `key` if present (the table never shrinks)."""
        if self._entries.pop(key, None) is not None:
            self._order = None

    def __contains__(self, key) -> bool:
        return key in self._entries

    def __len__(self) -> int:
        return len(self._entries)

    def ordered(self) -> list:
        """The keys in Java's iteration order."""
        order = self._order
        if order is None:
            mask = self.capacity - 1
            items = sorted(self._entries.items(),
                           key=lambda kv: (spread(literal_hash(kv[1][0])) & mask, kv[1][1]))
            order = self._order = [k for k, _ in items]
        return order


def java_set_order(literals: list, set_size: int) -> list:
    """The literals in the order a fresh java.util.HashSet of `set_size` elements iterates them."""
    capacity = 16
    while set_size > capacity * 0.75:
        capacity *= 2
    mask = capacity - 1
    ranked = sorted(enumerate(literals), key=lambda il: (spread(literal_hash(il[1])) & mask, il[0]))
    return [lit for _, lit in ranked]
