"""Exact rasterization: ``rasterize`` must agree with a plain per-cell PNPOLY on every cell.

The reference below is the literal even-odd PNPOLY loop over cell centres, written in the same
frame and with the same expression as core/raster.py documents (the grid's continuous cell frame,
columns as the ray direction), so that centres lying exactly on edges or vertices are decided by
the same rule and any disagreement is a real bug, not a tie broken differently.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from virtual_borders import rasterize
from virtual_borders.core.geometry import Pose2D, points_in_polygon
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.core.raster import rasterize_window

MAX_W, MAX_H = 30, 20


def reference_mask(polygon: NDArray[np.float64], grid: OccupancyGrid) -> NDArray[np.bool_]:
    """Per-cell PNPOLY in the cell frame: centre (uc, vc) is inside iff an odd number of edges
    (a = vertex i, b = vertex i - 1) have (au > uc) != (bu > uc) and
    vc < (bv - av) * (uc - au) / (bu - au) + av."""
    uv = [(float(u), float(v)) for u, v in grid.grid_from_world(polygon)]
    n = len(uv)
    mask = np.zeros(grid.shape, dtype=bool)
    for iy in range(grid.height):
        vc = iy + 0.5
        for ix in range(grid.width):
            uc = ix + 0.5
            inside = False
            j = n - 1
            for i in range(n):
                au, av = uv[i]
                bu, bv = uv[j]
                if ((au > uc) != (bu > uc)) and (vc < (bv - av) * (uc - au) / (bu - au) + av):
                    inside = not inside
                j = i
            mask[iy, ix] = inside
    return mask


# ---------------------------------------------------------------------------------------------
# Strategies. Polygons are drawn in cell coordinates (u, v) and moved to the map frame with the
# grid's own transform; on "exact" grids (yaw 0, dyadic resolution and origin) that transform is
# exact both ways, so lattice vertices really lie on cell centres and grid lines.


@st.composite
def exact_grids(draw: st.DrawFn) -> OccupancyGrid:
    w = draw(st.integers(1, MAX_W))
    h = draw(st.integers(1, MAX_H))
    res = draw(st.sampled_from([0.125, 0.25, 0.5, 1.0, 2.0]))
    ox = draw(st.integers(-40, 40)) * 0.25
    oy = draw(st.integers(-40, 40)) * 0.25
    return OccupancyGrid.filled(w, h, res, origin=Pose2D(ox, oy, 0.0))


@st.composite
def rotated_grids(draw: st.DrawFn) -> OccupancyGrid:
    w = draw(st.integers(1, MAX_W))
    h = draw(st.integers(1, MAX_H))
    res = draw(st.sampled_from([0.025, 0.05, 0.1, 0.3, 1.0]))
    ox = draw(st.floats(-5, 5, allow_nan=False))
    oy = draw(st.floats(-5, 5, allow_nan=False))
    theta = draw(st.floats(-math.pi, math.pi, allow_nan=False))
    return OccupancyGrid.filled(w, h, res, origin=Pose2D(ox, oy, theta))


def lattice_polygons(grid: OccupancyGrid) -> st.SearchStrategy[list[tuple[float, float]]]:
    """Vertices on half-cell multiples: on cell centres (k + 0.5), on grid lines (k), or both,
    in any order (so often self-crossing), reaching a few cells beyond the map."""
    us = st.integers(-6, 2 * grid.width + 6).map(lambda k: k / 2.0)
    vs = st.integers(-6, 2 * grid.height + 6).map(lambda k: k / 2.0)
    return st.lists(st.tuples(us, vs), min_size=3, max_size=10)


def rectilinear_polygons(grid: OccupancyGrid) -> st.SearchStrategy[list[tuple[float, float]]]:
    """Closed paths of axis-parallel edges along grid lines or through rows of centres."""
    us = st.integers(-6, 2 * grid.width + 6).map(lambda k: k / 2.0)
    vs = st.integers(-6, 2 * grid.height + 6).map(lambda k: k / 2.0)

    def build(xy: tuple[list[float], list[float]]) -> list[tuple[float, float]]:
        xs, ys = xy
        n = min(len(xs), len(ys))
        pts: list[tuple[float, float]] = []
        for k in range(n):
            pts.append((xs[k], ys[k]))
            pts.append((xs[(k + 1) % n], ys[k]))
        return pts

    return st.tuples(st.lists(us, min_size=2, max_size=6), st.lists(vs, min_size=2, max_size=6)).map(build)


def float_polygons(grid: OccupancyGrid) -> st.SearchStrategy[list[tuple[float, float]]]:
    """Arbitrary vertices (hypothesis favours round numbers, i.e. more ties), beyond the map too."""
    us = st.floats(-5.0, grid.width + 5.0, allow_nan=False)
    vs = st.floats(-5.0, grid.height + 5.0, allow_nan=False)
    return st.lists(st.tuples(us, vs), min_size=3, max_size=12)


def convex_hull(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Andrew's monotone chain, counter-clockwise, collinear points dropped."""
    pts = sorted(set(points))
    if len(pts) < 3:
        return pts

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def star_polygon(centre: tuple[float, float], radii: list[float], phase: float) -> list[tuple[float, float]]:
    """A simple, usually non-convex polygon: vertices at increasing angles, varying radii."""
    n = len(radii)
    return [
        (centre[0] + r * math.cos(phase + 2 * math.pi * k / n), centre[1] + r * math.sin(phase + 2 * math.pi * k / n))
        for k, r in enumerate(radii)
    ]


