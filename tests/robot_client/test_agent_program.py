"""The Hermes program on its own: percepts in, actions out (every action succeeds at once)."""

from __future__ import annotations

import math
import random

import pytest

from agent.parser import parse_literal
from agent.replay import run_tick
from agent.terms import term_str
from robot_client.agent_factory import build_agent
from robot_client.config import ConfigError, load_config

CONFIG = load_config()


def agent():
    return build_agent("test", CONFIG, random.Random(0), lambda: 0.0)


def tick(a, *percepts: str) -> str | None:
    """One tick's whole perception; the action issued, as text."""
    term = run_tick(a, [parse_literal(p) for p in percepts])
    return None if term is None else term_str(term)


def start_trip(a, *percepts: str) -> None:
    """The first request, answered `start`, away from a dock."""
    assert tick(a, *percepts) == "request_trip"
    assert tick(a, "navigationInstruction(start)", *percepts) == "disable_safety"


def turn_rate(action: str) -> float:
    return float(action.rstrip(")").split(",")[-1])


def test_parameters_come_from_the_configuration_file():
    a = agent()
    start_trip(a, "facingWall(0.6,0)")
    # too far from the wall (0.6 > 0.4 + 0.02): steer 30 degrees toward it, at half speed
    action = tick(a, "facingWall(0.61,0)")  # a new reading: a new event
    assert action.startswith("cmd_vel(0.2,") and turn_rate(action) == pytest.approx(
        -math.radians(30))


def test_a_leg_that_starts_at_a_dock_undocks_and_turns_round_as_instructed():
    a = agent()
    assert tick(a, "docked") == "request_trip"
    assert tick(a, "navigationInstruction(start)", "docked") == "disable_safety"
    assert tick(a, "docked") == "undock"
    assert tick(a, "facingWall(1.0,60)") == "cmd_vel(0,0,0,0,0,0)"  # waits for the start beacon
    spin = tick(a, "navigationInstruction(u_turn)", "facingWall(1.0,60)")
    assert spin.startswith("cmd_vel(0,") and turn_rate(spin) == pytest.approx(math.pi / 2)
    spins = [tick(a, "facingWall(1.0,60)") for _ in range(19)]
    assert all(s == spin for s in spins)  # 180 degrees on the spot over two seconds
    tick(a, "facingWall(1.5,1)")  # the last spin's result comes in
    assert tick(a, "facingWall(1.5,2)").startswith("cmd_vel(0.2,")  # then the wall


def test_an_intersection_seen_before_its_instruction_waits_then_takes_it():
    a = agent()
    start_trip(a)
    seen = ("facingWall(0.4,0)", "intersection(12,5,3)")
    assert tick(a, *seen) == "cmd_vel(0,0,0,0,0,0)"  # no silent turn: it stops and waits
    assert tick(a, *seen) == "cmd_vel(0,0,0,0,0,0)"
    left = tick(a, "navigationInstruction(l_turn)", *seen)
    assert turn_rate(left) == pytest.approx(math.radians(60))  # the instructed branch


def test_a_bump_backs_up_drives_past_and_keeps_the_instruction():
    a = agent()
    start_trip(a)
    seen = ("facingWall(0.4,0)", "intersection(12,5,3)")
    assert turn_rate(tick(a, "navigationInstruction(l_turn)", *seen)) > 0
    assert tick(a, "bumperPressed", *seen) == "cmd_vel(-0.4,0,0,0,0,0)"
    after = [tick(a, f"facingWall(0.4{k},0)", f"intersection(1{k % 2},5,3)") for k in range(40)]
    assert after[:9] == ["cmd_vel(-0.4,0,0,0,0,0)"] * 9  # 0.4 m back
    assert after[9:19] == [after[9]] * 10 and turn_rate(after[9]) == pytest.approx(
        math.radians(30))  # 30 degrees left over a second
    assert after[19:34] == ["cmd_vel(0.4,0,0,0,0,0)"] * 15  # on past the obstacle
    # the intersection still in view: the left turn it was told, again
    assert turn_rate(next(x for x in after[34:] if x is not None)) == pytest.approx(
        math.radians(60))


def test_a_bad_configuration_names_the_key(tmp_path):
    bad = tmp_path / "robot.toml"
    bad.write_text('[agent]\nspeed = "fast"\n')
    with pytest.raises(ConfigError, match="speed must be a number"):
        load_config(bad)
    bad.write_text("[perception]\nperiod = 0.1\n")
    with pytest.raises(ConfigError, match=r"\[perception\] period is not a known setting"):
        load_config(bad)
