"""Which orders of simultaneous percept events reproduce a reference trace: a conformance probe.

When several percepts appear in the same cycle, their `+p` events enter the event queue in some
order, and the order can change what the agent does. Jason's source iterates a
`java.util.HashSet`; this interpreter reproduces that order exactly (`agent.javahash`). When a
replay disagrees with a trace recorded from Jason, this probe tells whether that order is the
cause: at every cycle where two or more `+p` events appear together, it tries each order of them
in a forked copy of the process, which replays ahead `window` ticks against the reference, keeps
the order that agrees longest (Jason's own order when several do equally well), and goes on.

The result lists the cycles where the order decided the outcome, the orders that agreed there,
and the agreement of the whole replay run with the chosen orders. Agreement of 100% means every
other part of the semantics produced Jason's actions. POSIX only (it forks).
"""

from __future__ import annotations

import itertools
import math
import os
import re
from dataclasses import dataclass, field

from .replay import PerceptCache, run_tick
from .terms import term_str

MAX_PERMUTED = 6  # at most 6! = 720 orders are tried at one cycle
_NUMBER = re.compile(r"(-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?)")


def actions_agree(reference: str | None, ours: str | None) -> bool:
    """True when two action texts are equal, numbers compared as floats (like compare.py)."""
    if reference is None or ours is None:
        return reference is ours
    a, b = _NUMBER.split(reference), _NUMBER.split(ours)
    if len(a) != len(b):
        return False
    for i, (x, y) in enumerate(zip(a, b, strict=True)):
        if i % 2:  # a number
            if not math.isclose(float(x), float(y), rel_tol=1e-9, abs_tol=1e-12):
                return False
        elif x.replace('"', "") != y.replace('"', ""):
            return False
    return True


@dataclass
class Decision:
    """One cycle where several `+p` events appeared together."""

    tick: int
    events: list[str]  # in Jason's (hash-set) order
    scores: dict[tuple, int]  # order (indices into events) -> ticks agreed after it
    arrival: tuple  # the order in which the host listed these percepts

    @property
    def decisive(self) -> bool:
        """True when the order changed how long the replay agreed with the reference."""
        return len(set(self.scores.values())) > 1

    @property
    def agreeing(self) -> list[tuple]:
        """The orders that did best."""
        best = max(self.scores.values())
        return [order for order, score in self.scores.items() if score == best]

    @property
    def jason_order_agrees(self) -> bool:
        """True when the hash-set order Jason's source defines is among the best orders."""
        return tuple(range(len(self.events))) in self.agreeing

    @property
    def arrival_order_agrees(self) -> bool:
        """True when the order the percepts arrived in is among the best orders."""
        return self.arrival in self.agreeing


@dataclass
class ProbeResult:
    decisions: list[Decision] = field(default_factory=list)
    trace: dict[int, str] = field(default_factory=dict)  # the replay with the chosen orders
    agreed: int = 0
    compared: int = 0

    @property
    def decisive(self) -> list[Decision]:
        return [d for d in self.decisions if d.decisive]


class _Probe:
    def __init__(self, agent, reference: dict[int, str], window: int):
        self.agent, self.reference, self.window = agent, reference, window
        self.tick = 0
        self.child = None  # (pipe, fork tick) in a forked copy
        self.decisions: list[Decision] = []

    def order(self, events: list) -> list:
        """The agent's hook: the order of this cycle's `+p` events."""
        if len(events) < 2 or self.child is not None or len(events) > MAX_PERMUTED:
            return events
        scores = {}
        for order in itertools.permutations(range(len(events))):
            read, write = os.pipe()
            pid = os.fork()
            if pid == 0:  # the copy replays ahead with this order, then reports
                os.close(read)
                self.child = (write, self.tick)
                return [events[i] for i in order]
            os.close(write)
            with os.fdopen(read, "rb") as pipe:
                scores[order] = int(pipe.read() or b"-1")
            os.waitpid(pid, 0)
        ranked = self.agent.arrival_order(events)
        arrival = tuple(next(i for i, e in enumerate(events) if e is r) for r in ranked)
        decision = Decision(self.tick, [str(e) for e in events], scores, arrival)
        self.decisions.append(decision)
        return [events[i] for i in decision.agreeing[0]]

    def after_tick(self, action: str | None, last: bool) -> None:
        if self.child is None:
            return
        write, start = self.child
        agrees = actions_agree(self.reference.get(self.tick), action)
        if not agrees or self.tick - start >= self.window or last:
            score = self.tick - start if not agrees else self.window + 1
            os.write(write, str(score).encode())
            os._exit(0)


def probe(agent, lines: list[str], reference: dict[int, str], window: int = 40) -> ProbeResult:
    """Replays `lines`, choosing at each cycle of simultaneous percepts the order that agrees."""
    if not hasattr(os, "fork"):
        raise OSError("the order probe forks the process, which this platform cannot do")
    state = _Probe(agent, reference, window)
    agent.percept_event_order = state.order
    cache = PerceptCache()
    result = ProbeResult()
    for tick, text in enumerate(lines):
        state.tick = tick
        term = run_tick(agent, cache.line(text.rstrip("\n")))
        action = term_str(term) if term is not None else None
        state.after_tick(action, tick == len(lines) - 1)
        if action is not None:
            result.trace[tick] = action
    result.decisions = state.decisions
    ticks = set(reference) | set(result.trace)
    result.compared = len(ticks)
    result.agreed = sum(actions_agree(reference.get(t), result.trace.get(t)) for t in ticks)
    return result


def read_trace(path) -> dict[int, str]:
    """A trace file (`<tick> <action>` per line) as {tick: action}; ValueError names file:line."""
    trace = {}
    with open(path) as f:
        for n, line in enumerate(f, 1):
            if not line.strip():
                continue
            tick, _, action = line.strip().partition(" ")
            if not tick.isdigit() or not action.strip():
                raise ValueError(f"{path}:{n}: not '<tick> <action term>': {line.strip()}")
            trace[int(tick)] = action.strip()
    return trace