def to_world(grid: OccupancyGrid, uv: list[tuple[float, float]]) -> NDArray[np.float64]:
    return grid.world_from_grid(np.asarray(uv, dtype=np.float64).reshape(-1, 2))


def check_against_reference(polygon: NDArray[np.float64], grid: OccupancyGrid) -> None:
    before = polygon.copy()
    got = rasterize(polygon, grid)
    assert got.dtype == np.bool_
    assert got.shape == grid.shape
    np.testing.assert_array_equal(polygon, before)  # the input is not modified
    want = reference_mask(polygon, grid)
    if not np.array_equal(got, want):
        bad = np.argwhere(got != want)
        raise AssertionError(
            f"{len(bad)} cells differ, first (iy, ix) {bad[:5].tolist()}; "
            f"uv polygon {grid.grid_from_world(polygon).tolist()}"
        )


# ---------------------------------------------------------------------------------------------
# Property tests against the reference, every cell.


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_lattice_polygons_on_centres_and_grid_lines_match_reference(data: st.DataObject) -> None:
    grid = data.draw(exact_grids())
    uv = data.draw(lattice_polygons(grid))
    check_against_reference(to_world(grid, uv), grid)


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_rectilinear_polygons_along_grid_lines_match_reference(data: st.DataObject) -> None:
    grid = data.draw(exact_grids())
    uv = data.draw(rectilinear_polygons(grid))
    check_against_reference(to_world(grid, uv), grid)


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_arbitrary_self_crossing_polygons_match_reference(data: st.DataObject) -> None:
    grid = data.draw(st.one_of(exact_grids(), rotated_grids()))
    uv = data.draw(float_polygons(grid))
    check_against_reference(to_world(grid, uv), grid)


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_convex_polygons_match_reference(data: st.DataObject) -> None:
    grid = data.draw(st.one_of(exact_grids(), rotated_grids()))
    pts = data.draw(st.one_of(float_polygons(grid), lattice_polygons(grid)))
    hull = convex_hull(pts)
    if len(hull) < 3:
        hull = pts  # degenerate hull: still a polygon rasterize must handle
    check_against_reference(to_world(grid, hull), grid)


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_non_convex_star_polygons_match_reference(data: st.DataObject) -> None:
    grid = data.draw(st.one_of(exact_grids(), rotated_grids()))
    cu = data.draw(st.floats(-3.0, grid.width + 3.0, allow_nan=False))
    cv = data.draw(st.floats(-3.0, grid.height + 3.0, allow_nan=False))
    radii = data.draw(st.lists(st.floats(0.3, 15.0, allow_nan=False), min_size=3, max_size=14))
    phase = data.draw(st.floats(0.0, 2 * math.pi, allow_nan=False))
    check_against_reference(to_world(grid, star_polygon((cu, cv), radii, phase)), grid)


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_tiny_polygons_smaller_than_a_cell_match_reference(data: st.DataObject) -> None:
    grid = data.draw(st.one_of(exact_grids(), rotated_grids()))
    # Around a cell centre, a grid-line crossing or anywhere, with sub-cell offsets.
    cu = data.draw(st.integers(0, 2 * grid.width).map(lambda k: k / 2.0) | st.floats(0, grid.width))
    cv = data.draw(st.integers(0, 2 * grid.height).map(lambda k: k / 2.0) | st.floats(0, grid.height))
    offsets = data.draw(st.lists(st.tuples(st.floats(-0.45, 0.45), st.floats(-0.45, 0.45)), min_size=3, max_size=6))
    uv = [(cu + du, cv + dv) for du, dv in offsets]
    check_against_reference(to_world(grid, uv), grid)


