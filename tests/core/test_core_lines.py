"""Line kernels: wall cells against a per-cell reference, the supercover, end extension, splits
(synthetic diagonal lines and real maps)."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray
from scipy import ndimage

from virtual_borders.core.geometry import Pose2D, point_segment_distances
from virtual_borders.core.grid import OCCUPIED, OccupancyGrid
from virtual_borders.core.lines import (
    Extension,
    component_of,
    extend_ends,
    line_cells,
    passable_cells,
    split_region,
    wall_cells,
)
from virtual_borders.errors import BorderError
from virtual_borders.io.mapfile import load_map

MAPS = Path(__file__).resolve().parents[1] / "data" / "maps"


def reference_wall(grid: OccupancyGrid, polyline: NDArray[np.float64], width: float) -> NDArray[np.bool_]:
    """Per cell, per segment, the rule of wall_cells's docstring in plain Python floats."""
    uv = [(float(u), float(v)) for u, v in grid.grid_from_world(polyline)]
    r = width / 2.0 / grid.resolution
    mask = np.zeros(grid.shape, dtype=bool)
    for iy in range(grid.height):
        for ix in range(grid.width):
            pu, pv = ix + 0.5, iy + 0.5
            for (au, av), (bu, bv) in itertools.pairwise(uv):
                du, dv = bu - au, bv - av
                dd = du * du + dv * dv
                t = min(max(((pu - au) * du + (pv - av) * dv) / dd, 0.0), 1.0) if dd > 0 else 0.0
                eu, ev = au + t * du - pu, av + t * dv - pv
                if eu * eu + ev * ev <= r * r:
                    mask[iy, ix] = True
                    break
    return mask


def reference_supercover(grid: OccupancyGrid, polyline: NDArray[np.float64], pad: float = 0.0) -> NDArray[np.bool_]:
    """Cells whose closed square, grown by ``pad`` cells, meets a segment (Liang-Barsky in Python)."""
    uv = [(float(u), float(v)) for u, v in grid.grid_from_world(polyline)]
    mask = np.zeros(grid.shape, dtype=bool)
    for (au, av), (bu, bv) in itertools.pairwise(uv):
        for iy in range(grid.height):
            for ix in range(grid.width):
                t0, t1 = 0.0, 1.0
                ok = True
                for p, q in (
                    (-(bu - au), au - ix + pad),
                    (bu - au, ix + 1 + pad - au),
                    (-(bv - av), av - iy + pad),
                    (bv - av, iy + 1 + pad - av),
                ):
                    if p == 0:
                        if q < 0:
                            ok = False
                    else:
                        t = q / p
                        if p < 0:
                            t0 = max(t0, t)
                        else:
                            t1 = min(t1, t)
                if ok and t0 <= t1:
                    mask[iy, ix] = True
    return mask


@st.composite
def grids(draw: st.DrawFn) -> OccupancyGrid:
    w, h = draw(st.integers(1, 24)), draw(st.integers(1, 18))
    if draw(st.booleans()):
        res = draw(st.sampled_from([0.125, 0.25, 0.5, 1.0]))
        return OccupancyGrid.filled(
            w, h, res, origin=Pose2D(draw(st.integers(-8, 8)) * 0.25, draw(st.integers(-8, 8)) * 0.25)
        )
    res = draw(st.sampled_from([0.05, 0.1, 0.3]))
    o = Pose2D(draw(st.floats(-3, 3)), draw(st.floats(-3, 3)), draw(st.floats(-math.pi, math.pi)))
    return OccupancyGrid.filled(w, h, res, origin=o)


def polylines(grid: OccupancyGrid) -> st.SearchStrategy[list[tuple[float, float]]]:
    """Lattice vertices (cell centres and grid lines: many exact ties) or arbitrary floats, often
    beyond the map; repeated vertices allowed."""
    lattice = st.tuples(
        st.integers(-6, 2 * grid.width + 6).map(lambda k: k / 2.0),
        st.integers(-6, 2 * grid.height + 6).map(lambda k: k / 2.0),
    )
    floats = st.tuples(st.floats(-4, grid.width + 4, allow_nan=False), st.floats(-4, grid.height + 4, allow_nan=False))
    return st.lists(lattice | floats, min_size=2, max_size=8)


