"""Builds a robot's agent: the Hermes program, with the configuration's beliefs."""

from __future__ import annotations

import logging
import random
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

from agent.ast import Program
from agent.beliefs import SOURCE_SELF, with_source
from agent.parser import parse
from agent.runtime import Agent
from robot_client.config import PROGRAM, RobotConfig, belief_literals

log = logging.getLogger("hermes.agent")


@lru_cache(maxsize=4)
def load_program(path: str = str(PROGRAM)) -> Program:
    """Parses an agent program once (syntax errors name file:line:col)."""
    return parse(Path(path).read_text(), path)


def build_agent(name: str, config: RobotConfig, rng: random.Random, clock: Callable[[], float],
                program: Program | None = None, record: bool = False) -> Agent:
    """A new agent running `program` (Hermes by default) with the configured beliefs."""
    agent = Agent(program or load_program(), name=name, rng=rng, clock=clock, record=record,
                  output=lambda text: log.info("[%s] %s", name, text))
    for lit in belief_literals(config.beliefs):
        agent.add_belief(with_source(lit, SOURCE_SELF), None)
    return agent