@settings(max_examples=100, deadline=None)
@given(st.data())
def test_polygons_mostly_outside_the_map_match_reference(data: st.DataObject) -> None:
    grid = data.draw(st.one_of(exact_grids(), rotated_grids()))
    far = st.floats(-1e3, 1e3, allow_nan=False)
    near_u = st.floats(-2.0, grid.width + 2.0, allow_nan=False)
    near_v = st.floats(-2.0, grid.height + 2.0, allow_nan=False)
    uv = data.draw(st.lists(st.tuples(far | near_u, far | near_v), min_size=3, max_size=8))
    check_against_reference(to_world(grid, uv), grid)


# ---------------------------------------------------------------------------------------------
# The map frame: for generic polygons (no centre on an edge) the mask is exactly the set of cells
# whose centres points_in_polygon (the paper's Φ, in metres) puts inside.


@settings(max_examples=150, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(3, 15),
    w=st.integers(1, MAX_W),
    h=st.integers(1, MAX_H),
    theta=st.floats(-math.pi, math.pi, allow_nan=False),
)
def test_generic_polygons_match_points_in_polygon_in_the_map_frame(
    seed: int, n: int, w: int, h: int, theta: float
) -> None:
    rng = np.random.default_rng(seed)
    res = float(rng.uniform(0.02, 0.5))
    ox, oy = rng.uniform(-3, 3, 2)
    grid = OccupancyGrid.filled(w, h, res, origin=Pose2D(float(ox), float(oy), theta))
    corners = grid.extent()
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    span = hi - lo
    polygon = rng.uniform(lo - 0.3 * span, hi + 0.3 * span, size=(n, 2))
    ix, iy = np.meshgrid(np.arange(w), np.arange(h))
    centres = grid.world_from_cell(np.column_stack([ix.ravel(), iy.ravel()]))
    want = points_in_polygon(centres, polygon).reshape(h, w)
    np.testing.assert_array_equal(rasterize(polygon, grid), want)


# ---------------------------------------------------------------------------------------------
# Invariances and hand-worked cases.


@settings(max_examples=100, deadline=None)
@given(st.data())
def test_starting_vertex_does_not_matter(data: st.DataObject) -> None:
    # Rotating the vertex list keeps every edge (a, b) pair, so even ties must come out the same.
    grid = data.draw(exact_grids())
    uv = data.draw(st.one_of(lattice_polygons(grid), float_polygons(grid)))
    k = data.draw(st.integers(0, len(uv) - 1))
    poly = to_world(grid, uv)
    np.testing.assert_array_equal(rasterize(np.roll(poly, k, axis=0), grid), rasterize(poly, grid))


@settings(max_examples=100, deadline=None)
@given(st.data())
def test_whole_cell_shift_shifts_the_mask(data: st.DataObject) -> None:
    grid = OccupancyGrid.filled(40, 30, 0.25, origin=Pose2D(-1.0, 0.5, 0.0))
    uv = np.asarray(data.draw(lattice_polygons(OccupancyGrid.filled(20, 15, 1.0))), dtype=np.float64)
    du = data.draw(st.integers(0, 10))
    dv = data.draw(st.integers(0, 8))
    a = rasterize(grid.world_from_grid(uv), grid)
    b = rasterize(grid.world_from_grid(uv + np.array([du, dv])), grid)
    # The unshifted polygon reaches at most 3 cells below/left of the map, so compare the region
    # both masks see fully.
    np.testing.assert_array_equal(b[dv:, du:], a[: 30 - dv, : 40 - du])


