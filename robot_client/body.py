"""The body a robot client drives: one small interface for the simulated and the real robot.

A body is anything with these four members (a `typing.Protocol`, so no base class is needed):

- `cmd_vel(linear_mps, angular_rps)`: sets the velocity until the next command; the body
  stops by itself when commands stop (the Create 3 after 0.5 s). Returns at once.
- `dock()` and `undock()`: start the body's own dock or undock action and return at once;
  the action's progress shows in `read().action` (`running`, then `succeeded` or `failed`).
- `read() -> sim.robot.Readings`: the latest readings: the LiDAR scan (`LidarScan`: bearings
  from `angle_min_rad` by `angle_increment_rad`, 0 ahead, negative on the right, infinity for
  no return), the bumper, the dock's IR field, beacon samples heard since the last read, the
  docked flag, the last dock action's status, and the body's own pose estimate.

`sim.robot.RobotHandle` is the simulated body. A real Create 3 is one adapter file over ROS 2:
`cmd_vel` publishes a `geometry_msgs/Twist` on `/cmd_vel`; `dock`/`undock` send goals to the
`/dock` and `/undock` actions and keep their result for `read().action`; `read()` returns the
latest `/scan` (`sensor_msgs/LaserScan` carries the same angle_min/angle_increment/ranges),
`/hazard_detection` (a BUMP hazard: `bumper_pressed`), `/dock_status` (`is_docked`,
`dock_visible`), the BLE scanner's advertisements, and `/odom` as the pose.
"""

from __future__ import annotations

from typing import Protocol

from sim.robot import Readings


class Body(Protocol):
    """What a robot client needs of a body (see the module's docstring)."""

    def cmd_vel(self, linear_mps: float, angular_rps: float) -> None:
        """Sets the velocity until the next command."""

    def dock(self) -> object:
        """Starts docking; the outcome shows in `read().action`."""

    def undock(self) -> object:
        """Starts undocking; the outcome shows in `read().action`."""

    def read(self) -> Readings:
        """The latest readings."""