def to_world(grid: OccupancyGrid, uv: list[tuple[float, float]]) -> NDArray[np.float64]:
    return grid.world_from_grid(np.asarray(uv, dtype=np.float64).reshape(-1, 2))


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_wall_cells_match_the_per_cell_reference(data: st.DataObject) -> None:
    grid = data.draw(grids())
    poly = to_world(grid, data.draw(polylines(grid)))
    # Widths in cells that put many centres exactly on the boundary (radius 0.5, 1, 1/sqrt(2)...).
    width = grid.resolution * data.draw(st.sampled_from([1.0, 2.0, math.sqrt(2.0), 0.3]) | st.floats(0.01, 8.0))
    got = wall_cells(grid, poly, width)
    want = reference_wall(grid, poly, width)
    assert got.shape == grid.shape
    np.testing.assert_array_equal(got, want)


def test_wall_cells_on_a_map_rotated_by_a_denormal_angle() -> None:
    # Hypothesis find: the vertical segment's du came out denormal, its candidate rows overflowed
    # and the centre exactly at width/2 from the segment's end was dropped.
    grid = OccupancyGrid(np.zeros((2, 1), np.int8), 0.05, Pose2D(1.0, 0.0, -1.2107205745913266e-274))
    poly = grid.world_from_grid(np.array([[0.0, 0.0], [0.0, 1.5]]))
    np.testing.assert_array_equal(wall_cells(grid, poly, 0.05), reference_wall(grid, poly, 0.05))


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 12))
def test_wall_cells_are_the_centres_within_half_width_in_metres(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    grid = OccupancyGrid.filled(
        30, 20, float(rng.uniform(0.02, 0.3)), origin=Pose2D(*rng.uniform(-2, 2, 2), float(rng.uniform(-3, 3)))
    )
    lo, hi = grid.extent().min(axis=0), grid.extent().max(axis=0)
    poly = rng.uniform(lo, hi, size=(n, 2))
    width = float(rng.uniform(0.5, 4.0)) * grid.resolution
    ix, iy = np.meshgrid(np.arange(30), np.arange(20))
    d = point_segment_distances(
        grid.world_from_cell(np.column_stack([ix.ravel(), iy.ravel()])), poly, closed=False
    ).reshape(20, 30)
    clear = np.abs(d - width / 2) > 1e-9 * grid.resolution  # ties are decided in the cell frame
    np.testing.assert_array_equal(wall_cells(grid, poly, width)[clear], (d <= width / 2)[clear])


def test_long_wall_on_a_large_grid_marks_only_its_band() -> None:
    grid = OccupancyGrid.filled(4000, 4000, 0.025)
    t = np.linspace(0, 1, 2000)
    poly = np.column_stack([5 + 90 * t, 50 + 20 * np.sin(6 * t)])
    m = wall_cells(grid, poly, 0.1)
    # A band of ~4 cells along ~4000+ cells of line.
    assert 4 * 3600 < m.sum() < 6 * 5500
    sample = np.argwhere(m)[::97]
    d = point_segment_distances(grid.world_from_cell(sample[:, ::-1]), poly, closed=False)
    assert (d <= 0.05 + 1e-12).all()


def test_wall_input_errors() -> None:
    grid = OccupancyGrid.filled(5, 5, 1.0)
    for poly, width, match in (
        ([[1, 1]], 1.0, "at least 2"),
        ([[1, 1], [2, np.nan]], 1.0, "finite"),
        ([[1, 1], [2, 2]], 0.0, "width"),
        ([[1, 1], [2, 2]], -1.0, "width"),
    ):
        with pytest.raises(BorderError, match=match):
            wall_cells(grid, np.array(poly, dtype=float), width)


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_line_cells_are_the_supercover(data: st.DataObject) -> None:
    grid = data.draw(grids())
    poly = to_world(grid, data.draw(polylines(grid)))
    got = line_cells(grid, poly)
    want = reference_supercover(grid, poly)
    # It may add cells only where a segment passes within float noise (1e-6 cells) of a square.
    assert not (want & ~got).any()
    assert not (got & ~reference_supercover(grid, poly, pad=1e-5)).any()


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_a_segment_supercover_is_4_connected(seed: int) -> None:
    rng = np.random.default_rng(seed)
    grid = OccupancyGrid.filled(40, 40, 0.1)
    a, b = rng.uniform(0.2, 3.8, (2, 2))
    if rng.random() < 0.3:  # exactly through cell corners
        a, b = np.round(a * 10) / 10, np.round(b * 10) / 10
    _, n = ndimage.label(line_cells(grid, np.array([a, b])), structure=ndimage.generate_binary_structure(2, 1))
    assert n == 1


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), conn=st.sampled_from([4, 8]), density=st.floats(0.05, 0.7))
def test_component_of_equals_ndimage_label(seed: int, conn: int, density: float) -> None:
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(1, 30)), int(rng.integers(1, 30))
    free = rng.random((h, w)) > density
    r, c = int(rng.integers(0, h)), int(rng.integers(0, w))
    labels, _ = ndimage.label(free, structure=ndimage.generate_binary_structure(2, 1 if conn == 4 else 2))
    want = (labels == labels[r, c]) & free[r, c]
    np.testing.assert_array_equal(component_of(free, r, c, conn), want)


