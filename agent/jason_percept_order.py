"""Jason's percept order: the events of one belief update, queued as Jason 3.2.2 queues them.

Where several percepts change in one cycle, the order of their events decides which plan runs
first. Jason's belief update (`Agent.buf`) orders them by Java's hash sets, so this module
models the hash codes Jason gives terms and the iteration order of a `java.util.HashSet`:

1. every perceived literal goes into a fresh hash set, in the order the host listed them; its
   capacity (16, doubled whenever the size passes 0.75 of it) follows the whole list;
2. removals first: the belief base's own percept set (it lives as long as the agent, and its
   capacity never shrinks) is walked in its order; a percept no longer perceived is deleted,
   and its `-p` event is queued only when a plan is relevant or something listens for it (a
   pending `.wait`);
3. additions: what is left of the fresh set, in its order; every `+p` event is queued, relevant
   plan or not.

A set iterates by ascending bucket `(h ^ (h >>> 16)) & (capacity - 1)`, insertion order within
a bucket. Hash codes are Java `int`s (wrapping); annotations never enter them; a structure's is
its functor atom's plus the sum of `(i + 7) * hash(arg_i)`. Jason's parser keeps a leading minus
as the expression `-(x)`, hashed as a structure with functor `-`; a perceived number is parsed
text here, so the sign bit stands for that minus (`-0.00` included).
"""

from __future__ import annotations

import functools
import math

from .intentions import Event
from .terms import ListTerm, Literal, Var

_MASK = 0xFFFFFFFF
_DEFAULT_NS = 1544803905  # "default".hashCode(): every atom's hash includes its namespace
_NEGATED = 3271  # added to the hash of a strongly negated literal (`~p`)
_LOAD = 0.75  # java.util.HashMap's load factor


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


def atom_hash(name: str) -> int:
    """The hash of an atom: its name's and its namespace's (`default`)."""
    return _int32(string_hash(name) + _DEFAULT_NS)


def number_hash(x: float) -> int:
    """A number's hash, `37 * (int) x`; a leading minus makes it the structure `-(|x|)`."""
    if math.copysign(1.0, x) < 0.0:
        return _int32(atom_hash("-") + 7 * _truncated_hash(-x))
    return _truncated_hash(x)


def _truncated_hash(x: float) -> int:
    if math.isnan(x):
        return 0
    if x >= 2**31 - 1:
        return _int32(37 * (2**31 - 1))
    return _int32(37 * int(x))


def term_hash(t) -> int:
    """The hash code Jason gives a term (annotations are not part of it)."""
    if type(t) is float:
        return number_hash(t)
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
    """A literal's hash: its functor atom's plus `(i + 7) * hash(arg_i)`, cached on it."""
    h = lit.jhash
    if h is None:
        h = atom_hash(lit.functor)
        for i, a in enumerate(lit.args):
            h += (i + 7) * term_hash(a)
        if lit.neg:
            h += _NEGATED
        h = lit.jhash = _int32(h)
    return h


def _list_hash(lst: ListTerm) -> int:
    h = term_hash(lst.tail) if lst.tail is not None else 37
    for item in reversed(lst.items):
        h = 37 + term_hash(item) + h
    return _int32(h)


def bucket_hash(h: int) -> int:
    """Java HashMap's spreading of a hash code, `h ^ (h >>> 16)`, before it picks a bucket."""
    h &= _MASK
    return h ^ (h >> 16)


def capacity_for(size: int, capacity: int = 16) -> int:
    """The table size a hash set of `capacity` reaches when it holds `size` elements."""
    while size > capacity * _LOAD:
        capacity *= 2
    return capacity


def hash_set_order(literals: list, size: int) -> list:
    """`literals` (in the order they were added) as a java.util.HashSet that grew to hold `size`
    elements iterates them."""
    mask = capacity_for(size) - 1
    ranked = sorted(range(len(literals)),
                    key=lambda i: (bucket_hash(literal_hash(literals[i])) & mask, i))
    return [literals[i] for i in ranked]


class PerceptSet:
    """The belief base's percept set: a java.util.HashSet kept for the agent's whole life."""

    __slots__ = ("_seq", "_entries", "capacity", "_order")

    def __init__(self):
        self._seq = 0
        self._entries: dict = {}  # key -> (literal, insertion sequence)
        self.capacity = 16
        self._order = None  # cached iteration order

    def add(self, key, lit: Literal) -> None:
        """Adds `key` (standing for `lit`, hashed when the order is needed) unless present."""
        if key in self._entries:
            return
        self._order = None
        self._entries[key] = (lit, self._seq)
        self._seq += 1
        self.capacity = capacity_for(len(self._entries), self.capacity)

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
                           key=lambda kv: (bucket_hash(literal_hash(kv[1][0])) & mask, kv[1][1]))
            order = self._order = [k for k, _ in items]
        return order


def belief_update(beliefs, percepts, removal_heard, jason_order: bool = True) -> list:
    """The events of one belief update from the whole perception `percepts`, in Jason's order
    (or, when not `jason_order`, with the `+p` events in the order the host listed them).

    `removal_heard(lit)` says whether the `-p` event of a vanished percept is queued."""
    fresh = {}
    for p in percepts:
        fresh.setdefault(p.key(), p)
    size = len(fresh)  # the fresh set's capacity follows every percept, believed or not
    events = []
    for old in beliefs.vanished_percepts(fresh):  # takes the still-perceived out of `fresh`
        gone = beliefs.remove_percept(old)
        if removal_heard(gone):
            events.append(Event("-", "belief", gone))
    new = list(fresh.values())
    if jason_order and len(new) > 1:
        new = hash_set_order(new, size)
    for p in new:
        added = beliefs.add_percept(p)
        if added is not None:
            events.append(Event("+", "belief", added))
    return events
