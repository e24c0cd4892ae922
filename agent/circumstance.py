"""Where intentions live: the selected one, events, pending actions, waits, the queue."""

from __future__ import annotations

from .intentions import Intention


class Circumstance:
    """The agent's intentions wherever they are, in Jason's order."""

    def all_intentions(self):
        """Every intention in Jason's order: the selected event's, the selected one, those in
        events, pending actions, waits, then the running queue."""
        return iter(self.intention_list())

    def intention_list(self) -> list:
        """The intentions of `all_intentions`, as a list."""
        if self._deliberating and self._snapshot is not None:
            return self._snapshot
        out = []
        ev = self.selected_event
        si = self.selected_intention
        if ev is not None and ev.intention is not None:
            out.append(ev.intention)
        if si is not None and (not out or out[0] is not si):
            out.append(si)
        for e in self.events:
            if e.intention is not None and e.intention is not si:
                out.append(e.intention)
        for a in self.pending_actions.values():
            out.append(a.intention)
        for _, i in self.waiting.values():
            out.append(i)
        out.extend(self.running)
        if self._deliberating:
            self._snapshot = out
        return out

    def drop_intention(self, i: Intention) -> None:
        """Removes an intention from wherever it is (events, pending, running)."""
        if any(e.intention is i for e in self.events):
            keep = [e for e in self.events if e.intention is not i]
            self.events.clear()
            self.events.extend(keep)
        self.pending_actions.pop(i.id, None)
        self.waiting.pop(i.id, None)
        if i in self.running:
            self.running.remove(i)

    def _due_waits(self) -> bool:
        if not self.waiting:
            return False
        now = self.clock()
        return any(t <= now for t, _ in self.waiting.values())

    def _wake_waits(self) -> None:
        if not self.waiting:
            return
        now = self.clock()
        for iid, (t, i) in list(self.waiting.items()):
            if t <= now:
                del self.waiting[iid]
                self.update_intention(i)
