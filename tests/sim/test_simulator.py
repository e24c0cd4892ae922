"""The simulator: integer-tick clock, command timeout, determinism, the robot interface."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.collide import clearances
from sim.controllers import WallFollower
from sim.simulator import SimConfig, Simulator
from sim.spawn import spawn_poses


def fleet_run(world, seed: int, robots: int = 5, seconds: float = 15.0) -> Simulator:
    """Wall followers from the standard spawn, run for `seconds`."""
    sim = Simulator(world, spawn_poses(world.map, robots), seed)
    sim.run(seconds, WallFollower(sim))
    return sim


def test_robot_stops_half_a_second_after_the_last_command(maze_world):
    sim = Simulator(maze_world, [[3.0, 0.0, 0.0]], seed=0)
    sim.robot(0).cmd_vel(0.4, 0.0)
    sim.run(3.0)
    assert sim.poses[0, 0] == pytest.approx(3.0 + 0.306 * 0.5)
    assert sim.tick == 150 and sim.now_s == 3.0


def test_same_seed_same_run_to_the_last_bit(maze_world):
    a, b = fleet_run(maze_world, seed=11), fleet_run(maze_world, seed=11)
    assert np.array_equal(a.poses, b.poses)
    assert np.array_equal(a.lidar, b.lidar)
    assert [a.readings(i).beacons for i in range(5)] == [b.readings(i).beacons for i in range(5)]
    assert a.distance_m.sum() > 5 * 3.0


def test_different_seed_different_noise(maze_world):
    a, b = fleet_run(maze_world, seed=11), fleet_run(maze_world, seed=12)
    assert not np.array_equal(a.lidar, b.lidar)
    assert a.readings(0).beacons != b.readings(0).beacons


def test_adding_robots_leaves_each_robots_noise_alone(campus_world):
    # Robot 0 alone, then with two more parked far away: its readings must not change.
    first = [[1.0, 60.0, math.pi / 2]]
    alone = Simulator(campus_world, first, seed=5)
    crowd = Simulator(campus_world, first + [[340.0, 150.0, 0.0], [260.0, 100.5, 0.0]], seed=5)
    for sim in (alone, crowd):
        sim.run(5.0, lambda s: s.cmd_vel(0, 0.2, 0.05))
    assert np.array_equal(alone.poses[0], crowd.poses[0])
    assert np.array_equal(alone.lidar[0], crowd.lidar[0])
    assert alone.readings(0).beacons == crowd.readings(0).beacons


def test_numpy_backend_runs_the_same_world(maze_world):
    fast = Simulator(maze_world, spawn_poses(maze_world.map, 3), seed=2)
    slow = Simulator(maze_world, spawn_poses(maze_world.map, 3), seed=2,
                     config=SimConfig(backend="numpy"))
    for sim in (fast, slow):
        sim.run(3.0, WallFollower(sim))
    assert np.allclose(fast.poses, slow.poses, atol=1e-6)


def test_readings_hand_over_beacon_samples_once(maze_world):
    sim = Simulator(maze_world, [[5.0, 0.0, 0.0]], seed=0)
    sim.run(1.0)
    first = sim.robot(0).read()
    assert len(first.beacons) == 3 * 7
    assert sim.robot(0).read().beacons == []
    assert first.pose == sim.robot(0).pose and first.stamp_s == 1.0
    assert first.lidar is not None and not first.bumper_pressed and not first.docked


def test_realtime_mode_paces_to_the_clock(maze_world):
    wall = [0.0]
    sim = Simulator(maze_world, [[5.0, 0.0, 0.0]], seed=0)
    sim.run(2.0, realtime=True, clock=lambda: wall[0],
            sleep=lambda s: wall.__setitem__(0, wall[0] + s))
    assert wall[0] == pytest.approx(2.0)


def test_spawned_fleets_start_clear_of_everything(campus_world, maze_world):
    for world, count in ((campus_world, 1000), (maze_world, 60)):
        poses = spawn_poses(world.map, count)
        clear, _ = clearances(world, poses, 0.164, reach_m=0.3)
        assert clear.min() > 0.1


def test_wall_followers_keep_moving_without_crashing(maze_world):
    sim = fleet_run(maze_world, seed=1, robots=4, seconds=60.0)
    assert (sim.distance_m > 10.0).all()
    assert sim.collisions.sum() == 0


def test_a_robot_added_later_gets_the_noise_it_would_have_had(campus_world):
    poses = [[1.0, 60.0, math.pi / 2], [340.0, 150.0, 0.0]]
    together = Simulator(campus_world, poses, seed=9)
    later = Simulator(campus_world, poses[:1], seed=9)
    assert later.add_robot(poses[1]) == 1 and later.robot_count == 2
    for sim in (together, later):
        sim.run(3.0, lambda s: s.set_commands(np.full(2, 0.2), np.zeros(2)))
    assert np.array_equal(together.poses, later.poses)
    assert np.array_equal(together.lidar, later.lidar)
    assert together.readings(1).beacons == later.readings(1).beacons


def test_snapshot_is_plain_data(maze_world):
    sim = Simulator(maze_world, [[5.0, 0.0, 0.0], [10.8, 0.0, math.pi]], seed=0)
    sim.step()
    sim.robot(1).dock()
    snap = sim.snapshot()
    assert snap["tick"] == 1 and snap["t_s"] == 0.02
    assert snap["robots"][0] == {"index": 0, "x": 5.0, "y": 0.0, "theta": 0.0, "docked": False,
                                 "bumper": False, "dock_visible": False, "action": None}
    assert snap["robots"][1]["dock_visible"] and snap["robots"][1]["action"]["name"] == "dock"
