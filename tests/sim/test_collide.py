"""Collisions with walls, obstacles and other robots stop the robot and press its bumper."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.collide import clearances
from sim.simulator import Simulator

RADIUS = 0.164


def drive(sim: Simulator, commands: dict[int, tuple[float, float]], seconds: float) -> None:
    """Keeps sending the same commands for `seconds`."""
    for _ in range(round(seconds / sim.config.dt_s)):
        for index, (v, w) in commands.items():
            sim.cmd_vel(index, v, w)
        sim.step()


def test_driving_into_the_end_wall_stops_and_presses_the_bumper(maze_world):
    sim = Simulator(maze_world, [[10.0, 0.0, 0.0]], seed=0)  # B1's end wall at x = 11.5
    drive(sim, {0: (0.3, 0.0)}, 10.0)
    x = sim.poses[0, 0]
    assert 11.5 - RADIUS - 0.01 < x < 11.5 - RADIUS
    assert sim.readings(0).bumper_pressed
    assert sim.collisions[0] == 1
    assert sim.distance_m[0] == pytest.approx(x - 10.0, abs=0.01)


def test_collision_stops_the_robot_until_the_next_command(maze_world):
    sim = Simulator(maze_world, [[11.2, 0.0, 0.0]], seed=0)
    sim.cmd_vel(0, 0.3, 0.0)
    for _ in range(24):  # 0.5 s: the command would carry it 0.15 m, the wall is 0.136 m off
        sim.step()
    assert sim.collisions[0] == 1
    stopped = sim.poses.copy()
    sim.step()
    assert np.array_equal(sim.poses, stopped)
    drive(sim, {0: (-0.2, 0.0)}, 1.0)
    assert not sim.readings(0).bumper_pressed and sim.poses[0, 0] < stopped[0, 0] - 0.15


def test_backing_into_a_wall_stops_without_the_front_bumper(maze_world):
    sim = Simulator(maze_world, [[11.0, 0.0, math.pi]], seed=0)
    drive(sim, {0: (-0.2, 0.0)}, 3.0)
    assert sim.poses[0, 0] == pytest.approx(11.5 - RADIUS, abs=0.01)
    assert not sim.readings(0).bumper_pressed
    assert sim.collisions[0] == 1


def test_cylinder_obstacle(campus_world):
    jx, jy = campus_world.map.node("TunnelJunction").position
    sim = Simulator(campus_world, [[jx + 0.8, jy - 23.0, math.pi / 2]], seed=0)
    drive(sim, {0: (0.3, 0.0)}, 12.0)
    gap = math.dist(sim.poses[0, :2], (jx + 0.8, jy - 20.0)) - 0.25 - RADIUS
    assert 0.0 <= gap < 0.01
    assert sim.readings(0).bumper_pressed


def test_box_obstacle(campus_world):
    ux, uy = campus_world.map.node("UC").position
    sim = Simulator(campus_world, [[ux + 27.0, uy - 0.7, 0.0]], seed=0)
    drive(sim, {0: (0.3, 0.0)}, 12.0)
    assert 29.4 - 0.2 - RADIUS < sim.poses[0, 0] - ux < 30.0 - 0.2
    assert sim.readings(0).bumper_pressed and sim.collisions[0] == 1


def test_robots_collide_head_on(maze_world):
    sim = Simulator(maze_world, [[4.0, 0.0, 0.0], [6.0, 0.0, math.pi]], seed=0)
    drive(sim, {0: (0.3, 0.0), 1: (0.3, 0.0)}, 6.0)
    gap = math.dist(sim.poses[0, :2], sim.poses[1, :2]) - 2 * RADIUS
    assert 0.0 <= gap < 0.02
    assert sim.bumper.tolist() == [True, True]
    assert sim.collisions.tolist() == [1, 1]


def test_robot_pushing_into_a_stopped_robot(maze_world):
    sim = Simulator(maze_world, [[4.0, 0.0, 0.0], [5.0, 0.0, 0.0]], seed=0)
    drive(sim, {0: (0.3, 0.0)}, 6.0)
    assert sim.poses[1, 0] == 5.0
    assert sim.bumper.tolist() == [True, False]


def test_clearances_measure_the_gap_and_its_bearing(maze_world):
    clear, bearing = clearances(maze_world, np.array([[5.0, 1.2, 0.0]]), RADIUS, reach_m=1.0)
    assert clear[0] == pytest.approx(1.5 - 1.2 - RADIUS)
    assert bearing[0] == pytest.approx(math.pi / 2)