def cells(mask: NDArray[np.bool_]) -> set[tuple[int, int]]:
    return {(int(ix), int(iy)) for iy, ix in np.argwhere(mask)}


def test_rectangle_on_grid_lines_covers_exactly_its_cells() -> None:
    grid = OccupancyGrid.filled(10, 8, 0.5, origin=Pose2D(1.0, -2.0, 0.0))
    uv = [(2.0, 1.0), (6.0, 1.0), (6.0, 4.0), (2.0, 4.0)]
    mask = rasterize(to_world(grid, uv), grid)
    assert cells(mask) == {(ix, iy) for ix in range(2, 6) for iy in range(1, 4)}


def test_rectangle_through_centres_is_half_open_left_bottom_in_right_top_out() -> None:
    grid = OccupancyGrid.filled(10, 8, 1.0)
    # Corners on the centres of cells (2, 1) and (6, 4).
    uv = [(2.5, 1.5), (6.5, 1.5), (6.5, 4.5), (2.5, 4.5)]
    mask = rasterize(to_world(grid, uv), grid)
    assert cells(mask) == {(ix, iy) for ix in range(2, 6) for iy in range(1, 4)}
    # Clockwise order decides the same cells.
    np.testing.assert_array_equal(rasterize(to_world(grid, uv[::-1]), grid), mask)


def test_cell_inside_iff_its_centre_is_inside() -> None:
    grid = OccupancyGrid.filled(6, 6, 1.0)
    # A triangle inside cell (2, 2) that misses its centre, then one that contains it.
    tri = [(2.0, 2.0), (3.0, 2.0), (2.0, 2.4)]
    assert not rasterize(to_world(grid, tri), grid).any()
    tri2 = [(2.2, 2.2), (2.9, 2.2), (2.2, 2.9)]
    assert cells(rasterize(to_world(grid, tri2), grid)) == {(2, 2)}


def test_self_crossing_bow_tie_is_even_odd() -> None:
    grid = OccupancyGrid.filled(12, 12, 1.0)
    # Two overlapping squares traced as one path: the overlap is crossed twice, so it is outside.
    outer = [(1, 1), (7, 1), (7, 7), (1, 7), (1, 1), (4, 4), (10, 4), (10, 10), (4, 10), (4, 4)]
    mask = rasterize(to_world(grid, [(float(u), float(v)) for u, v in outer]), grid)
    a = {(ix, iy) for ix in range(1, 7) for iy in range(1, 7)}
    b = {(ix, iy) for ix in range(4, 10) for iy in range(4, 10)}
    assert cells(mask) == a ^ b


def test_polygon_covering_the_whole_map_fills_it() -> None:
    grid = OccupancyGrid.filled(7, 5, 0.1, origin=Pose2D(3.0, 4.0, 0.7))
    big = to_world(grid, [(-100, -100), (100, -100), (100, 100), (-100, 100)])
    assert rasterize(big, grid).all()


@pytest.mark.parametrize(
    "uv",
    [
        [(-10, -10), (-5, -10), (-5, -5)],  # below-left
        [(40, 1), (50, 1), (45, 5)],  # right
        [(1, 21), (5, 21), (3, 30)],  # above
        [(-3, -3), (-1, -3), (-1, 25), (-3, 25)],  # a tall strip just left of the map
    ],
)
def test_polygon_wholly_outside_the_map_gives_an_empty_mask(uv: list[tuple[float, float]]) -> None:
    grid = OccupancyGrid.filled(30, 20, 0.05, origin=Pose2D(0.3, -0.2, 0.0))
    mask = rasterize(to_world(grid, uv), grid)
    assert mask.shape == (20, 30)
    assert not mask.any()


def test_rotated_origin_marks_the_cell_under_the_polygon() -> None:
    # Origin yawed by 90°: cell (ix, iy) covers world x in [-(iy+1), -iy] * res, y in [ix, ix+1] * res.
    grid = OccupancyGrid.filled(5, 4, 1.0, origin=Pose2D(0.0, 0.0, math.pi / 2))
    square = np.array([[-2.9, 1.1], [-2.1, 1.1], [-2.1, 1.9], [-2.9, 1.9]])  # around world (-2.5, 1.5)
    assert cells(rasterize(square, grid)) == {(1, 2)}


