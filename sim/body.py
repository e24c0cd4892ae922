"""The robot body: the iRobot Create 3's limits and exact differential-drive motion."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Create3Config:
    """Limits of the simulated iRobot Create 3.

    Commands beyond the limits are scaled down, both speeds by the same factor, so the robot
    keeps the commanded turn radius: the agent's cruise of 0.4 m/s becomes 0.306 m/s, the real
    robot's top wheel speed. Each wheel is limited to `max_wheel_speed_mps` (so a turning robot
    slows down) and the body to `max_turn_rate_rps`. The robot stops `cmd_timeout_s` after the
    last `cmd_vel`, as the Create 3 does.
    """

    radius_m: float = 0.164
    wheelbase_m: float = 0.233
    max_wheel_speed_mps: float = 0.306
    max_turn_rate_rps: float = 1.9
    cmd_timeout_s: float = 0.5

    @property
    def max_speed_mps(self) -> float:
        """The top forward speed (both wheels at their limit)."""
        return self.max_wheel_speed_mps


def clamp_command(config: Create3Config, linear_mps, angular_rps):
    """Scales (linear, angular) down to the body's limits, keeping the turn radius."""
    linear = np.asarray(linear_mps, dtype=np.float64)
    angular = np.asarray(angular_rps, dtype=np.float64)
    wheel = np.abs(linear) + np.abs(angular) * config.wheelbase_m / 2.0
    with np.errstate(divide="ignore"):
        by_wheel = np.where(wheel > 0, config.max_wheel_speed_mps / wheel, np.inf)
        by_turn = np.where(angular != 0, config.max_turn_rate_rps / np.abs(angular), np.inf)
    scale = np.minimum(1.0, np.minimum(by_wheel, by_turn))
    return linear * scale, angular * scale


def diff_drive(pose, linear_mps, angular_rps, dt_s: float) -> np.ndarray:
    """Moves poses (x, y, theta) exactly along the arcs of constant (linear, angular) speed."""
    pose = np.asarray(pose, dtype=np.float64)
    x, y, theta = pose[..., 0], pose[..., 1], pose[..., 2]
    v = np.asarray(linear_mps, dtype=np.float64)
    w = np.asarray(angular_rps, dtype=np.float64)
    dtheta = w * dt_s
    straight = np.abs(dtheta) < 1e-9
    safe_w = np.where(straight, 1.0, w)
    arc_dx = (v / safe_w) * (np.sin(theta + dtheta) - np.sin(theta))
    arc_dy = -(v / safe_w) * (np.cos(theta + dtheta) - np.cos(theta))
    mid = theta + dtheta / 2.0
    dx = np.where(straight, v * dt_s * np.cos(mid), arc_dx)
    dy = np.where(straight, v * dt_s * np.sin(mid), arc_dy)
    out = np.empty(np.broadcast_shapes(pose.shape, np.shape(dx) + (3,)))
    out[..., 0], out[..., 1] = x + dx, y + dy
    out[..., 2] = wrap_angle(theta + dtheta)
    return out


def wrap_angle(angle_rad):
    """Wraps angles to [-pi, pi)."""
    return (np.asarray(angle_rad) + np.pi) % (2.0 * np.pi) - np.pi
