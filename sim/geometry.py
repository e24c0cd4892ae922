"""Walls, docks and obstacle outlines generated from a tunnel map, as 2-D segments.

Each wall is the inner face of a 0.1 m thick wall, stored as a segment (x1, y1, x2, y2) with
the unit normal that points from free space into the wall, so a 3-D view can extrude it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.map_model import SIDE_VECTORS, SIDES, Obstacle, TunnelMap

WALL_THICKNESS_M = 0.1
DOCK_INSET_M = 0.5  # the docked robot's centre, measured from the dead end's end wall

Point = tuple[float, float]


@dataclass(frozen=True)
class Dock:
    """A destination's dock: the IR emitter on the end wall and the docked robot pose."""

    node: str
    emitter_xy: Point  # [m] centre of the dead end's end wall, where the IR beam starts
    axis_out: Point  # unit vector of the IR beam, from the end wall into the dead end
    pose: tuple[float, float, float]  # [m, m, rad] docked robot, facing the end wall


def _perp(v: Point) -> Point:
    return (-v[1], v[0])


def _add(p: Point, v: Point, k: float = 1.0) -> Point:
    return (p[0] + v[0] * k, p[1] + v[1] * k)


def node_half_sizes_m(m: TunnelMap) -> dict[str, float]:
    """Half the side of each node's open square: half its widest tunnel (or the map's width)."""
    half = {node.name: m.tunnel_width_m / 2.0 for node in m.nodes}
    for tunnel in m.tunnels:
        for name in (tunnel.a, tunnel.b):
            half[name] = max(half[name], m.width_of(tunnel) / 2.0)
    return half


def node_walls(m: TunnelMap, half: dict[str, float]) -> list[tuple[Point, Point, Point]]:
    """The walls round each node's square: whole faces where no tunnel leaves, else jambs."""
    walls = []
    for node in m.nodes:
        h = half[node.name]
        for side in SIDES:
            d = SIDE_VECTORS[side]
            centre, p = _add(node.position, d, h), _perp(d)
            tunnel = m.tunnel_on(node.name, side)
            opening = 0.0 if tunnel is None else m.width_of(tunnel) / 2.0
            pieces = [(-h, -opening), (opening, h)] if opening else [(-h, h)]
            for lo, hi in pieces:
                if hi - lo > 1e-9:
                    walls.append((_add(centre, p, lo), _add(centre, p, hi), d))
    return walls


def tunnel_walls(m: TunnelMap, half: dict[str, float]) -> list[tuple[Point, Point, Point]]:
    """The two side walls of every tunnel, mitred at its bends."""
    walls = []
    for tunnel in m.tunnels:
        da, db = SIDE_VECTORS[tunnel.side_a], SIDE_VECTORS[tunnel.side_b]
        start = _add(m.node(tunnel.a).position, da, half[tunnel.a])
        end = _add(m.node(tunnel.b).position, db, half[tunnel.b])
        centre = [start, *tunnel.via, end]
        ht = m.width_of(tunnel) / 2.0
        for sign in (1.0, -1.0):
            line = _offset(centre, ht * sign)
            line[0] = _add(start, _perp(da), ht * sign)
            line[-1] = _add(end, _perp((-db[0], -db[1])), ht * sign)
            for p, q in zip(line, line[1:], strict=False):
                normal = _unit(_perp(_sub(q, p)))
                walls.append((p, q, (normal[0] * sign, normal[1] * sign)))
    return walls


def _sub(p: Point, q: Point) -> Point:
    return (p[0] - q[0], p[1] - q[1])


def _unit(v: Point) -> Point:
    n = math.hypot(*v)
    return (v[0] / n, v[1] / n)


def _offset(points: list[Point], distance_m: float) -> list[Point]:
    """The polyline offset to its left by `distance_m`, with mitred joins."""
    normals = [_unit(_perp(_sub(q, p))) for p, q in zip(points, points[1:], strict=False)]
    out = [_add(points[0], normals[0], distance_m)]
    for point, n1, n2 in zip(points[1:-1], normals, normals[1:], strict=False):
        k = distance_m / (1.0 + n1[0] * n2[0] + n1[1] * n2[1])
        out.append(_add(point, (n1[0] + n2[0], n1[1] + n2[1]), k))
    out.append(_add(points[-1], normals[-1], distance_m))
    return out


def docks(m: TunnelMap, half: dict[str, float]) -> list[Dock]:
    """A dock at the end wall of every destination's dead end."""
    found = []
    for node in m.nodes:
        if node.kind != "destination":
            continue
        tunnel = m.tunnels_at(node.name)[0]
        d = SIDE_VECTORS[tunnel.side_at(node.name)]
        emitter = _add(node.position, d, -half[node.name])
        docked = _add(emitter, d, DOCK_INSET_M)
        heading = math.atan2(-d[1], -d[0])
        found.append(Dock(node.name, emitter, d, (docked[0], docked[1], heading)))
    return found


def obstacle_centre(m: TunnelMap, obstacle: Obstacle) -> Point:
    """The obstacle's centre in map coordinates."""
    return _add(m.node(obstacle.near).position, (obstacle.dx_m, obstacle.dy_m))


def box_corners(m: TunnelMap, obstacle: Obstacle) -> list[Point]:
    """The four corners of a box obstacle, counter-clockwise."""
    cx, cy = obstacle_centre(m, obstacle)
    w, d = obstacle.size_m
    c, s = math.cos(math.radians(obstacle.yaw_deg)), math.sin(math.radians(obstacle.yaw_deg))
    local = [(-w / 2, -d / 2), (w / 2, -d / 2), (w / 2, d / 2), (-w / 2, d / 2)]
    return [(cx + c * u - s * v, cy + s * u + c * v) for u, v in local]


def box_walls(m: TunnelMap) -> list[tuple[Point, Point, Point]]:
    """The outline of every box obstacle as segments (normals pointing into the box)."""
    walls = []
    for obstacle in m.obstacles:
        if obstacle.shape != "box":
            continue
        corners = box_corners(m, obstacle)
        for p, q in zip(corners, corners[1:] + corners[:1], strict=False):
            inward = _unit(_perp(_sub(q, p)))
            walls.append((p, q, inward))
    return walls


def segments_array(walls: list[tuple[Point, Point, Point]]) -> np.ndarray:
    """Walls as an (N, 6) array: x1, y1, x2, y2, normal x, normal y."""
    rows = [(p[0], p[1], q[0], q[1], n[0], n[1]) for p, q, n in walls]
    return np.asarray(rows, dtype=np.float64).reshape(-1, 6)
