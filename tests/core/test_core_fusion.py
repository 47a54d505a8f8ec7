"""Fusion: M_posterior = max(M_prior, M_virtual) on the kept-off cells, unknown cells preserved.

The expected posteriors are built here from ``rasterize`` (itself checked cell by cell against a
PNPOLY reference in test_core_raster.py); fusion computes its layers separately (crossing toggles
filled with the border's value), so these tests cross-check the two paths as well.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from virtual_borders import Border, KeepOffSide, apply_border, apply_borders, rasterize, virtual_mask
from virtual_borders.core.fusion import border_cells
from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.errors import BorderError

RES = 0.1


def grid_from_rows(rows: list[list[int]], res: float = RES, origin: Pose2D | None = None) -> OccupancyGrid:
    """Rows given top (highest y) first, as they would look in the map image."""
    return OccupancyGrid(np.array(rows[::-1], dtype=np.int8), res, origin or Pose2D())


def square(x0: float, y0: float, x1: float, y1: float) -> NDArray[np.float64]:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)


def random_prior(rng: np.random.Generator, w: int, h: int, origin: Pose2D) -> OccupancyGrid:
    data = rng.choice(np.array([-1, 0, 0, 0, 30, 65, 100], dtype=np.int8), size=(h, w))
    return OccupancyGrid(data, RES, origin)


def expected_posterior(prior: OccupancyGrid, borders: list[Border]) -> NDArray[np.int8]:
    out = prior.data.copy()
    for b in borders:
        inside = rasterize(b.polygon, prior)
        if not inside.any():
            continue  # a border with no cell centre on the map is ignored
        kept = inside if b.side is KeepOffSide.INSIDE else ~inside
        out[kept] = np.maximum(out[kept], np.int8(b.value))
    return out


# ---------------------------------------------------------------------------------------------
# Hand-worked cases.


def test_inside_border_raises_only_the_cells_inside() -> None:
    prior = OccupancyGrid.filled(6, 4, RES)
    border = Border(square(0.1, 0.1, 0.4, 0.3), seed=np.array([0.2, 0.2]))
    assert border.side is KeepOffSide.INSIDE
    post = apply_border(prior, border)
    want = np.zeros((4, 6), dtype=np.int8)
    want[1:3, 1:4] = 100
    np.testing.assert_array_equal(post.data, want)
    assert post.same_geometry(prior)


def test_outside_border_raises_every_cell_outside() -> None:
    prior = OccupancyGrid.filled(6, 4, RES)
    border = Border(square(0.1, 0.1, 0.4, 0.3), seed=np.array([0.55, 0.35]))
    assert border.side is KeepOffSide.OUTSIDE
    post = apply_border(prior, border)
    want = np.full((4, 6), 100, dtype=np.int8)
    want[1:3, 1:4] = 0
    np.testing.assert_array_equal(post.data, want)


def test_max_fusion_never_lowers_a_cell_and_keeps_unknown_outside() -> None:
    prior = grid_from_rows(
        [
            [-1, -1, 0, 100],
            [-1, 100, 0, 70],
            [0, 80, -1, 0],
            [-1, 0, 20, 100],
        ]
    )
    # Keep off cells with ix in 1..2 and iy in 1..2 (the centre block), value 50.
    border = Border(square(0.1, 0.1, 0.3, 0.3), seed=np.array([0.2, 0.2]), value=50)
    post = apply_border(prior, border)
    want = grid_from_rows(
        [
            [-1, -1, 0, 100],
            [-1, 100, 50, 70],  # occupied 100 stays 100; free 0 becomes 50
            [0, 80, 50, 0],  # 80 stays 80 (50 does not lower it); unknown inside becomes 50
            [-1, 0, 20, 100],
        ]
    )
    np.testing.assert_array_equal(post.data, want.data)


def test_unknown_cells_become_the_value_inside_and_stay_unknown_outside() -> None:
    prior = OccupancyGrid.filled(10, 10, RES, value=-1)
    post = apply_border(prior, Border(square(0.2, 0.2, 0.6, 0.5), seed=np.array([0.4, 0.4]), value=77))
    inside = rasterize(square(0.2, 0.2, 0.6, 0.5), prior)
    assert inside.sum() == 12
    assert np.all(post.data[inside] == 77)
    assert np.all(post.data[~inside] == -1)


def test_outside_border_raises_unknown_cells_outside_too() -> None:
    prior = OccupancyGrid.filled(5, 5, RES, value=-1)
    post = apply_border(prior, Border(square(0.1, 0.1, 0.4, 0.4), seed=np.array([0.0, 0.0])))
    inside = rasterize(square(0.1, 0.1, 0.4, 0.4), prior)
    assert np.all(post.data[~inside] == 100)
    assert np.all(post.data[inside] == -1)


def test_prior_is_never_modified() -> None:
    rng = np.random.default_rng(1)
    prior = random_prior(rng, 20, 15, Pose2D(0.3, -0.1, 0.4))
    before = prior.data.copy()
    assert not prior.data.flags.writeable
    borders = [
        Border.with_side(square(0.2, 0.2, 1.2, 0.9), KeepOffSide.INSIDE),
        Border.with_side(square(0.5, -0.5, 1.5, 0.6), KeepOffSide.OUTSIDE),
    ]
    post = apply_borders(prior, borders)
    virtual_mask(prior, borders)
    border_cells(prior, borders[0])
    np.testing.assert_array_equal(prior.data, before)
    assert not np.shares_memory(post.data, prior.data)
    assert not post.data.flags.writeable


@pytest.mark.parametrize("side", list(KeepOffSide))
@pytest.mark.parametrize(
    "polygon",
    [
        square(5.0, 5.0, 6.0, 6.0),  # far up-right
        square(-3.0, -3.0, -0.01, 2.0),  # left of the map
        square(0.26, 0.26, 0.29, 0.34),  # on the map, but no cell centre inside it
    ],
)
def test_border_with_no_cell_centre_on_the_map_changes_nothing(side: KeepOffSide, polygon: NDArray[np.float64]) -> None:
    rng = np.random.default_rng(2)
    prior = random_prior(rng, 8, 6, Pose2D())
    border = Border.with_side(polygon, side)
    assert border_cells(prior, border) == 0
    post = apply_border(prior, border)
    np.testing.assert_array_equal(post.data, prior.data)
    assert not virtual_mask(prior, [border]).any()


def test_border_cells_counts_centres_inside() -> None:
    prior = OccupancyGrid.filled(10, 10, RES)
    assert border_cells(prior, Border.with_side(square(0.0, 0.0, 0.3, 0.2), KeepOffSide.OUTSIDE)) == 6
    # Partly off the map: only the on-map centres count.
    assert border_cells(prior, Border.with_side(square(-1.0, -1.0, 0.2, 0.2), KeepOffSide.INSIDE)) == 4


def test_no_borders_give_an_equal_copy() -> None:
    prior = random_prior(np.random.default_rng(3), 7, 5, Pose2D(1.0, 2.0, 0.5))
    post = apply_borders(prior, [])
    assert post == prior
    assert not virtual_mask(prior, []).any()


def test_apply_borders_accepts_a_generator() -> None:
    prior = OccupancyGrid.filled(10, 10, RES)
    borders = [Border.with_side(square(0.0, 0.0, 0.3, 0.3), KeepOffSide.INSIDE)]
    post = apply_borders(prior, (b for b in borders))
    assert int(np.count_nonzero(post.data == 100)) == 9


def test_order_independence_of_overlapping_borders_with_different_values() -> None:
    rng = np.random.default_rng(4)
    prior = random_prior(rng, 25, 18, Pose2D(-0.2, 0.1, 0.3))
    borders = [
        Border.with_side(square(0.0, 0.0, 1.5, 1.0), KeepOffSide.INSIDE, value=40),
        Border.with_side(square(0.5, 0.3, 2.0, 1.6), KeepOffSide.INSIDE, value=90),
        Border.with_side(np.array([[0.2, 0.2], [2.2, 0.4], [1.0, 1.9]]), KeepOffSide.OUTSIDE, value=60),
    ]
    want = expected_posterior(prior, borders)
    for perm in itertools.permutations(borders):
        np.testing.assert_array_equal(apply_borders(prior, list(perm)).data, want)
    # One at a time gives the same as all at once.
    step = prior
    for b in borders:
        step = apply_border(step, b)
    np.testing.assert_array_equal(step.data, want)


# ---------------------------------------------------------------------------------------------
# Properties.


@st.composite
def borders_on(draw: st.DrawFn, w: int, h: int, origin: Pose2D) -> Border:
    grid = OccupancyGrid.filled(w, h, RES, origin=origin)
    n = draw(st.integers(3, 9))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    corners = grid.extent()
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    span = hi - lo
    poly = rng.uniform(lo - 0.2 * span, hi + 0.2 * span, size=(n, 2))
    value = draw(st.integers(1, 100))
    side = draw(st.sampled_from(list(KeepOffSide)))
    try:
        return Border.with_side(poly, side, value=value)
    except BorderError:  # a degenerate random polygon: fall back to a fixed triangle
        tri = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [lo[0], hi[1]]])
        return Border.with_side(tri, side, value=value)


@settings(max_examples=120, deadline=None)
@given(st.data())
def test_posterior_matches_the_rasterized_reference(data: st.DataObject) -> None:
    w = data.draw(st.integers(1, 30))
    h = data.draw(st.integers(1, 20))
    theta = data.draw(st.floats(-math.pi, math.pi, allow_nan=False))
    origin = Pose2D(0.3, -0.4, theta)
    prior = random_prior(np.random.default_rng(data.draw(st.integers(0, 2**32 - 1))), w, h, origin)
    borders = data.draw(st.lists(borders_on(w, h, origin), min_size=1, max_size=3))
    before = prior.data.copy()
    post = apply_borders(prior, borders)
    np.testing.assert_array_equal(post.data, expected_posterior(prior, borders))
    np.testing.assert_array_equal(prior.data, before)
    # Order independence.
    np.testing.assert_array_equal(apply_borders(prior, borders[::-1]).data, post.data)
    # Max-fusion: no cell goes down, unknown stays unknown wherever nothing was kept off.
    assert np.all(post.data >= prior.data)
    vm = virtual_mask(prior, borders)
    assert np.all(post.data[~vm] == prior.data[~vm])


@settings(max_examples=120, deadline=None)
@given(st.data())
def test_virtual_mask_is_exactly_the_cells_raised_on_a_free_prior(data: st.DataObject) -> None:
    w = data.draw(st.integers(1, 30))
    h = data.draw(st.integers(1, 20))
    origin = Pose2D(-0.5, 0.2, data.draw(st.floats(-math.pi, math.pi, allow_nan=False)))
    prior = OccupancyGrid.filled(w, h, RES, origin=origin)
    borders = data.draw(st.lists(borders_on(w, h, origin), min_size=0, max_size=3))
    vm = virtual_mask(prior, borders)
    assert vm.dtype == np.bool_
    assert vm.shape == prior.shape
    np.testing.assert_array_equal(vm, apply_borders(prior, borders).data > 0)
    # And it is the union of each border's own kept-off cells.
    union = np.zeros(prior.shape, dtype=bool)
    for b in borders:
        union |= virtual_mask(prior, [b])
    np.testing.assert_array_equal(vm, union)
