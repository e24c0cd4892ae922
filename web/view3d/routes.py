"""Each robot's current leg drawn along the tunnels it will take, in the robot's colour."""

from __future__ import annotations

from typing import Any

import numpy as np

from sim.tunnel_map import TunnelMap
from web.view3d.fleet import FleetState

ROUTE_COLOUR = (240, 140, 20)
ROUTE_HEIGHT_M = 0.3  # just above the floor


def route_polyline(m: TunnelMap, route: tuple[str, ...]) -> list[tuple[float, float]]:
    """The points of a route through the tunnels' bends; a hop with no tunnel goes straight."""
    points = [m.node(route[0]).position] if route else []
    for here, there in zip(route, route[1:], strict=False):
        tunnel = next((t for t in m.tunnels_at(here) if t.other(here) == there), None)
        bends = [] if tunnel is None else list(tunnel.via)
        if tunnel is not None and tunnel.a != here:
            bends.reverse()  # the bends are listed from the tunnel's `a` end
        points += [*bends, m.node(there).position]
    return points


def route_segments(m: TunnelMap, route: tuple[str, ...]) -> np.ndarray:
    """The route as (N, 2, 3) line segments for viser."""
    points = [(x, y, ROUTE_HEIGHT_M) for x, y in route_polyline(m, route)]
    pairs = list(zip(points, points[1:], strict=False))
    return np.asarray(pairs, dtype=np.float32).reshape(-1, 2, 3)


class RouteLines:
    """Keeps one line per robot on a trip, showing the leg it drives now."""

    def __init__(self, scene, m: TunnelMap) -> None:
        self._scene, self._map = scene, m
        self.lines: dict[int, Any] = {}
        self._drawn: dict[int, tuple[str, ...]] = {}

    def show(self, state: FleetState) -> None:
        """Draws new and changed routes; removes the routes of robots no longer on a trip."""
        for robot_id in set(self._drawn) - set(state.routes):
            del self._drawn[robot_id]
            if robot_id in self.lines:
                self.lines.pop(robot_id).remove()
        for robot_id, route in state.routes.items():
            if self._drawn.get(robot_id) != route:
                self._draw(robot_id, route)

    def _draw(self, robot_id: int, route: tuple[str, ...]) -> None:
        self._drawn[robot_id] = route
        if robot_id in self.lines:
            self.lines.pop(robot_id).remove()
        if _known(self._map, route):  # a route through nodes this map lacks is not drawn
            self.lines[robot_id] = self._scene.add_line_segments(
                f"/routes/{robot_id}", route_segments(self._map, route), ROUTE_COLOUR,
                thickness=4.0, thickness_units="screen")


def _known(m: TunnelMap, route: tuple[str, ...]) -> bool:
    names = {node.name for node in m.nodes}
    return len(route) >= 2 and all(node in names for node in route)
