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

    @property
    def radius(self) -> float:
        return self._radius

    def collides(self, x: float, y: float) -> bool:
        """True when the disc centred at (x, y) (map frame, m) overlaps an occupied cell. Off the
        map counts as free: nothing is known to be there."""
        g = self._grid
        uv = g.grid_from_world(np.array([[x, y]]))[0]
        ix, iy = math.floor(uv[0]), math.floor(uv[1])
        if 0 <= ix < g.width and 0 <= iy < g.height:
            # The query lies within half a diagonal of its cell's centre, and the nearest
            # occupied square within half a diagonal of that cell's centre: a lower bound.
            far = float(self._dist[iy, ix]) - math.sqrt(2.0)
            if far * g.resolution > self._radius:
                return False
        r = self._reach
        x0, x1 = max(0, ix - r), min(g.width, ix + r + 1)
        y0, y1 = max(0, iy - r), min(g.height, iy + r + 1)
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
