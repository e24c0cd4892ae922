"""Each behaviour's success criterion, judged on the simulator's ground truth every period.

- wall following: the robot drives the whole hallway run, its centre's distance to the
  right-hand wall within the setpoint's band all along, without a collision;
- an intersection: after reaching the node's square, the first branch the robot gets
  `BRANCH_DEPTH_M` into is the instructed one, and it heads along it, away from the node;
- docking: the body reports the robot docked;
- collision: the robot touches the placed obstacle, then gets `PASSED_M` beyond it, heading
  along the hallway and clear of everything.
"""

from __future__ import annotations

import math

from robot_client.experiment.spots import BRANCH_DEPTH_M, OBSTACLE_RADIUS_M, PASSED_M, Spot
from sim.map_model import SIDE_VECTORS, SIDES
from sim.simulator import Simulator

WALL_BAND_M = 0.05 # [m] wall following holds the wall within setpoint +- this
REACHED_M = 1.0  # [m] within this of the node's square, the robot has reached the node
HEADING_OK_DEG = 60.0  # leaving a branch: heading within this of the branch's direction
DRIVING_ON_DEG = 45.0  # past an obstacle: heading within this of the hallway's direction
TOUCH_M = 0.03  # [m] the robot's body this close to the obstacle's surface: a touch


def _off_deg(theta: float, direction: tuple[float, float]) -> float:
    wrapped = (theta - math.atan2(direction[1], direction[0]) + math.pi) % (2 * math.pi)
    return abs(math.degrees(wrapped - math.pi))


class Judge:
    """Watches one trial; `done` once the outcome is known, `verdict()` the result."""

    def __init__(self, spot: Spot, sim: Simulator, setpoint_m: float) -> None:
        self.spot, self.sim, self.setpoint_m = spot, sim, setpoint_m
        self.done, self.ok, self.why = False, False, "ran out of time"

    def pose(self) -> tuple[float, float, float]:
        """The robot's true pose now."""
        x, y, theta = self.sim.poses[0]
        return float(x), float(y), float(theta)

    def observe(self) -> None:
        """Looks at the world after one period."""

    def verdict(self) -> tuple[bool, str]:
        """(success, why not)."""
        return self.ok, "" if self.ok else self.why


class WallJudge(Judge):
    """Holds the band for the whole run."""

    def __init__(self, spot: Spot, sim: Simulator, setpoint_m: float) -> None:
        super().__init__(spot, sim, setpoint_m)
        self.trace: list[tuple[float, float]] = []  # (time, true wall distance)

    def observe(self) -> None:
        x, y, _ = self.pose()
        along, right = self.spot.local(x, y)
        distance = self.spot.width_m / 2.0 - right
        self.trace.append((self.sim.now_s, distance))
        if abs(distance - self.setpoint_m) > WALL_BAND_M and not self.done:
            self.done, self.why = True, (f"left the band at {self.sim.now_s:.1f} s: "
                                         f"{distance:.3f} m from the wall")
        elif int(self.sim.collisions[0]) and not self.done:
            self.done, self.why = True, "hit something"
        elif along <= self.spot.end_m and not self.done:
            self.done = self.ok = True


class IntersectionJudge(Judge):
    """Ends up in the instructed branch."""

    reached = False

    def observe(self) -> None:
        x, y, theta = self.pose()
        node = self.spot.map.node(self.spot.node)
        reach = self.spot.half_m + REACHED_M
        if max(abs(x - node.x), abs(y - node.y)) <= reach:
            self.reached = True
        if not self.reached:
            return
        for side in SIDES:
            tunnel = self.spot.map.tunnel_on(node.name, side)
            if tunnel is None:
                continue
            v = SIDE_VECTORS[side]
            along = (x - node.x) * v[0] + (y - node.y) * v[1]
            across = -(x - node.x) * v[1] + (y - node.y) * v[0]
            if along >= self.spot.half_m + BRANCH_DEPTH_M and abs(across) <= (
                    self.spot.map.width_of(tunnel) / 2.0):
                self._judge(side, _off_deg(theta, v))
                return

    def _judge(self, side: str, off_deg: float) -> None:
        self.done = True
        if side != self.spot.exit:
            self.why = f"took the {side} branch, not the {self.spot.exit} one"
        elif off_deg > HEADING_OK_DEG:
            self.why = f"in the {side} branch but heading {off_deg:.0f} degrees off it"
        else:
            self.ok = True


class DockJudge(Judge):
    """Docked."""

    def observe(self) -> None:
        if bool(self.sim.docked[0]):
            self.done = self.ok = True


class CollisionJudge(Judge):
    """Touches the obstacle, recovers, and drives on past it."""

    touched = False

    def observe(self) -> None:
        x, y, theta = self.pose()
        ox, oy = self.spot.obstacle_xy()
        gap = math.hypot(x - ox, y - oy) - OBSTACLE_RADIUS_M - self.sim.config.body.radius_m
        if gap <= TOUCH_M:
            self.touched = True
        along, _ = self.spot.local(x, y)
        _, v, _ = self.spot.frame()
        heading_off = _off_deg(theta, (-v[0], -v[1]))
        if along <= self.spot.obstacle_m - PASSED_M:
            self.done = True
            if not self.touched:
                self.why = "never touched the obstacle (collision handling not exercised)"
            elif heading_off > DRIVING_ON_DEG:
                self.why = f"past the obstacle but heading {heading_off:.0f} degrees off"
            elif bool(self.sim.contact[0]):
                self.why = "past the obstacle but against something"
            else:
                self.ok = True
        elif not self.touched:
            self.why = "never reached the obstacle"
        else:
            self.why = "touched the obstacle but did not get past it"


JUDGES = {"wall_following": WallJudge, "docking": DockJudge, "collision": CollisionJudge,
          "intersection_forward": IntersectionJudge, "intersection_left": IntersectionJudge,
          "intersection_right": IntersectionJudge, "intersection_u_turn": IntersectionJudge}
