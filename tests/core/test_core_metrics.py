"""Accuracy figures: the paper's "Jaccard" (equal cells / all cells), IoU, border deviation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from virtual_borders import border_deviation, iou, jaccard
from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.core.metrics import BorderDeviation


def grid(rows: list[list[int]]) -> OccupancyGrid:
    return OccupancyGrid(np.array(rows, dtype=np.int8), 0.05)


def square(x0: float, y0: float, side: float) -> NDArray[np.float64]:
    return np.array([[x0, y0], [x0 + side, y0], [x0 + side, y0 + side], [x0, y0 + side]])


A = grid([[0, 0, 100, -1], [0, 100, 100, -1]])
B = grid([[0, 100, 100, 0], [0, 100, 70, -1]])


def test_jaccard_is_equal_cells_over_all_cells() -> None:
    # Equal: (0,0) (0,2) (1,0) (1,1) (1,3) -> 5 of 8; 100 vs 70 counts as different.
    assert jaccard(A, B) == pytest.approx(5 / 8)
    assert jaccard(B, A) == pytest.approx(5 / 8)
    assert jaccard(A, A) == 1.0


def test_jaccard_counts_agreeing_unknown_and_free_cells() -> None:
    unknown = OccupancyGrid.filled(4, 4, 0.05, value=-1)
    free = OccupancyGrid.filled(4, 4, 0.05, value=0)
    assert jaccard(unknown, unknown) == 1.0
    assert jaccard(unknown, free) == 0.0


def test_iou_over_occupied_cells() -> None:
    # Occupied (>= 65): A {(0,2), (1,1), (1,2)}; B {(0,1), (0,2), (1,1), (1,2)} (70 counts).
    assert iou(A, B) == pytest.approx(3 / 4)
    assert iou(B, A) == pytest.approx(3 / 4)
    # With a higher threshold the 70 cell drops out of B.
    assert iou(A, B, threshold=100) == pytest.approx(2 / 4)


def test_iou_excluding_the_prior_compares_only_what_borders_added() -> None:
    prior = grid([[0, 0, 100, 0], [0, 0, 0, 0]])
    # Without (0,2), occupied in the prior: A {(1,1), (1,2)}, B {(0,1), (1,1), (1,2)}.
    assert iou(A, B, exclude=prior) == pytest.approx(2 / 3)


def test_iou_of_grids_without_occupied_cells_is_one() -> None:
    free = OccupancyGrid.filled(3, 3, 0.05)
    assert iou(free, free) == 1.0
    # Everything occupied is excluded by the prior: nothing left to compare.
    assert iou(A, B, exclude=grid([[100] * 4] * 2)) == 1.0


def test_iou_of_disjoint_occupied_cells_is_zero() -> None:
    a = grid([[100, 0], [0, 0]])
    b = grid([[0, 0], [0, 100]])
    assert iou(a, b) == 0.0
    assert jaccard(a, b) == pytest.approx(2 / 4)


def test_metrics_refuse_grids_of_different_shape() -> None:
    small = OccupancyGrid.filled(3, 2, 0.05)
    with pytest.raises(ValueError, match="shape"):
        jaccard(A, small)
    with pytest.raises(ValueError, match="shape"):
        iou(A, small)
    with pytest.raises(ValueError, match="shape"):
        iou(A, A, exclude=small)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), w=st.integers(1, 20), h=st.integers(1, 20))
def test_jaccard_and_iou_against_a_cell_by_cell_count(seed: int, w: int, h: int) -> None:
    rng = np.random.default_rng(seed)
    values = np.array([-1, 0, 20, 64, 65, 100], dtype=np.int8)
    a = OccupancyGrid(rng.choice(values, size=(h, w)), 0.1, Pose2D())
    b = OccupancyGrid(rng.choice(values, size=(h, w)), 0.1, Pose2D())
    equal = inter = union = 0
    for iy in range(h):
        for ix in range(w):
            va, vb = int(a.data[iy, ix]), int(b.data[iy, ix])
            equal += va == vb
            inter += va >= 65 and vb >= 65
            union += va >= 65 or vb >= 65
    assert jaccard(a, b) == pytest.approx(equal / (w * h))
    assert iou(a, b) == pytest.approx(inter / union if union else 1.0)
    assert 0.0 <= jaccard(a, b) <= 1.0
    assert 0.0 <= iou(a, b) <= 1.0


def test_border_deviation_of_identical_polygons_is_zero() -> None:
    sq = square(0.0, 0.0, 1.0)
    d = border_deviation(sq, sq)
    assert isinstance(d, BorderDeviation)
    assert d.mean_m == pytest.approx(0.0, abs=1e-12)
    assert d.max_m == pytest.approx(0.0, abs=1e-12)
    # Same boundary, other starting vertex and direction.
    d2 = border_deviation(np.roll(sq, 2, axis=0)[::-1], sq)
    assert d2.max_m == pytest.approx(0.0, abs=1e-12)


def test_border_deviation_of_a_shifted_square() -> None:
    # Unit square vs the same square shifted 0.1 m along x. From the first boundary to the second:
    # the left edge is 0.1 away everywhere (integral 0.1); the right edge, inside the second
    # square, is min(0.1, y, 1 - y) away (integral 0.09); the bottom and top edges are 0.1 - x
    # away for x < 0.1, else 0 (integral 0.005 each). Total 0.2 over a perimeter of 4: mean 0.05,
    # the same the other way by symmetry. The maximum is 0.1.
    d = border_deviation(square(0.1, 0.0, 1.0), square(0.0, 0.0, 1.0))
    assert d.max_m == pytest.approx(0.1, abs=1e-9)
    assert d.mean_m == pytest.approx(0.05, abs=1e-3)


def test_border_deviation_of_concentric_squares() -> None:
    # Every point of the inner boundary is 0.2 from the outer one; the outer corners are
    # 0.2 * sqrt(2) from the inner corners (the Hausdorff distance).
    # Mean: inner -> outer is 0.2; outer -> inner is 0.2 except within 0.2 of a corner, where it is
    # sqrt(t² + a²) (a = 0.2, t the distance past the inner corner's line), 8 such stretches.
    d = border_deviation(square(0.2, 0.2, 1.6), square(0.0, 0.0, 2.0))
    assert d.max_m == pytest.approx(0.2 * math.sqrt(2), abs=1e-9)
    a = 0.2
    stretch = 0.5 * (a * math.hypot(a, a) + a * a * math.log((a + math.hypot(a, a)) / a))
    outer_mean = (4 * (2.0 - 2 * a) * 0.2 + 8 * stretch) / 8.0
    assert d.mean_m == pytest.approx(0.5 * (0.2 + outer_mean), abs=1e-3)


def test_border_deviation_is_symmetric() -> None:
    a = np.array([[0.0, 0.0], [3.0, 0.2], [2.5, 2.0], [0.3, 1.7]])
    b = np.array([[0.1, -0.1], [3.1, 0.1], [2.2, 2.1], [0.0, 1.5], [-0.2, 0.8]])
    ab, ba = border_deviation(a, b), border_deviation(b, a)
    assert ab.max_m == pytest.approx(ba.max_m, abs=1e-9)
    assert ab.mean_m == pytest.approx(ba.mean_m, abs=1e-4)
    assert 0.0 < ab.mean_m <= ab.max_m
