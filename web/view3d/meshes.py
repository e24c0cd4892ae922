"""Triangle meshes for the scene: wall boxes merged into one mesh, tunnel floors as strips."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

Mesh = tuple[np.ndarray, np.ndarray]  # vertices (N, 3) float32, faces (M, 3) uint32

# A unit cube's corners (x, y, z in -0.5..0.5) and its 12 outward-facing triangles.
_CORNERS = np.array(
    [[x, y, z] for z in (-0.5, 0.5) for y in (-0.5, 0.5) for x in (-0.5, 0.5)], dtype=np.float64
)
_CUBE_FACES = np.array(
    [[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
     [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]],
    dtype=np.uint32,
)


def box_mesh(center: Sequence[float], size: Sequence[float], yaw_rad: float) -> Mesh:
    """A box of `size` [m] centred on `center`, turned by `yaw_rad` about the vertical."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    corners = (_CORNERS * np.asarray(size, dtype=np.float64)) @ turn.T + np.asarray(center)
    return corners.astype(np.float32), _CUBE_FACES.copy()


def wall_boxes_mesh(walls: Iterable[dict]) -> Mesh:
    """The walls of the simulator's geometry export (`center`, `size`, `yaw_rad`) as one mesh."""
    return merge(box_mesh(w["center"], w["size"], w["yaw_rad"]) for w in walls)


def strip_mesh(points: Sequence[Sequence[float]], width_m: float, z_m: float) -> Mesh:
    """A flat strip `width_m` wide along a polyline, at height `z_m`: a tunnel's floor."""
    pieces = []
    for (x1, y1), (x2, y2) in zip(points, points[1:], strict=False):
        length = math.hypot(x2 - x1, y2 - y1)
        centre = ((x1 + x2) / 2, (y1 + y2) / 2, z_m)
        size = (length + width_m, width_m, 0.02)  # each piece overlaps the next at the bend
        pieces.append(box_mesh(centre, size, math.atan2(y2 - y1, x2 - x1)))
    return merge(pieces)


def merge(meshes: Iterable[Mesh]) -> Mesh:
    """Several meshes as one (faces renumbered)."""
    vertices, faces, offset = [], [], 0
    for v, f in meshes:
        vertices.append(v)
        faces.append(f + offset)
        offset += len(v)
    if not vertices:
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint32)
    return np.concatenate(vertices), np.concatenate(faces).astype(np.uint32)
