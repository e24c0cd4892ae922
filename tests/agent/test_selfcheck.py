"""AgentSpeak programs that check themselves: each check is a pass(...) or fail(...) action."""

from __future__ import annotations

from pathlib import Path

from agent.parser import parse
from agent.runtime import Agent

PROGRAMS = Path(__file__).parent / "programs"


def test_selfcheck_program_passes_every_check():
    agent = Agent(parse((PROGRAMS / "selfcheck.asl").read_text(), "selfcheck.asl"),
                  output=lambda text: None, clock=lambda: 0.0)
    actions = []
    for _ in range(2000):
        action = agent.step()
        if action is not None:
            actions.append(str(action))
            agent.feedback(action, True)
            if actions[-1] == "done":
                break
    assert actions == ["pass(rules)", "pass(lists)", "pass(loops)", "pass(failure)",
                       "pass(goals)", "pass(either)", "pass(contexts)", "done"]
    assert agent.warnings == []
