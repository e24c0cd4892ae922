"""Belief update: percepts in, `+p`/`-p` events out; belief additions and deletions."""

from __future__ import annotations

from .beliefs import SOURCE_PERCEPT
from .intentions import Event, Intention
from .javahash import java_set_order
from .terms import Literal
from .unify import resolve, unify


class BeliefUpdate:
    """The part of the agent that keeps beliefs in step with perception (Jason's BUF, BRF)."""

    # A host may reorder the `+p` events of percepts that appear in the same cycle: a callable
    # taking them in Jason's order and returning them in another (agent.orderprobe uses it;
    # `arrival_order` is the order in which the host listed the percepts).
    percept_event_order = None

    def arrival_order(self, events: list) -> list:
        """Orders `+p` events as their percepts were listed in the last `perceive` call."""
        listed = {p.key(): i for i, p in enumerate(self._percepts)}
        return sorted(events, key=lambda e: listed[e.literal.key()])

    def sense(self) -> None:
        """Belief update from the current percepts (Jason's BUF)."""
        if not self._percepts_changed:
            return
        self._percepts_changed = False
        by_key = {}
        for p in self._percepts:
            by_key.setdefault(p.key(), p)
        total = len(by_key)  # Jason's per-cycle hash set holds every percept
        bb = self.beliefs
        for old in bb.vanished_percepts(by_key):
            bb.remove_percept(old)
            if self.has_plan_for("-", "belief", old):
                gone = Literal(old.functor, old.args, (SOURCE_PERCEPT,), old.neg)
                self.events.append(Event("-", "belief", gone))
        new = list(by_key.values())
        if len(new) > 1:
            new = java_set_order(new, total)
        added_events = []
        for p in new:
            added = bb.add_percept(p) if not p.annots else bb.add(
                p.with_annots(p.annots + (SOURCE_PERCEPT,)))
            if added is not None and self.has_plan_for("+", "belief", added):
                added_events.append(Event("+", "belief", added))
        if self.percept_event_order is not None and len(added_events) > 1:
            added_events = self.percept_event_order(added_events)
        self.events.extend(added_events)

    def add_belief(self, lit: Literal, focus: Intention | None, at_end: bool = False) -> bool:
        """Adds a belief and queues `+b` when some plan is relevant; True if it changed."""
        added = self.beliefs.add(lit, at_end)
        if added is None:
            return False
        if focus is not None or self.has_plan_for("+", "belief", added):
            self.events.append(Event("+", "belief", added, focus))
        return True

    def delete_belief(self, lit: Literal, s: dict, focus: Intention | None) -> bool:
        """Deletes a belief (the first that unifies) and queues `-b` (with `focus`)."""
        removed = self.beliefs.remove(lit) if lit.ground else None
        if removed is None:
            removed = self._delete_unifying(lit, s)
        if removed is None:
            return False
        if focus is not None or self.has_plan_for("-", "belief", removed):
            self.events.append(Event("-", "belief", removed, focus))
        return True

    def _delete_unifying(self, lit: Literal, s: dict):
        for b in self.beliefs.candidates(lit.indicator):
            if type(b) is not Literal:
                continue
            s1 = dict(s)
            if unify(lit, b, s1):
                s.update(s1)
                return self.beliefs.remove(resolve(lit, s1))
        return None
