"""Per-cycle records of the reasoning cycle: stage times and what each stage chose."""

from __future__ import annotations

import json


class CycleRecorder:
    """Keeps one record per reasoning cycle; writes them as JSON lines."""

    def __init__(self):
        self.records: list[tuple] = []

    def record(self, agent, sense_ns: int, deliberate_ns: int, act_ns: int, action) -> None:
        """Stores the stage times and the choices of the cycle just run."""
        ev = agent.selected_event
        si = agent.selected_intention
        self.records.append((
            agent.cycle, sense_ns, deliberate_ns, act_ns,
            str(ev) if ev is not None else None,
            si.id if si is not None else None,
            str(action) if action is not None else None,
        ))

    def write_jsonl(self, path) -> int:
        """Writes every record as one JSON object per line; returns how many."""
        keys = ("cycle", "sense_ns", "deliberate_ns", "act_ns", "event", "intention", "action")
        with open(path, "w") as f:
            for r in self.records:
                f.write(json.dumps(dict(zip(keys, r, strict=True))) + "\n")
        return len(self.records)