def test_fewer_than_three_distinct_vertices_rasterize_to_nothing() -> None:
    grid = OccupancyGrid.filled(5, 5, 1.0)
    assert not rasterize(np.array([[1.0, 1.0], [4.0, 4.0], [1.0, 1.0]]), grid).any()
    assert not rasterize(np.array([[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]]), grid).any()


@settings(max_examples=100, deadline=None)
@given(st.data())
def test_work_is_confined_to_the_bounding_box(data: st.DataObject) -> None:
    grid = data.draw(exact_grids())
    uv = data.draw(st.one_of(lattice_polygons(grid), float_polygons(grid)))
    poly = to_world(grid, uv)
    window, sub = rasterize_window(poly, grid)
    assert sub.shape == (max(window.row1 - window.row0, 0), max(window.col1 - window.col0, 0))
    full = rasterize(poly, grid)
    if not window.empty:
        np.testing.assert_array_equal(full[window.slices], sub)
        # Every cell of the window has its centre within the polygon's bounding box (along v up
        # to float rounding of the crossing heights, which decides centres a hair outside it).
        q = np.asarray(uv)
        assert window.col0 + 0.5 >= q[:, 0].min() and window.col1 - 0.5 <= q[:, 0].max()
        assert window.row0 + 0.5 >= q[:, 1].min() - 1e-9 and window.row1 - 0.5 <= q[:, 1].max() + 1e-9
    outside = full.copy()
    outside[window.slices] = False
    assert not outside.any()


def test_small_polygon_on_a_large_grid_uses_a_small_window() -> None:
    grid = OccupancyGrid.filled(4000, 4000, 0.025)
    poly = np.array([[50.0, 50.0], [50.1, 50.0], [50.05, 50.08]])
    _, sub = rasterize_window(poly, grid)
    assert sub.size <= 5 * 5
    mask = rasterize(poly, grid)
    assert int(mask.sum()) == int(sub.sum()) > 0


def test_repeated_vertex_of_a_degenerate_polygon_matches_reference() -> None:
    # Found by hypothesis: a "polygon" whose two opposite edges cross column 5.5 at heights that
    # float rounding puts on either side of the centre row; removing the repeated vertex first
    # made rasterize disagree with the per-point test in that one cell.
    grid = OccupancyGrid.filled(6, 1, 0.1, origin=Pose2D(1.0, 0.0, 0.0))
    uv = [(2.0, -3.0), (2.0, -3.0), (8.0, 3.0)]
    polygon = to_world(grid, uv)
    want = reference_mask(polygon, grid)
    assert want.any()  # the case is only meaningful while the reference finds that cell
    check_against_reference(polygon, grid)


def test_top_vertex_on_a_centre_rounded_inside_is_decided_like_the_reference() -> None:
    # Found by hypothesis: the crossing of the edge ending at the top vertex (0.5, 0.5), a cell
    # centre, is computed as 1.75 * x / x - 1.25, a hair above 0.5, so the reference counts the
    # centre inside; a bounding window open at the top excluded that row and missed it.
    grid = OccupancyGrid.filled(1, 1, 0.125)
    polygon = to_world(grid, [(3.34753026270449, -1.25), (0.0, 0.0), (0.5, 0.5)])
    assert reference_mask(polygon, grid).all()
    check_against_reference(polygon, grid)


