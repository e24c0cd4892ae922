"""The simulated world built from a tunnel map: walls, obstacles, beacons, docks, a grid."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim import geometry
from sim.grid import SegmentGrid, build_grid
from sim.map_model import TunnelMap

BEACON_HEIGHT_M = 3.0
WALL_HEIGHT_M = 2.5


@dataclass(frozen=True)
class World:
    """Everything static a robot can see or hit, as arrays ready for vectorised sensing."""

    map: TunnelMap
    segments: np.ndarray  # (N, 6) walls and box outlines: x1, y1, x2, y2, normal x, normal y
    wall_count: int  # segments[:wall_count] are tunnel walls, the rest outline boxes
    cylinders: np.ndarray  # (M, 3) x, y, radius
    beacon_names: tuple[str, ...]
    beacons: np.ndarray  # (K, 3) x, y, z of each node's beacon
    docks: tuple[geometry.Dock, ...]
    grid: SegmentGrid

    def export_geometry(self) -> dict:
        """Plain data for a 3-D view: wall boxes, obstacles, beacons and docks."""
        return {
            "name": self.map.name,
            "walls": [_wall_box(row) for row in self.segments[: self.wall_count]],
            "cylinders": [_cylinder(row) for row in self.cylinders],
            "boxes": [_box(self.map, o) for o in self.map.obstacles if o.shape == "box"],
            "beacons": [
                {"name": name, "position": [float(v) for v in xyz]}
                for name, xyz in zip(self.beacon_names, self.beacons, strict=True)
            ],
            "docks": [_dock(dock) for dock in self.docks],
            "bounds": self.bounds(),
        }

    def bounds(self) -> dict[str, float]:
        """The world's extent in metres."""
        xs, ys = self.segments[:, [0, 2]], self.segments[:, [1, 3]]
        return {"x_min": float(xs.min()), "x_max": float(xs.max()),
                "y_min": float(ys.min()), "y_max": float(ys.max())}

    def dock_at(self, node: str) -> geometry.Dock:
        """The dock of a destination node."""
        for dock in self.docks:
            if dock.node == node:
                return dock
        raise KeyError(f"no dock at {node!r}")


def build_world(m: TunnelMap, cell_m: float = 3.0) -> World:
    """Generates the world's geometry from a validated tunnel map."""
    half = geometry.node_half_sizes_m(m)
    walls = geometry.node_walls(m, half) + geometry.tunnel_walls(m, half)
    boxes = geometry.box_walls(m)
    segments = geometry.segments_array(walls + boxes)
    cylinders = [
        (*geometry.obstacle_centre(m, o), o.radius_m) for o in m.obstacles if o.shape == "cylinder"
    ]
    return World(
        map=m,
        segments=segments,
        wall_count=len(walls),
        cylinders=np.asarray(cylinders, dtype=np.float64).reshape(-1, 3),
        beacon_names=tuple(node.name for node in m.nodes),
        beacons=np.asarray([(n.x, n.y, BEACON_HEIGHT_M) for n in m.nodes], dtype=np.float64),
        docks=tuple(geometry.docks(m, half)),
        grid=build_grid(segments, cell_m=cell_m),
    )


def _wall_box(row: np.ndarray) -> dict:
    x1, y1, x2, y2, nx, ny = (float(v) for v in row)
    t = geometry.WALL_THICKNESS_M
    centre = [(x1 + x2) / 2 + nx * t / 2, (y1 + y2) / 2 + ny * t / 2, WALL_HEIGHT_M / 2]
    return {"center": centre, "size": [math.hypot(x2 - x1, y2 - y1), t, WALL_HEIGHT_M],
            "yaw_rad": math.atan2(y2 - y1, x2 - x1)}


def _cylinder(row: np.ndarray) -> dict:
    return {"center": [float(row[0]), float(row[1]), WALL_HEIGHT_M / 4],
            "radius": float(row[2]), "height": WALL_HEIGHT_M / 2}


def _box(m: TunnelMap, obstacle) -> dict:
    x, y = geometry.obstacle_centre(m, obstacle)
    w, d = obstacle.size_m
    return {"center": [x, y, WALL_HEIGHT_M / 4], "size": [w, d, WALL_HEIGHT_M / 2],
            "yaw_rad": math.radians(obstacle.yaw_deg)}


def _dock(dock: geometry.Dock) -> dict:
    return {"node": dock.node, "emitter": list(dock.emitter_xy),
            "docked_pose": list(dock.pose), "ir_axis": list(dock.axis_out)}
