"""Helpers for agent tests: build an agent from source text and drive it like a host."""

from __future__ import annotations

import pytest

from agent.parser import parse, parse_literal
from agent.runtime import Agent


class Host:
    """A minimal environment: records actions, answers them at once, collects prints."""

    def __init__(self, source: str, **kwargs):
        self.printed: list[str] = []
        self.actions: list[str] = []
        self.agent = Agent(parse(source, "test.asl"), output=self.printed.append, **kwargs)

    def run(self, cycles: int = 200, percepts: str = "") -> None:
        """Runs reasoning cycles with a fixed perception, answering every action with success."""
        self.agent.perceive([parse_literal(p) for p in percepts.split(";") if p.strip()])
        for _ in range(cycles):
            action = self.agent.step()
            if action is not None:
                self.actions.append(str(action))
                self.agent.feedback(action, True)
            elif self.agent.idle():
                return


@pytest.fixture
def host():
    """Builds a Host from AgentSpeak source."""
    return Host
