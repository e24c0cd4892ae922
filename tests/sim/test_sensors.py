"""Sensor models: LiDAR noise, beacon RSSI statistics, the dock's IR field, sensor rates."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim import sensors
from sim.sensors import SensorConfig
from sim.simulator import Simulator

CONFIG = SensorConfig()


def test_lidar_noise_is_one_percent_of_range(rng):
    true_m = np.full(200_000, 5.0)
    ranges = sensors.noisy_ranges(true_m, CONFIG, rng)
    finite = ranges[np.isfinite(ranges)]
    assert finite.mean() == pytest.approx(5.0, abs=0.001)
    assert finite.std() == pytest.approx(0.05, rel=0.02)
    assert (1 - len(finite) / len(ranges)) == pytest.approx(CONFIG.lidar_dropout, abs=0.001)


def test_lidar_misses_and_out_of_range_read_infinity(rng):
    ranges = sensors.noisy_ranges(np.array([np.inf, 0.05, 13.0, 2.0]), CONFIG, rng)
    assert np.isinf(ranges[:3]).all()


def test_rssi_follows_the_path_loss_law_with_3_5_db_noise(rng):
    distances = np.array([1.0, 3.1623, 10.0, 25.0])
    samples = np.array([sensors.rssi_samples(distances, np.zeros(4), CONFIG, rng)[1]
                        for _ in range(20_000)])
    expected = -59.0 - 20.0 * np.log10(distances)
    assert samples.mean(axis=0) == pytest.approx(expected, abs=0.1)
    assert samples.std(axis=0) == pytest.approx([3.5] * 4, rel=0.03)


def test_rssi_is_floored_at_half_a_metre_and_silent_beyond_30_m(rng):
    assert sensors.mean_rssi_dbm(0.1, CONFIG) == pytest.approx(-59.0 - 20.0 * math.log10(0.5))
    heard, rssi = sensors.rssi_samples(np.array([29.9, 30.1, 80.0]), np.zeros(3), CONFIG, rng)
    assert list(heard) == [0] and len(rssi) == 1


def test_beacon_distance_is_three_dimensional():
    beacons = np.array([[3.0, 4.0, 3.0]])
    assert sensors.beacon_distances_m(np.array([[3.0, 4.0]]), beacons, CONFIG)[0, 0] == 3.0
    assert sensors.beacon_distances_m(np.array([[0.0, 0.0]]), beacons, CONFIG)[0, 0] == \
        pytest.approx(math.sqrt(34.0))


def test_wall_attenuation_counts_walls_in_the_way(maze_world):
    walls = maze_world.segments[: maze_world.wall_count]
    through = sensors.walls_between(-10.0, 0.0, maze_world.beacons, walls)
    names = list(maze_world.beacon_names)
    assert through[names.index("B1")] == 0  # straight down the tunnel
    assert through[names.index("B5")] >= 2  # out through the walls and back in
    config = SensorConfig(wall_attenuation_db=6.0)
    plain = sensors.rssi_samples(np.array([12.0]), np.array([2.0]), CONFIG,
                                 np.random.default_rng(5))[1]
    damped = sensors.rssi_samples(np.array([12.0]), np.array([2.0]), config,
                                  np.random.default_rng(5))[1]
    assert damped[0] == pytest.approx(plain[0] - 12.0)


def test_ir_field_is_a_one_metre_fifty_degree_cone():
    docks = np.array([[0.0, 0.0, 1.0, 0.0]])  # emitter at the origin, beam along +x
    poses = np.array([
        [0.9, 0.0, 0.0], [1.1, 0.0, 0.0],
        [math.cos(math.radians(20)) * 0.8, math.sin(math.radians(20)) * 0.8, 2.0],
        [math.cos(math.radians(30)) * 0.8, math.sin(math.radians(30)) * 0.8, 0.0],
        [-0.5, 0.0, 0.0],
    ])
    assert list(sensors.ir_visible(poses, docks, CONFIG)) == [0, -1, 0, -1, -1]


def test_schedules_fire_at_their_rates():
    fired = [sensors.due(t, 3.0, 20_000, np.array([0, 5])) for t in range(1, 501)]
    assert np.sum(fired, axis=0).tolist() == [30, 30]
    lidar = [sensors.due(t, 10.0, 20_000, np.array([3])) for t in range(1, 101)]
    assert int(np.sum(lidar)) == 20


def test_simulated_robot_scans_at_10_hz_and_hears_each_beacon_at_3_hz(maze_world):
    sim = Simulator(maze_world, [[5.0, 0.0, 0.0]], seed=3)
    stamps = []
    for _ in range(10 * 50):
        sim.step()
        reading = sim.readings(0) if sim.tick % 50 == 0 else None
        if reading is not None:
            stamps.append(reading)
    samples = [b for r in stamps for b in r.beacons]
    per_beacon = {name: sum(1 for b in samples if b.beacon == name) for name in ("I1", "B1")}
    assert per_beacon == {"I1": 30, "B1": 30}
    assert all(-100 < b.rssi_dbm < -40 for b in samples)
    last = stamps[-1].lidar
    assert last.ranges_m.shape == (360,)
    assert last.angle_increment_rad == pytest.approx(math.radians(1.0))
    assert sim.now_s - 0.1 < last.stamp_s <= sim.now_s


def test_lidar_is_a_pure_function_of_world_pose_and_generator(maze_world):
    a = sensors.lidar(maze_world, (5.0, 0.3, 0.0), np.random.default_rng(3))
    b = sensors.lidar(maze_world, (5.0, 0.3, 0.0), np.random.default_rng(3))
    assert np.array_equal(a, b)
    assert a[270] == pytest.approx(1.2, rel=0.05)  # the left wall, 90 degrees
