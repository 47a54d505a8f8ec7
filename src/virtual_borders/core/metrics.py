"""Accuracy figures: the paper's "Jaccard index", a stricter IoU, and the border's deviation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .geometry import as_points, point_segment_distances, resample_polyline
from .grid import OCCUPIED_THRESHOLD, OccupancyGrid


def _check_same(a: OccupancyGrid, b: OccupancyGrid) -> None:
    if not a.same_geometry(b):
        raise ValueError(
            "grids must have the same shape, resolution and origin, got "
            f"{a.shape} @ {a.resolution} {a.origin} and {b.shape} @ {b.resolution} {b.origin}"
        )
    if a.data.size == 0:
        raise ValueError("grids must have at least one cell")


def jaccard(a: OccupancyGrid, b: OccupancyGrid) -> float:
    """The figure the paper calls the Jaccard index: equal cells / all cells, in [0, 1].

    It counts agreeing free and unknown cells too, so it stays high even for a poor border on a
    large map; ``iou`` is the stricter figure."""
    _check_same(a, b)
    return float(np.count_nonzero(a.data == b.data)) / float(a.data.size)


def iou(
    a: OccupancyGrid,
    b: OccupancyGrid,
    *,
    threshold: int = OCCUPIED_THRESHOLD,
    exclude: OccupancyGrid | None = None,
) -> float:
    """Intersection over union of the occupied cells (value >= ``threshold``) of two grids.

    With ``exclude`` (usually the prior) cells occupied there are left out, so only what the borders
    added is compared. Two grids with no occupied cells at all give 1.0."""
    _check_same(a, b)
    oa = a.data >= threshold
    ob = b.data >= threshold
    if exclude is not None:
        _check_same(a, exclude)
        keep = exclude.data < threshold
        oa &= keep
        ob &= keep
    union = int(np.count_nonzero(oa | ob))
    if union == 0:
        return 1.0
    return float(np.count_nonzero(oa & ob)) / float(union)


@dataclass(frozen=True)
class BorderDeviation:
    """Distances in metres between two closed borders' boundaries: the mean over both boundaries
    (each sampled densely, the two directions averaged) and the maximum (the Hausdorff distance)."""

    mean_m: float
    max_m: float


def border_deviation(
    learned: ArrayLike, true: ArrayLike, spacing: float = 0.005, closed: bool = True
) -> BorderDeviation:
    """Deviation between a learned and a true polygon (N, 2) / (M, 2), metres, sampled every
    ``spacing`` metres along each boundary; ``closed`` False: between two open lines."""
    a = as_points(learned)
    b = as_points(true)
    sa = resample_polyline(a, spacing, closed=closed)
    sb = resample_polyline(b, spacing, closed=closed)
    d_ab = point_segment_distances(sa, b, closed=closed)
    d_ba = point_segment_distances(sb, a, closed=closed)
    mean = 0.5 * (float(d_ab.mean()) + float(d_ba.mean()))
    return BorderDeviation(mean_m=mean, max_m=float(max(d_ab.max(), d_ba.max())))