def room(width: int = 40, height: int = 30) -> NDArray[np.int8]:
    d = np.zeros((height, width), dtype=np.int8)
    d[0, :] = d[-1, :] = d[:, 0] = d[:, -1] = OCCUPIED
    return d


def test_diagonal_one_cell_line_is_not_crossed() -> None:
    # A 45-degree line exactly through cell corners: its cells touch only at corners if taken as
    # centres, the case a 4-connected fill must not slip through. Split the room corner to corner.
    grid = OccupancyGrid(room(30, 30), 1.0)
    line = np.array([[1.0, 1.0], [29.0, 29.0]])
    for conn in (4, 8):
        region = split_region(grid, line, (20.5, 5.5), connectivity=conn)
        iy, ix = np.nonzero(region)
        assert region.sum() > 300
        assert (iy + 0.5 < ix + 0.5).all()  # only the side of the seed (below the diagonal)


def test_diagonal_staircase_wall_leaks_only_with_8_connectivity() -> None:
    # A map wall drawn as a staircase of cells touching at corners: 4-connected fill stops at it
    # (why 4 is the default), 8-connected goes through.
    d = room(30, 30)
    for k in range(1, 29):
        d[k, k] = OCCUPIED
    grid = OccupancyGrid(d, 1.0)
    line = np.array([[15.0, 1.0], [15.0, 14.0]])  # a line from the bottom wall to the staircase
    region4 = split_region(grid, line, (20.5, 5.5), connectivity=4)
    assert not region4[20, 5]  # above the staircase: never reached
    with pytest.raises(BorderError, match="leaks"):
        split_region(grid, line, (20.5, 5.5), connectivity=8)


def test_split_errors() -> None:
    grid = OccupancyGrid(room(), 1.0)
    line = np.array([[20.0, 1.0], [20.0, 20.0]])  # does not reach the top wall (row 29)
    with pytest.raises(BorderError, match="leaks round an end"):
        split_region(grid, line, (5.5, 5.5))
    open_map = OccupancyGrid.filled(40, 30, 1.0)
    with pytest.raises(BorderError, match="edge of the map"):
        split_region(open_map, np.array([[20.0, 0.0], [20.0, 30.0]]), (5.5, 5.5))
    with pytest.raises(BorderError, match="on the line"):
        split_region(grid, line, (20.2, 5.5))
    with pytest.raises(BorderError, match="off the map"):
        split_region(grid, line, (-5.0, 5.5))
    with pytest.raises(BorderError, match="occupied or unknown"):
        split_region(grid, line, (0.5, 5.5))
    with pytest.raises(BorderError, match="connectivity"):
        split_region(grid, line, (5.5, 5.5), connectivity=6)


def test_extend_ends_reaches_the_walls_and_closes_the_split() -> None:
    grid = OccupancyGrid(room(), 1.0)
    line = np.array([[20.5, 10.0], [20.5, 20.0]])
    ext, how = extend_ends(grid, line, 50.0)
    # Walls: row 0 (y in [0, 1)) and row 29 (y in [29, 30)); the ray enters them at y = 1 and 29.
    assert how == Extension(pytest.approx(9.0), pytest.approx(9.0))
    np.testing.assert_allclose(ext[[0, -1]], [[20.5, 1.0], [20.5, 29.0]])
    region = split_region(grid, ext, (5.5, 5.5))
    _, ix = np.nonzero(region)
    assert ix.max() == 19 and region.sum() == 19 * 28
    # Too short a reach: that end stays and says None.
    ext2, how2 = extend_ends(grid, line, 5.0)
    assert how2 == Extension(None, None) and np.array_equal(ext2, line)
    # An end already in a wall extends by 0.
    _, how3 = extend_ends(grid, np.array([[20.5, 0.5], [20.5, 20.0]]), 50.0)
    assert how3.start == 0.0 and how3.end == pytest.approx(9.0)
    with pytest.raises(BorderError, match="direction"):
        extend_ends(grid, np.array([[3.0, 3.0], [3.0, 3.0]]), 5.0)


