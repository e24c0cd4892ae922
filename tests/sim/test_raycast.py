"""LiDAR ray casting against analytic ranges, and the numba grid walk against NumPy."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.raycast import cast_scans
from sim.sensors import SensorConfig, beam_angles_rad

ANGLES = beam_angles_rad(SensorConfig())
RADIUS = 0.164


def scan(world, poses, backend="numba"):
    """True ranges of every robot's 360 beams."""
    return cast_scans(world, np.asarray(poses, dtype=float), ANGLES, 12.0, RADIUS, backend)


def beam(deg: float) -> int:
    """The index of the beam at a bearing (0 ahead, negative right)."""
    return int(round(deg)) + 180


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_robot_in_a_straight_tunnel_sees_both_walls(maze_world, backend):
    # I1-B1 runs east along y = 0 between walls at y = +-1.5; B1's end wall is at x = 11.5.
    ranges = scan(maze_world, [[5.0, 0.3, 0.0]], backend)[0]
    assert ranges[beam(90)] == pytest.approx(1.2)
    assert ranges[beam(-90)] == pytest.approx(1.8)
    assert ranges[beam(0)] == pytest.approx(6.5)
    for deg in (20, 45, 70, 135):
        assert ranges[beam(deg)] == pytest.approx(1.2 / math.sin(math.radians(deg)))
    for deg in (-30, -60, -150):
        assert ranges[beam(deg)] == pytest.approx(1.8 / abs(math.sin(math.radians(deg))))


def test_beyond_twelve_metres_is_no_return(maze_world):
    # Looking west from x = 5 the tunnel runs through I1 to B3's end wall at x = -11.5.
    ranges = scan(maze_world, [[5.0, 0.0, 0.0]])[0]
    assert math.isinf(ranges[beam(180) % 360])
    assert ranges[beam(-170)] == pytest.approx(1.5 / math.sin(math.radians(10)))  # through I1


def test_heading_rotates_the_scan(maze_world):
    north = scan(maze_world, [[0.3, 5.0, math.pi / 2]])[0]
    assert north[beam(90)] == pytest.approx(1.8)  # the west wall at x = -1.5
    assert north[beam(-90)] == pytest.approx(1.2)


def test_other_robots_and_cylinders_are_seen_not_oneself(maze_world):
    ranges = scan(maze_world, [[5.0, 0.0, 0.0], [7.0, 0.0, math.pi]])
    assert ranges[0, beam(0)] == pytest.approx(2.0 - RADIUS)
    assert ranges[1, beam(0)] == pytest.approx(2.0 - RADIUS)
    assert ranges[0, beam(90)] == pytest.approx(1.5)


def test_box_and_cylinder_obstacles(campus_world):
    # TunnelJunction has a cylinder (r 0.25) at dx 0.8, dy -20: on the tunnel south of it.
    jx, jy = campus_world.map.node("TunnelJunction").position
    ranges = scan(campus_world, [[jx + 0.8, jy - 25.0, math.pi / 2]])[0]
    assert ranges[beam(0)] == pytest.approx(5.0 - 0.25)
    ux, uy = campus_world.map.node("UC").position
    box = scan(campus_world, [[ux + 25.0, uy - 0.7, 0.0]])[0]
    assert 4.6 < box[beam(0)] < 4.8  # the box's near face, 0.6 x 0.4 m turned 15 degrees


def test_numba_and_numpy_agree_on_the_campus(campus_world):
    rng = np.random.default_rng(7)
    m = campus_world.map
    poses = []
    for k in range(60):
        path = m.path_of(m.tunnels[k % len(m.tunnels)])
        a, b = np.array(path[0]), np.array(path[1])
        x, y = a + (b - a) * rng.uniform(0.05, 0.95) + rng.uniform(-1.0, 1.0, 2)
        poses.append([x, y, rng.uniform(-math.pi, math.pi)])
    fast, slow = scan(campus_world, poses), scan(campus_world, poses, "numpy")
    assert np.array_equal(np.isinf(fast), np.isinf(slow))
    finite = np.isfinite(fast)
    assert finite.mean() > 0.5
    assert np.allclose(fast[finite], slow[finite], atol=1e-9)


def test_which_selects_the_scanning_robots(maze_world):
    poses = np.array([[5.0, 0.0, 0.0], [7.0, 0.0, math.pi], [0.0, 5.0, 1.0]])
    all_three = cast_scans(maze_world, poses, ANGLES, 12.0, RADIUS)
    some = cast_scans(maze_world, poses, ANGLES, 12.0, RADIUS, which=np.array([2, 0]))
    assert np.array_equal(some, all_three[[2, 0]])
    numpy_some = cast_scans(maze_world, poses, ANGLES, 12.0, RADIUS, "numpy", np.array([2, 0]))
    assert np.allclose(numpy_some, some)


def test_unknown_backend_is_refused(maze_world):
    with pytest.raises(ValueError, match="backend"):
        cast_scans(maze_world, np.zeros((1, 3)), ANGLES, 12.0, RADIUS, backend="gpu")