def test_centre_a_hair_below_the_lowest_vertex_is_decided_like_the_reference() -> None:
    # Found by hypothesis: vertices at v = 3.5 + 4e-16 (0.3 m cells), so centre row 3 (v = 3.5)
    # lies below the bounding box, yet the rounded crossing height of one edge there is below
    # 3.5 and the reference counts cell (2, 3) inside. The window's rows now come from the
    # crossings, not from the vertices.
    grid = OccupancyGrid.filled(5, 4, 0.3)
    polygon = to_world(grid, [(0.0, 3.5), (2.5, 3.5), (7.5, 7.0)])
    assert reference_mask(polygon, grid)[3, 2]
    check_against_reference(polygon, grid)


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_many_vertex_polygons_match_reference(data: st.DataObject) -> None:
    # Hundreds of vertices, several per cell: wiggly stars, most edges shorter than a cell.
    grid = data.draw(st.one_of(exact_grids(), rotated_grids()))
    n = data.draw(st.integers(50, 600))
    seed = data.draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0, 2 * math.pi, n))
    r = rng.uniform(0.2, 1.0, n) * max(grid.width, grid.height) * 0.6
    c = (rng.uniform(0, grid.width), rng.uniform(0, grid.height))
    uv = [(c[0] + ri * math.cos(ti), c[1] + ri * math.sin(ti)) for ri, ti in zip(r, t)]
    check_against_reference(to_world(grid, uv), grid)


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_degenerate_polygons_match_reference(data: st.DataObject) -> None:
    # Repeated vertices, horizontal and vertical edges along rows and columns of centres, and
    # vertices exactly on centres, mixed.
    grid = data.draw(exact_grids())
    centre_u = st.integers(0, grid.width - 1).map(lambda k: k + 0.5)
    centre_v = st.integers(0, grid.height - 1).map(lambda k: k + 0.5)
    pts = data.draw(st.lists(st.tuples(centre_u, centre_v), min_size=2, max_size=8))
    uv: list[tuple[float, float]] = []
    for p in pts:
        uv.append(p)
        kind = data.draw(st.sampled_from(["repeat", "horizontal", "vertical", "none"]))
        if kind == "repeat":
            uv.append(p)
        elif kind == "horizontal":
            uv.append((data.draw(centre_u), p[1]))
        elif kind == "vertical":
            uv.append((p[0], data.draw(centre_v)))
    check_against_reference(to_world(grid, uv), grid)


@settings(max_examples=100, deadline=None)
@given(st.data())
def test_fill_polygon_window_equals_fill_window_of_the_toggles(data: st.DataObject) -> None:
    from virtual_borders.core.raster import crossing_toggles, fill_polygon_window, fill_window

    grid = data.draw(st.one_of(exact_grids(), rotated_grids()))
    uv = data.draw(st.one_of(lattice_polygons(grid), float_polygons(grid)))
    poly = to_world(grid, uv)
    off, on = np.int8(-1), np.int8(data.draw(st.integers(0, 100)))
    w1, a = fill_polygon_window(poly, grid, off, on)
    w2, t = crossing_toggles(poly, grid)
    b = fill_window(w2, t, off, on)
    assert w1 == w2 and a.dtype == b.dtype == np.int8
    np.testing.assert_array_equal(a, b)


def reference_mask_fast(polygon: NDArray[np.float64], grid: OccupancyGrid) -> NDArray[np.bool_]:
    """``reference_mask`` with the loop over cells done by numpy, one edge at a time: the same
    IEEE operations per cell (scalars of the edge, an array of centres), so the same decisions,
    fast enough for polygons of thousands of vertices."""
    uv = [(float(u), float(v)) for u, v in grid.grid_from_world(polygon)]
    vc, uc = np.meshgrid(np.arange(grid.height) + 0.5, np.arange(grid.width) + 0.5, indexing="ij")
    inside = np.zeros(grid.shape, dtype=bool)
    for i in range(len(uv)):
        au, av = uv[i]
        bu, bv = uv[i - 1]
        straddle = (au > uc) != (bu > uc)
        if straddle.any():
            with np.errstate(divide="ignore", invalid="ignore"):
                inside ^= straddle & (vc < (bv - av) * (uc - au) / (bu - au) + av)
    return inside