def test_extend_ends_diagonal_ray_stops_at_the_first_wall_cell() -> None:
    d = room()
    d[25, 30] = OCCUPIED  # an obstacle on the ray's path
    grid = OccupancyGrid(d, 1.0)
    line = np.array([[10.5, 5.5], [20.5, 15.5]])  # 45 degrees, extended towards (30, 25)
    _, how = extend_ends(grid, line, 100.0)
    assert how.end is not None
    # The ray runs exactly through cell corners and enters cell (30, 25) at its corner (30, 25).
    assert how.end == pytest.approx(math.hypot(9.5, 9.5))
    assert how.start == pytest.approx(math.hypot(4.5, 4.5))


# ---------------------------------------------------------------------------------------------
# Real maps.


def test_split_tb3_sandbox_across_the_arena() -> None:
    grid = load_map(MAPS / "nav2_bringup" / "tb3_sandbox.yaml")
    line = np.array([[-0.5, -0.5], [0.5, -0.5]])
    with pytest.raises(BorderError, match="leaks"):
        split_region(grid, line, (0.0, -1.8))
    ext, how = extend_ends(grid, line, 5.0)
    assert how.start is not None and how.end is not None and 1.0 < how.start < 3.0 and 1.0 < how.end < 3.0
    region = split_region(grid, ext, (0.0, -1.8))
    centres = grid.world_from_cell(np.argwhere(region)[:, ::-1])
    assert (centres[:, 1] < -0.5).all() and region.sum() > 2000
    assert not (region & ~passable_cells(grid)).any()
    # The other side, from a seed above the line: disjoint, together they are all the arena's
    # free cells except the line.
    other = split_region(grid, ext, (0.0, 1.8))
    assert not (region & other).any()
    free = passable_cells(grid) & ~line_cells(grid, ext)
    labels, _ = ndimage.label(free)
    arena = labels == labels[tuple(grid.cell_from_world([[0.0, -1.8]])[0][::-1])]
    np.testing.assert_array_equal(region, arena)


def test_wall_closes_a_gap_between_two_tb3_pillars() -> None:
    grid = load_map(MAPS / "nav2_bringup" / "tb3_sandbox.yaml")
    # Between the pillar rows, a short wall extended to the two pillars left and right of it.
    line = np.array([[-0.6, -0.05], [-0.5, -0.05]])
    ext, how = extend_ends(grid, line, 1.5)
    assert how.start is not None and how.end is not None
    closed = grid.data.copy()
    closed[wall_cells(grid, ext, 0.1)] = OCCUPIED
    # No free 4-connected path from just above the wall to just below it within the gap's box.
    box = grid.cell_from_world(ext)
    c0, c1 = box[:, 0].min(), box[:, 0].max() + 1
    r = box[0, 1]
    sub = (closed[r - 3 : r + 4, c0:c1] >= 0) & (closed[r - 3 : r + 4, c0:c1] < 65)
    labels, _ = ndimage.label(sub)
    top, bottom = set(labels[-1][labels[-1] > 0]), set(labels[0][labels[0] > 0])
    assert top and bottom and not (top & bottom)


