"""The built-in lab: the paper's 6.1 m x 3.5 m room at 2.5 cm per cell, made by deterministic code.

Map frame: the room's inner floor spans x in [0, 6.1] m and y in [0, 3.5] m. Walls are 10 cm thick
around it; beyond them lies one 10 cm band of unknown cells, as a SLAM map shows outside a room.
Furniture stands against the walls only, so that borders of 4..13 m perimeter (the paper's
evaluation) fit on the free floor in the middle. The carpet is not an obstacle: the robot may
drive over it; it is only drawn (in the floor texture and in pictures) and it is what the demo's
border goes around.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.geometry import FloatArray, Pose2D
from ..core.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid

LAB_WIDTH_M = 6.1
LAB_DEPTH_M = 3.5
LAB_RESOLUTION_M = 0.025
WALL_M = 0.1
UNKNOWN_MARGIN_M = 0.1


@dataclass(frozen=True)
class Furniture:
    """An axis-aligned piece of furniture, its footprint [x0, x1] x [y0, y1] in metres."""

    name: str
    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def polygon(self) -> FloatArray:
        """Footprint corners (4, 2), counter-clockwise."""
        return np.array([[self.x0, self.y0], [self.x1, self.y0], [self.x1, self.y1], [self.x0, self.y1]])


# Footprints against the walls; the middle 4.3 m x 2.3 m (x 0.9..5.2, y 0.6..2.9) stays free.
LAB_FURNITURE = (
    Furniture("desk", 0.6, 2.9, 2.2, 3.5),
    Furniture("shelf", 0.0, 0.5, 0.4, 1.7),
    Furniture("cabinet", 5.4, 0.0, 6.1, 0.5),
    Furniture("sofa", 4.3, 3.0, 6.1, 3.5),
    Furniture("bin", 0.0, 0.0, 0.3, 0.3),
)

# The demo's carpet: 1.6 m x 1.0 m, right of the room's centre.
LAB_CARPET = np.array([[2.7, 1.2], [4.3, 1.2], [4.3, 2.2], [2.7, 2.2]])


@dataclass(frozen=True, eq=False)
class Lab:
    """The built-in lab world: the prior ``grid``, the ``carpet`` polygon (4, 2) and the
    ``interior`` floor rectangle (4, 2) (both metres, map frame), and the ``furniture``."""

    grid: OccupancyGrid
    carpet: FloatArray
    interior: FloatArray
    furniture: tuple[Furniture, ...]

    @property
    def name(self) -> str:
        return "lab"


def build_lab() -> Lab:
    """The lab's prior map (260 x 156 cells; walls and furniture 100, floor 0, outside -1)."""
    res = LAB_RESOLUTION_M
    pad = round((WALL_M + UNKNOWN_MARGIN_M) / res)
    wall = round(WALL_M / res)
    nx = round(LAB_WIDTH_M / res)
    ny = round(LAB_DEPTH_M / res)
    data = np.full((ny + 2 * pad, nx + 2 * pad), UNKNOWN, dtype=np.int8)
    outer = pad - wall
    data[outer : outer + ny + 2 * wall, outer : outer + nx + 2 * wall] = OCCUPIED
    data[pad : pad + ny, pad : pad + nx] = FREE
    for f in LAB_FURNITURE:
        ix0, ix1 = pad + round(f.x0 / res), pad + round(f.x1 / res)
        iy0, iy1 = pad + round(f.y0 / res), pad + round(f.y1 / res)
        data[iy0:iy1, ix0:ix1] = OCCUPIED
    origin = Pose2D(-pad * res, -pad * res, 0.0)
    interior = np.array([[0.0, 0.0], [LAB_WIDTH_M, 0.0], [LAB_WIDTH_M, LAB_DEPTH_M], [0.0, LAB_DEPTH_M]])
    return Lab(OccupancyGrid(data, res, origin), LAB_CARPET.copy(), interior, LAB_FURNITURE)
