"""The dock and undock actions: success within tolerance after a real manoeuvre, clear failures."""

from __future__ import annotations

import math

import pytest

from sim.docking import DockManoeuvre
from sim.simulator import Simulator

# The maze's B1 dead end: end wall at x = 11.5, docked pose (11.0, 0.0) facing east.


def run_action(sim: Simulator, index: int = 0, limit_s: float = 90.0) -> float:
    """Steps until robot `index`'s action ends; returns the sim time it took."""
    start = sim.now_s
    while sim.actions[index].state == "running" and sim.now_s - start < limit_s:
        sim.step()
    return sim.now_s - start


def test_dock_from_the_ir_field_succeeds(maze_world):
    sim = Simulator(maze_world, [[10.8, 0.1, math.pi / 2]], seed=0)  # crossing the dead end
    sim.step()
    assert sim.readings(0).dock_visible
    assert sim.robot(0).dock().state == "running"
    took_s = run_action(sim)
    reading = sim.readings(0)
    assert reading.action.state == "succeeded" and reading.docked
    assert math.dist(reading.pose[:2], (11.0, 0.0)) <= 0.075
    assert abs(math.remainder(reading.pose.theta_rad, 2 * math.pi)) <= math.radians(6)
    assert took_s > 3.0  # lines up, turns and drives in at docking speed
    assert sim.collisions[0] == 0


def test_dock_backs_out_to_line_up_when_too_close(maze_world):
    sim = Simulator(maze_world, [[11.1, -0.05, -math.pi / 2]], seed=0)
    sim.robot(0).dock()  # before the first step: the IR field is looked at there and then
    run_action(sim)
    assert sim.readings(0).action.state == "succeeded"


def test_docked_robot_ignores_cmd_vel_and_undocks_backwards(maze_world):
    sim = Simulator(maze_world, [[10.8, 0.0, math.pi]], seed=0)
    sim.step()
    sim.robot(0).dock()
    run_action(sim)
    docked_at = sim.poses[0].copy()
    sim.robot(0).cmd_vel(0.3, 0.0)
    for _ in range(20):
        sim.step()
    assert (sim.poses[0] == docked_at).all()
    assert sim.robot(0).undock().state == "running"
    run_action(sim)
    reading = sim.readings(0)
    assert reading.action.state == "succeeded" and not reading.docked
    assert docked_at[0] - reading.pose.x_m == pytest.approx(0.5, abs=0.01)


def test_dock_out_of_view_fails_at_once(maze_world):
    sim = Simulator(maze_world, [[5.0, 0.0, 0.0]], seed=0)
    sim.step()
    status = sim.robot(0).dock()
    assert status.state == "failed" and "no dock in view" in status.message


def test_undock_when_not_docked_fails(maze_world):
    sim = Simulator(maze_world, [[5.0, 0.0, 0.0]], seed=0)
    assert sim.robot(0).undock().message == "not docked"


def test_dock_blocked_by_another_robot_fails(maze_world):
    sim = Simulator(maze_world, [[10.8, 0.1, math.pi / 2], [10.45, 0.0, 0.0]], seed=0)
    sim.step()
    sim.robot(0).dock()
    run_action(sim)
    status = sim.readings(0).action
    assert status.state == "failed" and status.message.startswith("blocked")
    assert not sim.docked[0]


def test_dock_that_ends_off_the_mark_fails_and_says_by_how_much(maze_world):
    manoeuvre = DockManoeuvre(maze_world.dock_at("B1"))
    manoeuvre.phase = "drive_in"
    manoeuvre.command((11.0, 0.12, 0.0), 0.02)
    assert manoeuvre.status.state == "failed"
    assert manoeuvre.status.message == "missed the dock by 0.120 m and 0.0 degrees"


def test_dock_times_out(maze_world):
    manoeuvre = DockManoeuvre(maze_world.dock_at("B1"), timeout_s=1.0)
    for _ in range(60):
        manoeuvre.command((9.0, 0.0, 1.0), 0.02)
    assert manoeuvre.status.state == "failed" and "timed out" in manoeuvre.status.message


def test_dock_fails_when_the_ir_field_is_lost_driving_in(maze_world):
    manoeuvre = DockManoeuvre(maze_world.dock_at("B1"))
    manoeuvre.phase = "drive_in"
    manoeuvre.command((10.6, 0.0, 0.0), 0.02, ir_in_view=False)
    assert manoeuvre.status.state == "failed" and "IR" in manoeuvre.status.message


def test_a_wall_follower_entering_a_dead_end_sees_the_dock_and_docks(maze_world):
    from sim.controllers import WallFollower

    sim = Simulator(maze_world, [[3.0, -1.0, 0.0]], seed=4)  # heading east to B1, wall on right
    follow = WallFollower(sim)
    while not sim.readings(0).dock_visible and sim.now_s < 60.0:
        follow(sim)
        sim.step()
    assert sim.readings(0).dock_visible and sim.poses[0, 0] > 10.0
    sim.robot(0).dock()
    run_action(sim)
    assert sim.readings(0).action.state == "succeeded" and sim.readings(0).docked
