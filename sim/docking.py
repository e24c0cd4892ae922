"""The dock and undock actions, as manoeuvres the simulator drives tick by tick.

Docking follows the Create 3's own action: from anywhere in the dock's IR field, back off to a
point on the dock's axis, turn to face the dock, and drive in slowly while correcting the
heading. It succeeds only if the robot ends within `DOCK_TOLERANCE_M` and
`DOCK_TOLERANCE_DEG` of the docked pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim.geometry import Dock

DOCK_TOLERANCE_M = 0.075
DOCK_TOLERANCE_DEG = 6.0
APPROACH_M = 0.5  # [m] the line-up point, out along the axis from the docked pose
DOCK_SPEED_MPS = 0.1
DOCK_TURN_RPS = 0.8
UNDOCK_DISTANCE_M = 0.5
DOCK_TIMEOUT_S = 60.0


@dataclass
class ActionStatus:
    """The state of a robot's last dock or undock action."""

    name: str  # "dock" | "undock"
    state: str  # "running" | "succeeded" | "failed"
    message: str = ""


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class DockManoeuvre:
    """Steers a robot onto a dock: line up on the axis, face the dock, drive in."""

    def __init__(self, dock: Dock, timeout_s: float = DOCK_TIMEOUT_S) -> None:
        self.dock, self.elapsed_s, self.timeout_s = dock, 0.0, timeout_s
        self.phase = "line_up"
        self.status = ActionStatus("dock", "running", "lining up on the dock's axis")

    def command(self, pose, dt_s: float, ir_in_view: bool = True) -> tuple[float, float]:
        """The (linear, angular) command for this tick; sets `status` when the action ends.

        While driving in, the robot must stay in the dock's IR field, as the real one steers by it.
        """
        self.elapsed_s += dt_s
        if self.elapsed_s > self.timeout_s:
            self.status = ActionStatus("dock", "failed", "timed out before reaching the dock")
            return 0.0, 0.0
        if self.phase == "drive_in" and not ir_in_view:
            self.status = ActionStatus("dock", "failed", "lost the dock's IR field driving in")
            return 0.0, 0.0
        return getattr(self, f"_{self.phase}")(pose)

    def _approach_point(self) -> tuple[float, float]:
        x, y, _ = self.dock.pose
        ax, ay = self.dock.axis_out
        return x + ax * APPROACH_M, y + ay * APPROACH_M

    def _line_up(self, pose) -> tuple[float, float]:
        tx, ty = self._approach_point()
        distance = math.hypot(tx - pose[0], ty - pose[1])
        if distance < 0.01:
            self.phase = "face"
            return 0.0, 0.0
        return _go_to(pose, tx, ty, distance)

    def _face(self, pose) -> tuple[float, float]:
        error = _wrap(self.dock.pose[2] - pose[2])
        if abs(error) < math.radians(0.5):
            self.phase = "drive_in"
            return 0.0, 0.0
        return 0.0, max(-DOCK_TURN_RPS, min(DOCK_TURN_RPS, 2.0 * error))

    def _drive_in(self, pose) -> tuple[float, float]:
        x, y, heading = self.dock.pose
        ax, ay = self.dock.axis_out
        remaining = (pose[0] - x) * ax + (pose[1] - y) * ay
        if remaining <= 0.002:
            self._finish(pose)
            return 0.0, 0.0
        lateral = (pose[0] - x) * -ay + (pose[1] - y) * ax
        error = _wrap(heading - pose[2])
        return min(DOCK_SPEED_MPS, remaining * 2 + 0.01), 2.0 * error + 3.0 * lateral

    def _finish(self, pose) -> None:
        x, y, heading = self.dock.pose
        off_m = math.hypot(pose[0] - x, pose[1] - y)
        off_deg = abs(math.degrees(_wrap(heading - pose[2])))
        if off_m <= DOCK_TOLERANCE_M and off_deg <= DOCK_TOLERANCE_DEG:
            self.status = ActionStatus("dock", "succeeded", f"docked at {self.dock.node}")
        else:
            self.status = ActionStatus("dock", "failed", f"missed the dock by {off_m:.3f} m "
                                                         f"and {off_deg:.1f} degrees")


def _go_to(pose, tx: float, ty: float, distance: float) -> tuple[float, float]:
    """Turn towards a point on the spot, then drive to it (backwards when it lies behind)."""
    bearing = _wrap(math.atan2(ty - pose[1], tx - pose[0]) - pose[2])
    reverse = abs(bearing) > math.pi / 2
    error = _wrap(bearing - math.pi) if reverse else bearing
    turn = max(-DOCK_TURN_RPS, min(DOCK_TURN_RPS, 2.5 * error))
    if abs(error) > math.radians(10):
        return 0.0, turn
    speed = min(DOCK_SPEED_MPS, distance)
    return (-speed if reverse else speed), turn


class UndockManoeuvre:
    """Backs straight out of the dock by `UNDOCK_DISTANCE_M`."""

    def __init__(self) -> None:
        self.travelled_m = 0.0
        self.status = ActionStatus("undock", "running", "backing out of the dock")

    def command(self, pose, dt_s: float, ir_in_view: bool = True) -> tuple[float, float]:
        """The command for this tick; sets `status` once the robot is clear."""
        if self.travelled_m >= UNDOCK_DISTANCE_M - 1e-9:
            self.status = ActionStatus("undock", "succeeded", "undocked")
            return 0.0, 0.0
        step = min(DOCK_SPEED_MPS, (UNDOCK_DISTANCE_M - self.travelled_m) / dt_s)
        self.travelled_m += step * dt_s
        return -step, 0.0
