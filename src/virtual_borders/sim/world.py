"""The simulated world: a prior occupancy grid the robot can collide with, and what is drawn on
its floor (the carpet of the built-in lab)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..core.geometry import FloatArray
from ..core.grid import OCCUPIED_THRESHOLD, OccupancyGrid
from .lab import build_lab

# Cells at or above this are obstacles (nav2's default occupied threshold, 0.65).
OBSTACLE_THRESHOLD = OCCUPIED_THRESHOLD


@dataclass(frozen=True, eq=False)
class World:
    """A prior map and decorations. ``carpet`` (N, 2) metres in the map frame, or None."""

    prior: OccupancyGrid
    name: str
    carpet: FloatArray | None = None
    source: Path | None = None


def lab_world() -> World:
    lab = build_lab()
    return World(prior=lab.grid, name="lab", carpet=lab.carpet)


def map_world(path: Path) -> World:
    """A world from a map_server YAML (raises MapFileError on a bad file)."""
    from ..io.mapfile import load_map

    return World(prior=load_map(path), name=path.stem, source=path)


class PointCells:
    """``OccupancyGrid.grid_from_world`` for one point at a time, on Python floats.

    The simulator asks about single points every physics tick and several times per frame;
    numpy's per-call overhead dwarfs the arithmetic there. These are the same IEEE double
    operations in the same order as the grid's, so the cell coordinates are the same bits."""

    def __init__(self, grid: OccupancyGrid) -> None:
        o = grid.origin
        self.width, self.height = grid.width, grid.height
        self._ox, self._oy = float(o.x), float(o.y)
        self._c, self._s = math.cos(o.theta), math.sin(o.theta)
        self._res = float(grid.resolution)

    def uv(self, x: float, y: float) -> tuple[float, float]:
        """Continuous cell coordinates (u along columns, v along rows) of the map point (x, y)."""
        dx, dy = float(x) - self._ox, float(y) - self._oy
        return (self._c * dx + self._s * dy) / self._res, (-self._s * dx + self._c * dy) / self._res


class FreeCells:
    """Whether a map point lies on a free cell (value 0; off the map is not free): what
    ``grid.values_at(p, outside=100) == 0`` says, one point (2,) at a time (``PointCells``)."""

    def __init__(self, grid: OccupancyGrid) -> None:
        self._cells = PointCells(grid)
        # One byte per cell, row-major: indexing bytes is cheaper than indexing numpy.
        self._free = np.ascontiguousarray(np.asarray(grid.data) == 0).tobytes()

    def __call__(self, p: FloatArray) -> bool:
        q = np.asarray(p, dtype=np.float64).reshape(2)
        u, v = self._cells.uv(float(q[0]), float(q[1]))
        if not (math.isfinite(u) and math.isfinite(v)):
            return False  # values_at puts a NaN's cell off the map
        ix, iy = math.floor(u), math.floor(v)
        w, h = self._cells.width, self._cells.height
        return 0 <= ix < w and 0 <= iy < h and self._free[iy * w + ix] != 0


class CollisionChecker:
    """Whether a robot disc of ``radius`` metres overlaps an occupied cell (value >= 65).

    Overlap is exact for square cells: the disc meets a cell iff the distance from its centre to
    the cell's square is below the radius. A distance transform computed once rejects most
    queries without looking at any cell.
    """

    def __init__(self, grid: OccupancyGrid, radius: float) -> None:
        import cv2

        self._grid = grid
        self._radius = float(radius)
        self._occupied: NDArray[np.bool_] = np.asarray(grid.data >= OBSTACLE_THRESHOLD)
        free = np.where(self._occupied, 0, 255).astype(np.uint8)
        # Distance (cells) from each cell centre to the nearest occupied cell centre.
        self._dist = cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        self._reach = math.ceil(self._radius / grid.resolution) + 1
        self._cells = PointCells(grid)

    @property
    def radius(self) -> float:
        return self._radius

    def collides(self, x: float, y: float) -> bool:
        """True when the disc centred at (x, y) (map frame, m) overlaps an occupied cell. Off the
        map counts as free: nothing is known to be there."""
        g = self._grid
        uv = self._cells.uv(x, y)  # every physics tick: no numpy for one point
        ix, iy = math.floor(uv[0]), math.floor(uv[1])
        w, h = self._cells.width, self._cells.height
        if 0 <= ix < w and 0 <= iy < h:
            # The query lies within half a diagonal of its cell's centre, and the nearest
            # occupied square within half a diagonal of that cell's centre: a lower bound.
            far = float(self._dist[iy, ix]) - math.sqrt(2.0)
            if far * g.resolution > self._radius:
                return False
        r = self._reach
        x0, x1 = max(0, ix - r), min(w, ix + r + 1)
        y0, y1 = max(0, iy - r), min(h, iy + r + 1)
        if x0 >= x1 or y0 >= y1:
            return False
        block = self._occupied[y0:y1, x0:x1]
        if not block.any():
            return False
        rows, cols = np.nonzero(block)
        # Distance from (u, v) to each occupied square [c, c+1) x [r, r+1), in cells.
        cu = cols + x0
        cv = rows + y0
        du = np.maximum(np.maximum(cu - uv[0], uv[0] - (cu + 1)), 0.0)
        dv = np.maximum(np.maximum(cv - uv[1], uv[1] - (cv + 1)), 0.0)
        d = np.hypot(du, dv) * g.resolution
        return bool(np.any(d < self._radius))

    def clearance_ok(self, points: FloatArray) -> bool:
        """True when no disc centred at any of ``points`` (N, 2) collides."""
        return not any(self.collides(float(p[0]), float(p[1])) for p in points)
