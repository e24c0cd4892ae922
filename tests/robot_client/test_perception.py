"""Perception from real simulated LiDAR scans and beacon samples (pure functions)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robot_client.config import PerceptionConfig
from robot_client.perception import (
    BeaconWindows,
    Perception,
    ScanView,
    corridor,
    facing_wall,
    intersection,
)
from sim.robot import BeaconSample, LidarScan, Pose, Readings
from sim.sensors import SensorConfig, beam_angles_rad, lidar
from sim.tunnel_map import load_map, shipped_map_path
from sim.world import build_world

CONFIG = PerceptionConfig()
CLEAN = SensorConfig(lidar_noise_frac=0.0, lidar_dropout=0.0)


@pytest.fixture(scope="module")
def maze():
    return build_world(load_map(shipped_map_path("test-maze")))


def view_at(world, x, y, theta) -> ScanView:
    """The scan a robot at this pose sees (no noise), as perception takes it."""
    angles = beam_angles_rad(CLEAN)
    ranges = lidar(world, (x, y, theta), np.random.default_rng(0), CLEAN)
    return ScanView(LidarScan(0.0, float(angles[0]), float(angles[1] - angles[0]), ranges))


def test_the_right_wall_in_a_tunnel(maze):
    # In the tunnel south of I1 (x from -1.5 to 1.5), heading north, 0.4 m from the east wall.
    d, wa = facing_wall(view_at(maze, 1.1, -6.0, math.pi / 2), CONFIG)
    assert d == pytest.approx(0.4, abs=0.02) and abs(wa) <= 1.0
    _, into = facing_wall(view_at(maze, 1.1, -6.0, math.pi / 2 - 0.2), CONFIG)
    assert into == pytest.approx(math.degrees(0.2), abs=1.5)  # turned right: into the wall


def test_a_tunnel_is_no_intersection_but_its_mouth_is(maze):
    assert intersection(view_at(maze, 1.1, -6.0, math.pi / 2), CONFIG) is None
    f, left, u = intersection(view_at(maze, 1.1, -1.4, math.pi / 2), CONFIG)
    assert f > 8.0  # straight on: I1's north tunnel, free for the lane's whole length
    assert 3.0 < left < 7.0 and 1.0 < u < 4.0  # the lanes toward the west tunnel and back


def test_the_free_lane_ahead_is_not_a_sector_minimum(maze):
    # Near the east wall, heading north: a bare [-15, 15] minimum would see the wall at 1.5 m;
    # the robot-wide lane ahead runs on to the far end of the north tunnel.
    f, _, _ = intersection(view_at(maze, 1.1, -1.4, math.pi / 2), CONFIG)
    assert f > 8.0


def test_the_corridor_offset_from_its_centre_line(maze):
    offset, angle = corridor(view_at(maze, 1.1, -6.0, math.pi / 2), CONFIG)
    assert offset == pytest.approx(1.1, abs=0.03) and abs(angle) <= 1.0
    centred, _ = corridor(view_at(maze, 0.0, -6.0, math.pi / 2), CONFIG)
    assert abs(centred) < 0.03


def samples(beacon: str, rssi: list[float], start_s: float = 0.0) -> list[BeaconSample]:
    return [BeaconSample(beacon, r, start_s + i / 3) for i, r in enumerate(rssi)]


def test_the_closest_beacon_needs_enough_samples_and_strength():
    windows = BeaconWindows(CONFIG)
    windows.add(samples("I1", [-65.0, -66.0, -64.0]))
    assert windows.closest(1.0) is None  # three samples: not yet
    windows.add(samples("I1", [-65.0], 1.0))
    assert windows.closest(1.5) == ("I1", pytest.approx(-65.0))
    faint = BeaconWindows(CONFIG)
    faint.add(samples("B1", [-74.0, -90.0, -95.0, -73.0, -99.0, -92.0]))
    assert faint.closest(2.0) is None  # two lucky samples above the floor do not make it near


def test_the_closest_beacon_changes_only_when_clearly_beaten():
    windows = BeaconWindows(CONFIG)
    windows.add(samples("I1", [-68.0] * 6) + samples("I2", [-67.0] * 6))
    assert windows.closest(2.0, current="I1")[0] == "I1"  # 1 dB is noise
    windows.add(samples("I2", [-63.0] * 6, 1.0))
    assert windows.closest(3.0, current="I1")[0] == "I2"
    assert windows.closest(30.0) is None  # old samples are forgotten


def test_a_beacon_left_behind_does_not_hold_off_the_one_reached():
    # stopped between them: the one behind no longer near (under -72 dBm), the one ahead near,
    # though not by the 3 dB margin: the one ahead is the closest
    windows = BeaconWindows(CONFIG)
    windows.add(samples("B1", [-73.0] * 6) + samples("I1", [-70.5] * 6))
    assert windows.closest(2.0, current="B1")[0] == "I1"


def readings(stamp_s: float) -> Readings:
    return Readings(stamp_s, None, True, False, [], False, None, Pose(0.0, 0.0, 0.0))


def test_belief_updates_queue_up_to_ten_for_a_slow_cycle():
    perception = Perception(CONFIG)
    for k in range(12):
        perception.sense(readings(k / 10))
    assert perception.dropped == 2
    first = perception.next_update()
    assert first.stamp_s == pytest.approx(0.2)
    assert [str(p) for p in first.percepts] == ["bumperPressed"]
    rest = [perception.next_update() for _ in range(9)]
    assert rest[-1].stamp_s == pytest.approx(1.1) and perception.next_update() is None
