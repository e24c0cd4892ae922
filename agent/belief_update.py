"""Belief update: percepts in, `+p`/`-p` events out; belief additions and deletions."""

from __future__ import annotations

from .intentions import Event, Intention
from .jason_percept_order import belief_update
from .terms import Literal
from .unify import resolve, unify


class BeliefUpdate:
    """The part of the agent that keeps beliefs in step with perception (Jason's BUF, BRF)."""

    # "jason": the events of one update in Jason's order (agent.jason_percept_order);
    # "arrival": the same events, the `+p` ones in the order the host listed the percepts.
    percept_order = "jason"

    def sense(self) -> None:
        """Belief update from the current percepts (Jason's BUF)."""
        if not self._percepts_changed:
            return
        self._percepts_changed = False
        self.events.extend(belief_update(self.beliefs, self._percepts, self._removal_heard,
                                         self.percept_order == "jason"))

    def _removal_heard(self, lit: Literal) -> bool:
        """True when a `-p` event is queued: a plan is relevant, or a pending `.wait` listens."""
        return bool(self.waiting) or self.has_plan_for("-", "belief", lit)

    def add_belief(self, lit: Literal, focus: Intention | None, at_end: bool = False) -> bool:
        """Adds a belief and queues `+b`, relevant plan or not (as Jason); True if it changed."""
        added = self.beliefs.add(lit, at_end)
        if added is None:
            return False
        self.events.append(Event("+", "belief", added, focus))
        return True

    def delete_belief(self, lit: Literal, s: dict, focus: Intention | None) -> bool:
        """Deletes a belief (the first that unifies) and queues `-b` (with `focus`), relevant plan
        or not."""
        removed = self.beliefs.remove(lit) if lit.ground else None
        if removed is None:
            removed = self._delete_unifying(lit, s)
        if removed is None:
            return False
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