def test_split_on_the_willow_map() -> None:
    grid = load_map(MAPS / "willow_garage" / "willow-2010-02-18-0.10.yaml")
    ys, xs = np.nonzero(passable_cells(grid))
    assert len(ys) > 1000
    # Across a corridor of the real map: the region either is the component of the seed in the
    # free cells minus the line, or an error says why not (the corridors form loops).
    seed = grid.world_from_cell([[xs[len(xs) // 2], ys[len(ys) // 2]]])[0]
    line = np.array([seed + np.array([-0.5, 0.6]), seed + np.array([0.5, 0.6])])
    ext, _ = extend_ends(grid, line, 5.0)
    free = passable_cells(grid) & ~line_cells(grid, ext)
    labels, _ = ndimage.label(free)
    sy, sx = grid.cell_from_world([seed])[0][::-1]
    component = labels == labels[sy, sx]
    try:
        region = split_region(grid, ext, seed)
    except BorderError as exc:
        assert "leaks" in str(exc) or "edge" in str(exc)
    else:
        np.testing.assert_array_equal(region, component)


def test_sharp_v_line_splits_without_a_false_leak() -> None:
    # An acute V hanging from the top wall: near its tip, probes beside one arm lie beyond the
    # other arm; neither side of the split may be reported as leaking.
    grid = OccupancyGrid(room(40, 30), 1.0)
    v = np.array([[14.0, 29.0], [20.0, 4.0], [26.0, 29.0]])
    inner = split_region(grid, v, (20.0, 20.0))
    outer = split_region(grid, v, (5.5, 5.5))
    assert not (inner & outer).any()
    assert inner.sum() > 50 and outer.sum() > 500
    assert (inner | outer | line_cells(grid, v) | ~passable_cells(grid)).all()


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), conn=st.sampled_from([4, 8]), density=st.floats(0.0, 0.5))
def test_component_of_equals_ndimage_label_on_wide_rows(seed: int, conn: int, density: float) -> None:
    # Rows of 1..90 cells, so that the flat scan's row boundaries fall anywhere within its 8-byte
    # words, and free cells in the first and last columns (runs that start or end a row).
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(1, 12)), int(rng.integers(1, 91))
    free = rng.random((h, w)) > density
    if rng.random() < 0.5:
        free[:, int(rng.integers(0, w))] = False  # a blocking column: several components
    r, c = int(rng.integers(0, h)), int(rng.integers(0, w))
    labels, _ = ndimage.label(free, structure=ndimage.generate_binary_structure(2, 1 if conn == 4 else 2))
    want = (labels == labels[r, c]) & free[r, c]
    np.testing.assert_array_equal(component_of(free, r, c, conn), want)
    # A view (not contiguous) gives the same.
    padded = np.zeros((h, w + 3), dtype=bool)
    padded[:, 1 : w + 1] = free
    np.testing.assert_array_equal(component_of(padded[:, 1 : w + 1], r, c, conn), want)


@settings(max_examples=200, deadline=None)
@given(n=st.integers(0, 300), seed=st.integers(0, 2**32 - 1), density=st.floats(0.0, 0.2))
def test_nonzero_bytes_equals_flatnonzero(n: int, seed: int, density: float) -> None:
    from virtual_borders.core.lines import _nonzero_bytes

    rng = np.random.default_rng(seed)
    raw = (rng.random(8 * n) < density).astype(np.uint8) * rng.integers(1, 256, 8 * n).astype(np.uint8)
    words = raw.view(np.uint64)
    np.testing.assert_array_equal(_nonzero_bytes(words), np.flatnonzero(raw))


def test_split_of_a_large_hall_equals_labelling_the_free_cells() -> None:
    # Large enough that the fill's window grows to the whole map; the region must be exactly
    # the seed's 4-connected component of the free cells minus the line's cells.
    d = np.zeros((700, 600), dtype=np.int8)
    d[0, :] = d[-1, :] = d[:, 0] = d[:, -1] = OCCUPIED
    d[300:320, 100:140] = OCCUPIED  # an obstacle in the hall
    d[500, 200:260] = -1  # unknown cells block too
    grid = OccupancyGrid(d, 0.05)
    line = np.array([[14.0, 0.02], [16.0, 20.0], [14.5, 34.98]])
    region = split_region(grid, line, (5.0, 17.0))
    free = passable_cells(grid) & ~line_cells(grid, line)
    labels, _ = ndimage.label(free, structure=ndimage.generate_binary_structure(2, 1))
    sx, sy = (int(v) for v in grid.cell_from_world(np.array([[5.0, 17.0]]))[0])
    np.testing.assert_array_equal(region, labels == labels[sy, sx])
    assert 0.3 < region.mean() < 0.6


@settings(max_examples=80, deadline=None)
@given(st.data())
def test_wall_cells_of_many_short_segments_match_the_reference(data: st.DataObject) -> None:
    # A wiggly polyline of segments much shorter than the width (consecutive capsules overlap,
    # the strip bound is tighter than the box for every slanted one), some vertices on centres.
    grid = data.draw(grids())
    n = data.draw(st.integers(5, 60))
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    s = np.linspace(0.0, 1.0, n)
    uv = np.column_stack(
        [-1 + (grid.width + 2) * s, grid.height / 2 + grid.height / 3 * np.sin(rng.uniform(2, 12) * s)]
    )
    snap = rng.random(n) < 0.3
    uv[snap] = np.round(uv[snap] - 0.5) + 0.5
    poly = to_world(grid, [(float(u), float(v)) for u, v in uv])
    width = grid.resolution * data.draw(st.sampled_from([1.0, 2.0, 3.0]) | st.floats(0.5, 6.0))
    np.testing.assert_array_equal(wall_cells(grid, poly, width), reference_wall(grid, poly, width))
