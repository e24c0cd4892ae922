"""The robots in the scene: a marker per robot, posed and labelled from the fleet state."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from sim.tunnel_map import TunnelMap
from web.view3d.fleet import FleetState, RobotView

STATE_COLOURS = {"busy": (240, 140, 20), "idle": (30, 170, 90), "offline": (130, 130, 130)}
PIN_HEIGHT_M = 14.0  # the pin over each robot, so it shows from across the campus
HEAD_RADIUS_M = 2.5


@dataclass
class RobotMarker:
    """One robot's handles: a frame that carries its body, a pin with a head, and a label."""

    frame: Any
    body: Any
    pin: Any
    head: Any
    label: Any


def robot_position(robot: RobotView, m: TunnelMap) -> tuple[float, float, float] | None:
    """Where to draw a robot [m, m, rad]: its pose, else its last beacon, else its home dock."""
    if robot.pose is not None:
        return robot.pose
    for node in (robot.last_beacon, robot.home):
        if node is not None and node in {n.name for n in m.nodes}:
            x, y = m.node(node).position
            return (x, y, 0.0)
    return None


def robot_caption(robot: RobotView) -> str:
    """The text over a robot: name, state and battery."""
    battery = "" if robot.battery is None else f" {round(robot.battery * 100)}%"
    return f"{robot.name} · {robot.state}{battery}"


class RobotMarkers:
    """Keeps a marker per robot in step with the fleet state."""

    def __init__(self, scene, m: TunnelMap, *, light: bool = False) -> None:
        self._scene, self._map, self._light = scene, m, light
        self.markers: dict[int, RobotMarker] = {}
        self._drawn: dict[int, RobotView] = {}

    def show(self, state: FleetState) -> None:
        """Moves, recolours and relabels the robots that changed; adds the new ones."""
        for robot in state.robots.values():
            if self._drawn.get(robot.id) == robot:
                continue  # one robot's report redraws that robot only
            marker = self.markers.get(robot.id) or self._add(robot)
            self._update(marker, robot)
            self._drawn[robot.id] = robot

    def _add(self, robot: RobotView) -> RobotMarker:
        name, shadow = f"/robots/{robot.id}", not self._light
        marker = RobotMarker(
            frame=self._scene.add_frame(name, show_axes=False),
            body=self._scene.add_box(f"{name}/body", dimensions=(0.7, 0.5, 0.4),
                                     position=(0.0, 0.0, 0.2), cast_shadow=shadow),
            pin=self._scene.add_cylinder(f"{name}/pin", radius=0.25, height=PIN_HEIGHT_M,
                                         position=(0.0, 0.0, PIN_HEIGHT_M / 2), cast_shadow=False),
            head=self._scene.add_icosphere(f"{name}/head", radius=HEAD_RADIUS_M, subdivisions=2,
                                           position=(0.0, 0.0, PIN_HEIGHT_M), cast_shadow=False),
            label=self._scene.add_label(f"{name}/label", "", anchor="bottom-center",
                                        position=(0.0, 0.0, PIN_HEIGHT_M + HEAD_RADIUS_M),
                                        font_screen_scale=1.1),
        )
        self.markers[robot.id] = marker
        return marker

    def _update(self, marker: RobotMarker, robot: RobotView) -> None:
        where = robot_position(robot, self._map)
        marker.frame.visible = where is not None
        if where is not None:
            x, y, yaw = where
            marker.frame.position = (x, y, 0.0)
            marker.frame.wxyz = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        colour = STATE_COLOURS.get(robot.state, STATE_COLOURS["offline"])
        marker.body.color = marker.pin.color = marker.head.color = colour
        marker.label.text = robot_caption(robot)
