"""The belief base: facts and rules by predicate indicator, in Jason's order.

New beliefs go to the front of their predicate's list (`+>b` to the back); adding a belief
that exists merges annotations; removing one deletes the given annotations and unlinks the
belief when no `source(...)` remains. Percepts are tracked apart (they carry
`source(percept)`), in a set that iterates like Jason's `HashSet`.
"""

from __future__ import annotations

from .ast import Rule
from .jason_percept_order import PerceptSet
from .terms import Literal, atom, term_key

SOURCE_PERCEPT = Literal("source", (atom("percept"),))
SOURCE_SELF = Literal("source", (atom("self"),))
_PERCEPT_KEY = term_key(SOURCE_PERCEPT)
_PERCEPT_ONLY = (SOURCE_PERCEPT,)


def has_source(lit: Literal) -> bool:
    """True when the literal has some `source(...)` annotation."""
    annots = lit.annots
    return bool(annots) and any(isinstance(a, Literal) and a.functor == "source" for a in annots)


def with_source(lit: Literal, source: Literal) -> Literal:
    """The literal with `source` added to its annotations (unless it already has a source)."""
    if has_source(lit):
        return lit
    return lit.with_annots(lit.annots + (source,))


class BeliefBase:
    """Facts and rules indexed by predicate indicator, each list in Jason's order."""

    def __init__(self):
        self._entries: dict[tuple, list] = {}  # indicator -> [Literal | Rule], front first
        self._percepts = PerceptSet()  # structure keys of percept beliefs, in Jason's order
        self._percept_lits: dict = {}  # structure key -> the stored literal
        # For rule caches: which cached rules read each predicate, and how often the beliefs a
        # cached rule reads have changed (its epoch).
        self.dependents: dict[tuple, tuple] = {}
        self.epochs: dict[tuple, int] = {}

    def _touch(self, indicator: tuple) -> None:
        dependents = self.dependents.get(indicator)
        if dependents:
            epochs = self.epochs
            for rule in dependents:
                epochs[rule] = epochs.get(rule, 0) + 1

    def candidates(self, indicator: tuple) -> list:
        """Facts and rules for a predicate indicator, front first (do not mutate)."""
        return self._entries.get(indicator, ())

    def add_rule(self, rule: Rule) -> None:
        """Appends a rule (rules keep source order)."""
        head = rule.head
        self._entries.setdefault(head.indicator, []).append(rule)
        self._touch(head.indicator)

    def _find(self, lit: Literal):
        entries = self._entries.get(lit.indicator)
        if not entries:
            return None, -1
        key = lit.key()
        for i, b in enumerate(entries):
            if type(b) is Literal and b.key() == key:
                return b, i
        return None, -1

    def add(self, lit: Literal, at_end: bool = False) -> Literal | None:
        """Adds a ground belief; returns the literal to announce (new annotations) or None."""
        old, i = self._find(lit)
        self._touch(lit.indicator)
        if old is not None:
            old_keys = {term_key(a) for a in old.annots}
            new = tuple(a for a in lit.annots if term_key(a) not in old_keys)
            if not new:
                return None
            merged = old.with_annots(old.annots + new)
            self._entries[lit.indicator][i] = merged
            self._track_percept(merged, new)
            return lit.with_annots(new)
        entries = self._entries.setdefault(lit.indicator, [])
        if at_end:
            entries.append(lit)
        else:
            entries.insert(0, lit)
        self._track_percept(lit, lit.annots)
        return lit

    def _track_percept(self, stored: Literal, added_annots: tuple) -> None:
        if any(a is SOURCE_PERCEPT or term_key(a) == _PERCEPT_KEY for a in added_annots):
            key = stored.key()
            self._percepts.add(key, stored)
        if stored.key() in self._percepts:
            self._percept_lits[stored.key()] = stored

    def remove(self, lit: Literal) -> Literal | None:
        """Deletes `lit`'s annotations from the matching belief; returns what was removed."""
        old, i = self._find(lit)
        if old is None:
            return None
        old_keys = {term_key(a) for a in old.annots}
        drop = {term_key(a) for a in lit.annots}
        if not drop <= old_keys:
            return None
        self._remove_annots(old, i, drop)
        return lit

    def _remove_annots(self, old: Literal, i: int, drop: set) -> None:
        kept = tuple(a for a in old.annots if term_key(a) not in drop)
        entries = self._entries[old.indicator]
        self._touch(old.indicator)
        if _PERCEPT_KEY in drop:
            self._percepts.discard(old.key())
            self._percept_lits.pop(old.key(), None)
        if any(isinstance(a, Literal) and a.functor == "source" for a in kept):
            entries[i] = old.with_annots(kept)
            if old.key() in self._percepts:
                self._percept_lits[old.key()] = entries[i]
        else:
            del entries[i]
            if not entries:
                del self._entries[old.indicator]

    def vanished_percepts(self, present: dict) -> list[Literal]:
        """Believed percepts whose keys are not in `present`, in Jason's percept-set order.

        Keys that are still perceived are taken out of `present` (they need no addition)."""
        gone = []
        for key in self._percept_lits:
            if key in present:
                del present[key]
            else:
                gone.append(key)
        if len(gone) > 1:
            wanted = set(gone)
            gone = [k for k in self._percepts.ordered() if k in wanted]
        return [self._percept_lits[k] for k in gone]

    def remove_percept(self, lit: Literal) -> Literal:
        """Removes the `source(percept)` of a vanished percept; returns `lit[source(percept)]`."""
        if len(lit.annots) == 1 and lit.annots[0] is SOURCE_PERCEPT:  # only perceived: unlink
            entries = self._entries[lit.indicator]
            for i, b in enumerate(entries):
                if b is lit:
                    del entries[i]
                    if not entries:
                        del self._entries[lit.indicator]
                    key = lit.key()
                    self._percepts.discard(key)
                    del self._percept_lits[key]
                    self._touch(lit.indicator)
                    return lit
        old, i = self._find(lit)
        if old is not None:
            self._remove_annots(old, i, {_PERCEPT_KEY})
        return lit.with_annots(_PERCEPT_ONLY)

    def add_percept(self, lit: Literal) -> Literal | None:
        """Adds a percept `lit[source(percept)]`; returns the literal to announce, or None."""
        entries = self._entries.get(lit.indicator)
        annots = lit.annots + _PERCEPT_ONLY if lit.annots else _PERCEPT_ONLY
        if entries is None:  # the common case: a predicate with no belief yet
            lit = lit.with_annots(annots)
            self._entries[lit.indicator] = [lit]
            key = lit.key()
            self._percepts.add(key, lit)
            self._percept_lits[key] = lit
            self._touch(lit.indicator)
            return lit
        return self.add(lit.with_annots(annots))

    def abolish(self, indicator: tuple, matches) -> int:
        """Removes every fact of the indicator for which `matches(lit)` holds."""
        entries = self._entries.get(indicator, [])
        self._touch(indicator)
        gone = [b for b in entries if type(b) is Literal and matches(b)]
        for b in gone:
            self._percepts.discard(b.key())
            self._percept_lits.pop(b.key(), None)
            entries.remove(b)
        return len(gone)

    def facts(self):
        """Every fact, predicate by predicate (for inspection and tests)."""
        for entries in self._entries.values():
            for b in entries:
                if type(b) is Literal:
                    yield b
