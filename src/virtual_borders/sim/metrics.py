"""Scores of a simulated teaching that show failure: the border's own region IoU and the cause
of a failed trial.

Region IoU (the IoU of the border's own region, over the cells free in the prior):

* T: the cells free in the prior inside the true polygon;
* L: for a keep-off area, the cells free in the prior that the posterior made occupied; for a
  working area, the cells free in the prior that are still free in the posterior (inside the
  learned border);
* region IoU = |T ∩ L| / |T ∪ L|.

Unlike the whole-map Jaccard, an unchanged map scores 0 for a keep-off area and |T| / |free|
for a working area, so a failure shows. A failed trial is scored with the unchanged map (L from
the prior) and counts in every mean and min.
"""

from __future__ import annotations

from enum import Enum

import numpy as np
from numpy.typing import NDArray

from ..core.border import KeepOffSide
from ..core.grid import OccupancyGrid
from ..core.metrics import OCCUPIED_THRESHOLD


class TrialCause(Enum):
    """How a trial ended. Only DONE is a success: the teaching ended done with the learned side
    equal to the true one; everything else is a failure, reported by its cause."""

    DONE = "done"
    WRONG_SIDE = "wrong_side"
    SESSION_FAILED = "session_failed"
    CANCELLED = "cancelled"
    COLLISION = "collision"
    TIME_LIMIT = "time_limit"
    ERROR = "error"

    @property
    def failed(self) -> bool:
        return self is not TrialCause.DONE


def _free(grid: OccupancyGrid) -> NDArray[np.bool_]:
    d = np.asarray(grid.data)
    return np.asarray((d >= 0) & (d < OCCUPIED_THRESHOLD), dtype=bool)


def region_cells(prior: OccupancyGrid, grid: OccupancyGrid, keep_off: KeepOffSide) -> NDArray[np.bool_]:
    """The border's region in ``grid`` (a posterior or the ground truth), over the prior's free
    cells: newly occupied cells for a keep-off area (INSIDE), still-free cells for a working
    area (OUTSIDE)."""
    free = _free(prior)
    if keep_off is KeepOffSide.INSIDE:
        return free & (np.asarray(grid.data) >= OCCUPIED_THRESHOLD)
    return free & _free(grid)


def region_iou(
    prior: OccupancyGrid, posterior: OccupancyGrid, truth: OccupancyGrid, keep_off: KeepOffSide
) -> float:
    """|T ∩ L| / |T ∪ L| (see the module docstring); 1.0 when both are empty."""
    t = region_cells(prior, truth, keep_off)
    learned = region_cells(prior, posterior, keep_off)
    union = int(np.count_nonzero(t | learned))
    if union == 0:
        return 1.0
    return int(np.count_nonzero(t & learned)) / union
