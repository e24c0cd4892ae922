"""The Create 3 body: command limits, and motion integrated exactly along arcs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.body import Create3Config, clamp_command, diff_drive

CONFIG = Create3Config()


def test_agent_cruise_is_clamped_to_the_real_top_speed():
    v, w = clamp_command(CONFIG, 0.4, 0.0)
    assert float(v) == pytest.approx(0.306) and float(w) == 0.0
    assert CONFIG.max_speed_mps == 0.306


def test_clamping_keeps_the_turn_radius():
    v, w = clamp_command(CONFIG, 0.4, 0.5)
    assert float(v) / float(w) == pytest.approx(0.4 / 0.5)
    wheel = abs(float(v)) + abs(float(w)) * CONFIG.wheelbase_m / 2
    assert wheel == pytest.approx(CONFIG.max_wheel_speed_mps)


def test_turn_rate_is_limited():
    v, w = clamp_command(CONFIG, 0.0, 5.0)
    assert float(w) == pytest.approx(1.9) and float(v) == 0.0
    v, w = clamp_command(CONFIG, -0.05, -3.0)
    assert float(w) == pytest.approx(-1.9) and float(v) / float(w) == pytest.approx(0.05 / 3.0)


def test_commands_within_limits_pass_unchanged():
    v, w = clamp_command(CONFIG, np.array([0.1, -0.2]), np.array([0.3, 0.0]))
    assert list(v) == [0.1, -0.2] and list(w) == [0.3, 0.0]


def test_straight_line():
    pose = diff_drive([1.0, 2.0, math.pi / 2], 0.3, 0.0, 2.0)
    assert pose == pytest.approx([1.0, 2.6, math.pi / 2])


def test_quarter_circle_matches_the_closed_form_arc():
    radius, w = 0.5, 0.4
    t = (math.pi / 2) / w
    pose = diff_drive([0.0, 0.0, 0.0], radius * w, w, t)
    assert pose == pytest.approx([radius, radius, math.pi / 2])


def test_arc_at_any_time_matches_the_circle():
    v, w, x0, y0, th0 = 0.2, -0.7, 3.0, -1.0, 0.4
    for t in (0.1, 1.3, 7.9):
        pose = diff_drive([x0, y0, th0], v, w, t)
        r = v / w
        expected_x = x0 + r * (math.sin(th0 + w * t) - math.sin(th0))
        expected_y = y0 - r * (math.cos(th0 + w * t) - math.cos(th0))
        assert pose[0] == pytest.approx(expected_x, abs=1e-12)
        assert pose[1] == pytest.approx(expected_y, abs=1e-12)
        assert math.cos(pose[2]) == pytest.approx(math.cos(th0 + w * t))


def test_many_small_steps_equal_one_big_step():
    pose = np.array([0.5, 0.5, 1.0])
    for _ in range(100):
        pose = diff_drive(pose, 0.25, 0.9, 0.01)
    assert pose == pytest.approx(diff_drive([0.5, 0.5, 1.0], 0.25, 0.9, 1.0), abs=1e-12)


def test_full_circle_returns_to_the_start():
    pose = diff_drive([2.0, 3.0, 0.5], 0.3, 1.5, 2 * math.pi / 1.5)
    assert pose == pytest.approx([2.0, 3.0, 0.5], abs=1e-12)


def test_vectorised_over_robots():
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, math.pi]])
    out = diff_drive(poses, np.array([0.1, 0.2]), np.array([0.0, 0.0]), 1.0)
    assert out[:, :2] == pytest.approx(np.array([[0.1, 0.0], [0.8, 1.0]]))
