"""Where the robot stands relative to the cells a new line border keeps off, for backing off it.

A polygon's free side is geometry (inside or outside the polygon). A wall or a split keeps off
cells that are not one polygon: a band of cells along the line, or the region a fill from the
seed reached. Backing off those uses the cells themselves: in a window round the robot, the
distance from every free cell to the nearest kept-off cell and from every kept-off cell to the
nearest free one (one Euclidean distance transform each, computed once when the side is
decided). The way out is away from the nearest kept-off cell, or, from inside them, towards the
nearest free cell. Distances are between cell centres, less half a cell: conservative by up to
half a cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..core.grid import OccupancyGrid

# Half the side (m) of the window the field covers: far more than any back-off needs.
WINDOW_HALF_M = 1.5


@dataclass(frozen=True)
class KeptOffField:
    """The kept-off cells of one border in a window of ``grid``: ``kept`` (h, w), cell (0, 0)
    at grid cell ``corner`` (column, row); ``to_kept``/``to_free``: per cell, the distance in
    cells to the nearest kept-off/free cell and that cell's (row, column) in the window."""

    grid: OccupancyGrid
    corner: tuple[int, int]
    kept: NDArray[np.bool_]
    to_kept: NDArray[np.float64]
    kept_at: NDArray[np.int64]
    to_free: NDArray[np.float64]
    free_at: NDArray[np.int64]

    @classmethod
    def around(cls, grid: OccupancyGrid, kept_off: NDArray[np.bool_], x: float, y: float) -> KeptOffField:
        """The field of ``kept_off`` (the grid's shape) in a window centred on (x, y)."""
        from scipy import ndimage  # only for backing off a line

        half = math.ceil(WINDOW_HALF_M / grid.resolution)
        col, row = (int(v) for v in grid.cell_from_world(np.array([[x, y]]))[0])
        c0, r0 = max(0, col - half), max(0, row - half)
        c1, r1 = min(grid.width, col + half + 1), min(grid.height, row + half + 1)
        if c1 <= c0 or r1 <= r0:  # the robot is off the map: nothing near it is kept off
            c0, r0, c1, r1 = 0, 0, 1, 1
            kept = np.zeros((1, 1), dtype=bool)
        else:
            kept = np.ascontiguousarray(kept_off[r0:r1, c0:c1])
        if kept.any():
            to_kept, kept_at = ndimage.distance_transform_edt(~kept, return_indices=True)
        else:
            to_kept, kept_at = np.full(kept.shape, np.inf), np.zeros((2, *kept.shape), dtype=np.int64)
        if (~kept).any():
            to_free, free_at = ndimage.distance_transform_edt(kept, return_indices=True)
        else:
            to_free, free_at = np.full(kept.shape, np.inf), np.zeros((2, *kept.shape), dtype=np.int64)
        return cls(grid, (c0, r0), kept, to_kept, kept_at.astype(np.int64), to_free, free_at.astype(np.int64))

    def _cell(self, x: float, y: float) -> tuple[int, int] | None:
        col, row = (int(v) for v in self.grid.cell_from_world(np.array([[x, y]]))[0])
        r, c = row - self.corner[1], col - self.corner[0]
        if 0 <= r < self.kept.shape[0] and 0 <= c < self.kept.shape[1]:
            return r, c
        return None

    def clearance(self, x: float, y: float) -> float:
        """Distance (m) from (x, y) to the kept-off cells, negative inside them; outside the
        window, the window's half side (at least that)."""
        cell = self._cell(x, y)
        res = self.grid.resolution
        if cell is None:
            return WINDOW_HALF_M
        r, c = cell
        if self.kept[r, c]:
            return -float(self.to_free[r, c]) * res
        return min(WINDOW_HALF_M, float(self.to_kept[r, c]) * res - 0.5 * res)

    def way_out(self, x: float, y: float) -> float | None:
        """The direction (rad) away from the kept-off cells: from the nearest kept-off cell
        through (x, y), or from inside them towards the nearest free cell; None where there is
        no such cell in the window."""
        cell = self._cell(x, y)
        if cell is None:
            return None
        r, c = cell
        inside = bool(self.kept[r, c])
        dist, at = (self.to_free, self.free_at) if inside else (self.to_kept, self.kept_at)
        if not math.isfinite(float(dist[r, c])):
            return None
        rr, cc = int(at[0, r, c]), int(at[1, r, c])
        other = self.grid.world_from_cell(np.array([[cc + self.corner[0], rr + self.corner[1]]]))[0]
        if inside:
            dx, dy = float(other[0]) - x, float(other[1]) - y
        else:
            dx, dy = x - float(other[0]), y - float(other[1])
        if math.hypot(dx, dy) < 1e-9:
            return None
        return math.atan2(dy, dx)
