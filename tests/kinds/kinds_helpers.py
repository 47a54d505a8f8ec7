"""Shared grids for the border-kind tests: the lab with a partition wall and a doorway."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from virtual_borders.core.grid import OCCUPIED, OCCUPIED_THRESHOLD, OccupancyGrid
from virtual_borders.sim.lab import build_lab

# The partition: x in [3.0, 3.1] m over the whole depth, with a doorway y in [1.2, 2.1] m.
PARTITION_X = (3.0, 3.1)
DOOR_Y = (1.2, 2.1)
LEFT_ROOM = (1.5, 1.5)
RIGHT_ROOM = (4.5, 1.5)


def lab_with_door() -> OccupancyGrid:
    """The built-in lab split into two rooms by a 10 cm partition with a 0.9 m doorway."""
    lab = build_lab().grid
    data = lab.data.copy()
    centres = lab.world_from_cell(np.argwhere(np.ones(lab.shape, dtype=bool))[:, ::-1])
    x = centres[:, 0].reshape(lab.shape)
    y = centres[:, 1].reshape(lab.shape)
    inside = (x > PARTITION_X[0]) & (x < PARTITION_X[1]) & (y > -0.01) & (y < 3.51)
    door = (y > DOOR_Y[0]) & (y < DOOR_Y[1])
    data[inside & ~door & (data >= 0)] = OCCUPIED
    return lab.with_data(data)


def free_component(grid: OccupancyGrid, point: tuple[float, float]) -> NDArray[np.bool_]:
    """The 4-connected component of free cells (known, below the occupied threshold) holding ``point``."""
    d = grid.data
    free = (d >= 0) & (d < OCCUPIED_THRESHOLD)
    labels, _ = ndimage.label(free)
    cx, cy = grid.cell_from_world(np.array([point]))[0]
    assert free[cy, cx], f"{point} is not on a free cell"
    return np.asarray(labels == labels[cy, cx])


def connected(grid: OccupancyGrid, a: tuple[float, float], b: tuple[float, float]) -> bool:
    """Whether a free 4-connected path joins ``a`` and ``b`` on ``grid``."""
    comp = free_component(grid, a)
    bx, by = grid.cell_from_world(np.array([b]))[0]
    return bool(comp[by, bx])