@settings(max_examples=40, deadline=None)
@given(st.data())
def test_dense_many_vertex_polygons_with_vertices_on_centres_match_reference(data: st.DataObject) -> None:
    # Thousands of vertices, many per cell, part of them snapped to cell centres and grid lines
    # (ties in every direction), with zero-length and axis-parallel edges among them; on grids
    # wide enough that rows span several 8-cell words of the painter.
    w, h = data.draw(st.integers(9, 70)), data.draw(st.integers(1, 50))
    grid = OccupancyGrid.filled(w, h, data.draw(st.sampled_from([0.125, 0.5, 1.0])))
    n = data.draw(st.integers(200, 3000))
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    t = np.sort(rng.uniform(0, 2 * math.pi, n))
    r = rng.uniform(0.3, 1.0, n) * max(w, h) * 0.55
    uv = np.column_stack([w / 2 + r * np.cos(t), h / 2 + r * np.sin(t)])
    snap = rng.random(n) < data.draw(st.floats(0.0, 1.0))
    uv[snap] = np.floor(uv[snap] * 2) / 2 + rng.choice([0.0, 0.5], (int(snap.sum()), 2))
    repeat = rng.random(n) < 0.05
    uv[1:][repeat[1:]] = uv[:-1][repeat[1:]]
    polygon = to_world(grid, [(float(u), float(v)) for u, v in uv])
    got = rasterize(polygon, grid)
    np.testing.assert_array_equal(got, reference_mask_fast(polygon, grid))
    window, sub = rasterize_window(polygon, grid)
    np.testing.assert_array_equal(got[window.slices], sub)


def test_fast_reference_agrees_with_the_literal_one() -> None:
    grid = OccupancyGrid.filled(12, 9, 0.5)
    rng = np.random.default_rng(3)
    for _ in range(20):
        uv = [(float(u), float(v)) for u, v in rng.integers(-2, 28, (7, 2)) / 2.0]
        polygon = to_world(grid, uv)
        np.testing.assert_array_equal(reference_mask_fast(polygon, grid), reference_mask(polygon, grid))


@settings(max_examples=300, deadline=None)
@given(
    size=st.integers(0, 80),
    data=st.data(),
    off=st.integers(0, 255),
    on=st.integers(0, 255),
)
def test_painter_writes_the_runs_and_fixes_cell_by_cell(size: int, data: st.DataObject, off: int, on: int) -> None:
    # Boundaries anywhere, several in one 8-cell word, on word edges, at the very end, repeated;
    # sizes that are not a multiple of 8.
    # Both painters (bytes for small windows, words for large ones), the fixes on top.
    from virtual_borders.core.raster import _paint, _runs_by_bytes, _runs_by_words

    # Sorted, repeats allowed (a run ending where the next begins, as a split's rows do).
    bounds = np.array(sorted(data.draw(st.lists(st.integers(0, size), max_size=40))), dtype=np.int64)
    fixes = np.array(data.draw(st.lists(st.integers(0, max(size - 1, 0)), max_size=5)) if size else [], dtype=np.int64)
    states = np.array(data.draw(st.lists(st.booleans(), min_size=len(fixes), max_size=len(fixes))), dtype=bool)
    runs = np.full(size, off, dtype=np.uint8)
    for k in range(size):
        if np.count_nonzero(bounds <= k) % 2:
            runs[k] = on
    for painter in (_runs_by_bytes, _runs_by_words):
        got = painter(bounds, size, np.uint8(off), np.uint8(on))
        assert got.shape == (size,) and got.dtype == np.uint8
        np.testing.assert_array_equal(got, runs)
    want = runs.copy()
    for cell, state in zip(fixes, states):
        want[cell] = on if state else off
    np.testing.assert_array_equal(_paint((bounds, fixes, states), size, np.uint8(off), np.uint8(on)), want)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_large_windows_painted_by_words_match_reference(seed: int) -> None:
    # Over a million cells, so the mask is painted eight cells per word; an odd width puts the
    # rows' ends anywhere within the words; the star reaches beyond the map.
    grid = OccupancyGrid.filled(1203, 901, 0.5)
    rng = np.random.default_rng(seed)
    n = 60
    t = np.sort(rng.uniform(0, 2 * math.pi, n))
    r = rng.uniform(0.3, 0.75, n) * 1100
    uv = [(601.5 + ri * math.cos(ti), 450.5 + ri * math.sin(ti)) for ri, ti in zip(r, t)]
    polygon = to_world(grid, uv)
    got = rasterize(polygon, grid)
    np.testing.assert_array_equal(got, reference_mask_fast(polygon, grid))
    window, sub = rasterize_window(polygon, grid)
    assert sub.size > 1 << 20
    np.testing.assert_array_equal(got[window.slices], sub)
