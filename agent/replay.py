"""The conformance replay protocol: one perception line per tick, one action line per tick.

For each tick the agent gets that tick's whole perception, then reasoning cycles run until an
environment action is issued, the agent is idle, or 100 cycles have run. Every action succeeds
at once. The output has one line per tick that issued an action: `<tick> <action term>`.
"""

from __future__ import annotations

from pathlib import Path

from .lexer import AgentSyntaxError
from .parser import parse, parse_literal
from .runtime import Agent
from .terms import term_str

MAX_CYCLES_PER_TICK = 100


def load_agent(program_path, **kwargs) -> Agent:
    """Parses a program file and builds its agent."""
    path = Path(program_path)
    return Agent(parse(path.read_text(), str(path)), name=path.stem, **kwargs)


class PerceptCache:
    """Parses each distinct percept text once."""

    def __init__(self):
        self._cache: dict[str, object] = {}

    def line(self, text: str) -> list:
        """The literals of one perception line (`;`-separated)."""
        out = []
        for part in text.split(";"):
            part = part.strip()
            if part:
                lit = self._cache.get(part)
                if lit is None:
                    lit = self._cache[part] = parse_literal(part)
                out.append(lit)
        return out


def run_tick(agent: Agent, percepts: list):
    """Runs one tick; returns the action term issued, or None."""
    agent.perceive(percepts)
    for _ in range(MAX_CYCLES_PER_TICK):
        action = agent.step()
        if action is not None:
            agent.feedback(action, True)
            return action.term
        if agent.idle():
            return None
    return None


def replay(agent: Agent, lines, on_tick=None, source: str = "<percepts>"):
    """Yields (tick, action text) for every tick that issued an action."""
    cache = PerceptCache()
    for tick, text in enumerate(lines):
        try:
            percepts = cache.line(text.rstrip("\n"))
        except AgentSyntaxError as exc:
            message = f"bad percept: {exc.message}"
            raise AgentSyntaxError(source, tick + 1, exc.col, message) from None
        term = run_tick(agent, percepts)
        if on_tick is not None:
            on_tick(tick)
        if term is not None:
            yield tick, term_str(term)
