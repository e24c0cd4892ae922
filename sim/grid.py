"""A uniform grid over wall segments: each cell lists the segments that touch it (CSR)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SegmentGrid:
    """Cells of `cell_m` from (x0_m, y0_m); cell (i, j) holds items[start[k]:start[k+1]]."""

    x0_m: float
    y0_m: float
    cell_m: float
    nx: int
    ny: int
    start: np.ndarray  # (nx * ny + 1,) int64, k = j * nx + i
    items: np.ndarray  # (total,) int32 segment indices

    def cell_of(self, x_m: float, y_m: float) -> tuple[int, int]:
        """The (i, j) cell holding a point (may lie outside the grid)."""
        return int((x_m - self.x0_m) // self.cell_m), int((y_m - self.y0_m) // self.cell_m)

    def segments_in(self, i: int, j: int) -> np.ndarray:
        """The segment indices listed in cell (i, j); empty outside the grid."""
        if not (0 <= i < self.nx and 0 <= j < self.ny):
            return self.items[:0]
        k = j * self.nx + i
        return self.items[self.start[k] : self.start[k + 1]]


def build_grid(segments: np.ndarray, cell_m: float = 2.0, margin_m: float = 1.0) -> SegmentGrid:
    """Indexes segments (rows x1, y1, x2, y2, ...) by every cell they pass through."""
    xs, ys = segments[:, [0, 2]], segments[:, [1, 3]]
    x0, y0 = float(xs.min()) - margin_m, float(ys.min()) - margin_m
    nx = int(np.ceil((float(xs.max()) + margin_m - x0) / cell_m))
    ny = int(np.ceil((float(ys.max()) + margin_m - y0) / cell_m))
    cells: list[np.ndarray] = []
    owners: list[np.ndarray] = []
    for index, row in enumerate(segments):
        touched = _cells_touched(row[:4], x0, y0, cell_m)
        cells.append(touched[:, 1] * nx + touched[:, 0])
        owners.append(np.full(len(touched), index, dtype=np.int32))
    cell_ids, items = np.concatenate(cells), np.concatenate(owners)
    order = np.argsort(cell_ids, kind="stable")
    counts = np.bincount(cell_ids, minlength=nx * ny)
    start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return SegmentGrid(x0, y0, cell_m, nx, ny, start, items[order].astype(np.int32))


def _cells_touched(seg: np.ndarray, x0: float, y0: float, cell_m: float) -> np.ndarray:
    """The (i, j) cells whose square the segment comes within a hair of."""
    x1, y1, x2, y2 = seg
    i_lo, i_hi = int((min(x1, x2) - x0) // cell_m) - 1, int((max(x1, x2) - x0) // cell_m) + 1
    j_lo, j_hi = int((min(y1, y2) - y0) // cell_m) - 1, int((max(y1, y2) - y0) // cell_m) + 1
    ii, jj = np.meshgrid(np.arange(i_lo, i_hi + 1), np.arange(j_lo, j_hi + 1), indexing="ij")
    ii, jj = ii.ravel(), jj.ravel()
    cx, cy = x0 + (ii + 0.5) * cell_m, y0 + (jj + 0.5) * cell_m
    dx, dy = x2 - x1, y2 - y1
    length2 = max(dx * dx + dy * dy, 1e-18)
    t = np.clip(((cx - x1) * dx + (cy - y1) * dy) / length2, 0.0, 1.0)
    distance = np.hypot(cx - (x1 + t * dx), cy - (y1 + t * dy))
    keep = distance <= cell_m * 0.7072 + 1e-6
    return np.stack([ii[keep], jj[keep]], axis=1)
