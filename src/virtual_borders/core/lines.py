"""Line kernels for open borders: wall cells, ends extended to the walls, and a room split by a line.

All three work in the grid's continuous cell frame (``OccupancyGrid.grid_from_world``), where cell
(ix, iy) covers [ix, ix+1) x [iy, iy+1) and has its centre at (ix + 0.5, iy + 0.5); the frame is
the map frame rotated and scaled by 1 / resolution, so distances in it are metres / resolution.

Connectivity of the split. The region is grown over passable cells **4-connected** (through cell
sides only), and the line blocks it as its supercover: every cell whose closed square the
polyline touches. A 4-connected fill cannot cross any barrier that is 8-connected (cells touching
at a corner block it), so it is stopped both by the line (which is 4-connected, stronger still)
and by the map's own walls, which mapping often leaves as diagonal staircases of cells touching
only at corners. An 8-connected fill would slip through such staircases, so it is offered only
for maps known to have side-connected walls; the line stops it too, because a 4-connected line
separates 8-connected regions.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..errors import BorderError
from .geometry import FloatArray, as_points
from .grid import OCCUPIED_THRESHOLD, OccupancyGrid
from .raster import paint_runs

BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]

# Candidate cells are widened by this many cells before the exact per-cell test, so that float
# rounding in the candidate bounds can never drop a cell the exact test would keep.
_SLACK = 1e-6


# ---------------------------------------------------------------------------------------------
# Walls.


def wall_cells(grid: OccupancyGrid, polyline: ArrayLike, width: float) -> BoolArray:
    """Boolean mask (H, W) of the cells whose centre lies within ``width / 2`` metres of the open
    ``polyline`` (N >= 2 points, map frame), the boundary included.

    Exact rule, in the cell frame: centre p is kept iff for some segment a-b, with
    d = b - a, t = clip(((p - a) . d) / (d . d), 0, 1) (t = 0 if d . d == 0) and e = a + t d - p,
    e_u * e_u + e_v * e_v <= (width / 2 / resolution) ** 2. The test runs only on candidate cells:
    for each segment and each cell column near it, the rows whose centre can lie within the
    radius (the segment's stretch over that column's neighbourhood, widened by the radius), so
    the work follows the wall's area, not the map's or the bounding box's.
    """
    mask = np.zeros(grid.shape, dtype=bool)
    for rows, cols in wall_index_chunks(grid, polyline, width):
        mask[rows, cols] = True
    return mask


def wall_index_chunks(grid: OccupancyGrid, polyline: ArrayLike, width: float) -> Iterator[tuple[IntArray, IntArray]]:
    """The cells of ``wall_cells`` as (rows, cols) index arrays, chunk by chunk (a cell may come
    more than once): fusion merges a wall through them, so its cost follows the wall's area and
    never touches the rest of the map."""
    uv = _polyline_cells(grid, polyline, "wall")
    radius = _radius_cells(grid, width)
    a, b = uv[:-1], uv[1:]
    # Chunks of segments bound the candidate arrays (a few million entries) for wide walls.
    budget = 2_000_000
    per_seg = (np.abs(b[:, 0] - a[:, 0]) + 2 * radius + 3) * (np.abs(b[:, 1] - a[:, 1]) + 2 * radius + 3)
    start = 0
    cum = np.cumsum(per_seg)
    while start < len(a):
        stop = int(np.searchsorted(cum, (cum[start - 1] if start else 0.0) + budget, side="right"))
        stop = max(stop, start + 1)
        yield _wall_candidates(grid, a[start:stop], b[start:stop], radius)
        start = stop


def _wall_candidates(grid: OccupancyGrid, a: FloatArray, b: FloatArray, radius: float) -> tuple[IntArray, IntArray]:
    """(rows, cols) of the cells within ``radius`` of the segments a[k]-b[k] (duplicates allowed)."""
    au, av, bu, bv = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    du, dv = bu - au, bv - av
    # Columns whose centre u = c + 0.5 lies within radius of the segment's u-range.
    lo_u = np.minimum(au, bu) - radius - _SLACK
    hi_u = np.maximum(au, bu) + radius + _SLACK
    c0 = np.maximum(np.ceil(lo_u - 0.5), 0.0)
    c1 = np.minimum(np.floor(hi_u - 0.5), grid.width - 1.0)
    seg, cols = _expand(c0, c1)
    if len(seg) == 0:
        return seg, cols
    # Over the columns' neighbourhood [uc - r, uc + r] (plus slack) the segment spans a v-range; a centre of the
    # column within radius of the segment has v within radius of that range.
    uc = cols + 0.5
    sdu, sau, sav, sdv = du[seg], au[seg], av[seg], dv[seg]
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (uc - (radius + _SLACK) - sau) / sdu
        t2 = (uc + (radius + _SLACK) - sau) / sdu
    # A (nearly) vertical segment takes its whole v-range: a superset, so always safe. Dividing
    # by a denormal du (a map origin rotated by ~1e-274 rad) would overflow the bounds instead.
    vertical = np.abs(sdu) < 1e-9
    tlo = np.where(vertical, 0.0, np.clip(np.minimum(t1, t2), 0.0, 1.0))
    thi = np.where(vertical, 1.0, np.clip(np.maximum(t1, t2), 0.0, 1.0))
    va, vb = sav + tlo * sdv, sav + thi * sdv
    lo_v = np.minimum(va, vb) - radius - _SLACK
    hi_v = np.maximum(va, vb) + radius + _SLACK
    # The centres within radius of the segment also lie within radius of its line: on the
    # column's centre line that strip is v_line(uc) +- radius * |d| / |du|, tighter than the box
    # above for slanted segments (not for near-vertical ones, where the box is kept).
    slanted = ~vertical
    if slanted.any():
        su, sv = sdu[slanted], sdv[slanted]
        mid = sav[slanted] + (uc[slanted] - sau[slanted]) * sv / su
        half = (radius + _SLACK) * np.sqrt(su * su + sv * sv) / np.abs(su) + _SLACK
        lo_v[slanted] = np.maximum(lo_v[slanted], mid - half)
        hi_v[slanted] = np.minimum(hi_v[slanted], mid + half)
    r0 = np.maximum(np.ceil(lo_v - 0.5), 0.0)
    r1 = np.minimum(np.floor(hi_v - 0.5), grid.height - 1.0)
    pair, rows = _expand(r0, r1)
    if len(pair) == 0:
        return pair, pair
    k = seg[pair]
    cols = cols[pair]
    dd = du * du + dv * dv
    keep = _within(cols + 0.5, rows + 0.5, au[k], av[k], du[k], dv[k], radius, dd[k])
    return rows[keep], cols[keep]


def _within(
    pu: NDArray[np.floating],
    pv: NDArray[np.floating],
    au: FloatArray,
    av: FloatArray,
    du: FloatArray,
    dv: FloatArray,
    radius: float,
    dd: FloatArray | None = None,
) -> BoolArray:
    """The exact test of ``wall_cells``'s docstring, elementwise (tests repeat it per cell);
    ``dd`` is du * du + dv * dv if already known. In place on a few temporaries, the same IEEE
    operations in the same order as the rule. A zero-length segment divides by 1 instead of 0:
    its dot product is 0, so t = 0, the rule's value there."""
    if dd is None:
        dd = du * du + dv * dv
    if not dd.all():
        dd = np.where(dd > 0, dd, 1.0)
    t = (pu - au) * du
    t += (pv - av) * dv
    t /= dd
    np.maximum(t, 0.0, out=t)
    np.minimum(t, 1.0, out=t)
    eu = t * du
    eu += au
    eu -= pu
    ev = t * dv
    ev += av
    ev -= pv
    eu *= eu
    ev *= ev
    eu += ev
    return eu <= radius * radius


def _expand(lo: FloatArray, hi: FloatArray) -> tuple[IntArray, IntArray]:
    """For inclusive integer ranges [lo[k], hi[k]] (as floats): (k, value) for every value."""
    counts = np.maximum(hi - lo + 1, 0).astype(np.int64)
    total = int(counts.sum())
    if total == 0:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty
    k = np.repeat(np.arange(len(counts)), counts)
    offsets = np.arange(total, dtype=np.int64) - np.repeat(np.cumsum(counts) - counts, counts)
    return k, lo.astype(np.int64)[k] + offsets


# ---------------------------------------------------------------------------------------------
# The line as a barrier.


def line_cells(grid: OccupancyGrid, polyline: ArrayLike) -> BoolArray:
    """Boolean mask (H, W) of the polyline's supercover: every cell whose closed square
    [ix, ix+1] x [iy, iy+1] (cell frame) the open polyline touches. It is 4-connected (where the
    line passes exactly through a cell corner, all cells at that corner are included), so no
    4- or 8-connected fill can cross it."""
    uv = _polyline_cells(grid, polyline, "line")
    mask = np.zeros(grid.shape, dtype=bool)
    rows, cols = _supercover(grid, uv)
    mask[rows, cols] = True
    return mask


def _supercover(grid: OccupancyGrid, uv: FloatArray) -> tuple[IntArray, IntArray]:
    """(rows, cols) of ``line_cells`` (duplicates allowed), from cell-frame vertices."""
    a, b = uv[:-1], uv[1:]
    au, av, bu, bv = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    du, dv = bu - au, bv - av
    umin, umax = np.minimum(au, bu), np.maximum(au, bu)
    # Columns ix whose closed strip [ix, ix+1] meets [umin, umax]: ceil(umin) - 1 .. floor(umax).
    c0 = np.maximum(np.ceil(umin - _SLACK) - 1, 0.0)
    c1 = np.minimum(np.floor(umax + _SLACK), grid.width - 1.0)
    seg, cols = _expand(c0, c1)
    if len(seg) == 0:
        return seg, cols
    x0 = np.maximum(cols.astype(np.float64), umin[seg])
    x1 = np.minimum(cols + 1.0, umax[seg])
    sdu, sau, sav, sdv = du[seg], au[seg], av[seg], dv[seg]
    with np.errstate(divide="ignore", invalid="ignore"):
        t0 = np.where(sdu == 0, 0.0, (x0 - sau) / sdu)
        t1 = np.where(sdu == 0, 1.0, (x1 - sau) / sdu)
    t0, t1 = np.clip(t0, 0.0, 1.0), np.clip(t1, 0.0, 1.0)
    va, vb = sav + t0 * sdv, sav + t1 * sdv
    vlo, vhi = np.minimum(va, vb), np.maximum(va, vb)
    r0 = np.maximum(np.ceil(vlo - _SLACK) - 1, 0.0)
    r1 = np.minimum(np.floor(vhi + _SLACK), grid.height - 1.0)
    pair, rows = _expand(r0, r1)
    return rows, cols[pair]


@dataclass(frozen=True)
class Extension:
    """How far one end of a polyline was extended (metres), or None if no obstacle was found."""

    start: float | None
    end: float | None


def extend_ends(
    grid: OccupancyGrid, polyline: ArrayLike, max_m: float, threshold: int = OCCUPIED_THRESHOLD
) -> tuple[FloatArray, Extension]:
    """The polyline with each end extended along its end direction (the last segment's, pointing
    outwards) to the first obstacle cell (value >= ``threshold``) the ray enters, at most
    ``max_m`` metres; and the extension of each end. An end that finds no obstacle within
    ``max_m`` (or leaves the map first) stays where it is and reports None; an end already in an
    obstacle cell reports 0.0. The new end is the point where the ray enters that cell, so the
    line's supercover touches the obstacle and leaves no gap."""
    uv = _polyline_cells(grid, polyline, "line")
    if not (math.isfinite(max_m) and max_m >= 0):
        raise BorderError(f"line extension: expected a finite distance >= 0 m, got {max_m}")
    p = as_points(polyline)
    found: list[float | None] = []
    points: list[FloatArray] = []
    for tip, order in ((0, range(1, len(uv))), (len(uv) - 1, range(len(uv) - 2, -1, -1))):
        # The end direction is that of the last segment of non-zero length at that end.
        step = next((uv[tip] - uv[j] for j in order if np.any(uv[j] != uv[tip])), None)
        if step is None:
            raise BorderError("line: all points coincide, so its ends have no direction")
        d = step / float(np.hypot(step[0], step[1]))
        t = _ray_to_obstacle(grid, uv[tip], d, max_m / grid.resolution, threshold)
        found.append(None if t is None else t * grid.resolution)
        points.append(grid.world_from_grid((uv[tip] + (t or 0.0) * d).reshape(1, 2)))
    parts = [points[0], p, points[1]]
    keep = [found[0] is not None and found[0] > 0, True, found[1] is not None and found[1] > 0]
    out = np.vstack([q for q, k in zip(parts, keep) if k])
    return out, Extension(found[0], found[1])


def _ray_to_obstacle(
    grid: OccupancyGrid, origin: FloatArray, direction: FloatArray, max_cells: float, threshold: int
) -> float | None:
    """Distance (cells) along the ray at which it enters the first cell >= threshold, or None.

    The cells the ray visits are those between consecutive crossings of the grid lines u = k and
    v = k (all found at once, no stepping), so no cell whose interior it passes through is
    skipped."""
    ts = [np.zeros(1), np.array([max_cells])]
    for axis in (0, 1):
        if direction[axis] != 0:
            lo, hi = sorted((origin[axis], origin[axis] + direction[axis] * max_cells))
            ks = np.arange(math.floor(lo) + 1, math.ceil(hi))
            ts.append((ks - origin[axis]) / direction[axis])
    t = np.unique(np.clip(np.concatenate(ts), 0.0, max_cells))
    # A cell is identified by the midpoint of each interval between consecutive crossings; the
    # starting cell by the origin itself.
    mids = np.concatenate([[0.0], (t[:-1] + t[1:]) / 2]) if len(t) > 1 else np.zeros(1)
    entry = np.concatenate([[0.0], t[:-1]]) if len(t) > 1 else np.zeros(1)
    pts = origin[None, :] + mids[:, None] * direction[None, :]
    cells = np.floor(pts).astype(np.int64)
    inside = (cells[:, 0] >= 0) & (cells[:, 0] < grid.width) & (cells[:, 1] >= 0) & (cells[:, 1] < grid.height)
    if not inside[0]:
        return None
    # Stop at the first cell off the map: beyond it the ray finds nothing the map knows.
    off = np.flatnonzero(~inside)
    n = int(off[0]) if len(off) else len(cells)
    values = grid.data[cells[:n, 1], cells[:n, 0]]
    hit = np.flatnonzero(values >= threshold)
    return float(entry[hit[0]]) if len(hit) else None


# ---------------------------------------------------------------------------------------------
# Splits.


def passable_cells(grid: OccupancyGrid, threshold: int = OCCUPIED_THRESHOLD) -> BoolArray:
    """Cells a split's fill may enter: known (>= 0) and below the obstacle threshold."""
    d = grid.data
    return (d >= 0) & (d < threshold)


def split_region(
    grid: OccupancyGrid,
    polyline: ArrayLike,
    seed: ArrayLike,
    connectivity: int = 4,
    threshold: int = OCCUPIED_THRESHOLD,
) -> BoolArray:
    """Boolean mask (H, W) of the cells reachable from ``seed`` (map frame) over passable cells
    (see ``passable_cells``) without entering the polyline's supercover (``line_cells``), moving
    through cell sides (``connectivity=4``, the default and the safe choice, see the module
    docstring) or sides and corners (8). The line cells themselves are not in the region.

    Raises BorderError if the seed is off the map, on the line or on a blocked cell; if the region
    reaches the edge of the map (the map does not close it); or if it leaks round an end of the
    line (it reaches cells on both sides of the line, so the line does not split the room: extend
    its ends to the walls first, see ``extend_ends``).

    The fill (``component_of``, a library labelling of the free cells' runs) works on a window
    around the seed, grown (doubled) while the seed's component touches the window's border, so
    a room costs about its own size.
    """
    if connectivity not in (4, 8):
        raise BorderError(f"split: connectivity must be 4 or 8, got {connectivity}")
    uv = _polyline_cells(grid, polyline, "split line")
    s = as_points(seed)
    if len(s) != 1 or not np.all(np.isfinite(s)):
        raise BorderError(f"split: expected one finite seed point x,y, got {s.tolist()}")
    sx, sy = (int(v) for v in grid.cell_from_world(s)[0])
    if not (0 <= sx < grid.width and 0 <= sy < grid.height):
        raise BorderError(f"split: seed ({s[0, 0]:g}, {s[0, 1]:g}) is off the map")
    line_rows, line_cols = _supercover(grid, uv)
    # The line's cells as sorted flat keys, not a map-sized mask: the fill only needs them
    # within its window and the leak test at a few probe points.
    line = np.unique(line_rows * grid.width + line_cols)
    if _holds(line, np.array([sy * grid.width + sx]))[0]:
        raise BorderError(f"split: seed ({s[0, 0]:g}, {s[0, 1]:g}) lies on the line; put it clearly on one side")
    if not 0 <= threshold <= 127:
        raise BorderError(f"split: obstacle threshold must be in 0..127, got {threshold}")
    # As uint8, unknown (-1) is 255, so one comparison keeps the known cells below the threshold.
    passable = grid.data.view(np.uint8)
    if not passable[sy, sx] < threshold:
        raise BorderError(f"split: seed ({s[0, 0]:g}, {s[0, 1]:g}) is on an occupied or unknown cell")
    h, w = grid.shape
    half = 64
    while True:
        r0, r1 = max(0, sy - half), min(h, sy + half + 1)
        c0, c1 = max(0, sx - half), min(w, sx + half + 1)
        free = passable[r0:r1, c0:c1] < threshold
        inside = (line_rows >= r0) & (line_rows < r1) & (line_cols >= c0) & (line_cols < c1)
        free[line_rows[inside] - r0, line_cols[inside] - c0] = False
        region = component_of(free, sy - r0, sx - c0, connectivity)
        # The component is complete unless it touches a window side that is not the map's edge.
        rims = ((r0 > 0, region[0]), (r1 < h, region[-1]), (c0 > 0, region[:, 0]), (c1 < w, region[:, -1]))
        if not any(inner and rim.any() for inner, rim in rims):
            break
        # Grow four-fold in area; once past a quarter of the map, take the whole map at once.
        half = max(h, w) if 16 * half * half > h * w else 2 * half
    if any(not inner and rim.any() for inner, rim in rims):
        raise BorderError(
            "split: the region from the seed reaches the edge of the map, so the walls and the line do not enclose it"
        )
    if (r0, r1, c0, c1) == (0, h, 0, w):
        out = region
    else:
        out = np.zeros(grid.shape, dtype=bool)
        out[r0:r1, c0:c1] = region
    if _reaches_both_sides(grid, uv, out, line):
        raise BorderError(
            "split: the region from the seed leaks round an end of the line to its other side; "
            "extend the line's ends to the walls"
        )
    return out


def component_of(free: BoolArray, row: int, col: int, connectivity: int = 4) -> BoolArray:
    """The connected component of ``free`` (H, W) holding cell (row, col), 4- or 8-connected.

    Labelled on runs, not cells: each row's maximal runs of free cells are the nodes, runs of
    adjacent rows that overlap (share a column, or touch diagonally for 8) are the edges, and
    ``scipy.sparse.csgraph.connected_components`` labels that graph. A map row holds a few runs
    where it holds thousands of cells, so this costs a few vectorised passes over the cells (see
    ``_row_runs``) plus a graph of runs, well under ``scipy.ndimage.label`` of the cells, and the
    component is written back by one np.repeat."""
    h, w = free.shape
    if not free[row, col]:
        return np.zeros((h, w), dtype=bool)
    run_row, run_start, run_end = _row_runs(free)
    n = len(run_row)
    # Runs i of row r - 1 meeting run j of row r: start_i < end_j + g and end_i + g > start_j,
    # g = 0 (share a column) or 1 (also touch at a corner). Keys sort runs by (row, column).
    g = 0 if connectivity == 4 else 1
    stride = w + 2
    end_keys = run_row * stride + run_end
    start_keys = run_row * stride + run_start
    first = np.searchsorted(end_keys, (run_row - 1) * stride + run_start - g, side="right")
    last = np.searchsorted(start_keys, (run_row - 1) * stride + run_end + g, side="left")
    count = np.maximum(last - first, 0)
    j = np.repeat(np.arange(n), count)
    i = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count) + np.repeat(first, count)
    graph = coo_matrix((np.ones(len(i), dtype=np.int8), (i, j)), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    seed_run = int(np.searchsorted(start_keys, row * stride + col, side="right")) - 1
    chosen = np.flatnonzero(label == label[seed_run])
    bounds = np.empty(2 * len(chosen), dtype=np.int64)
    bounds[0::2] = run_row[chosen] * w + run_start[chosen]
    bounds[1::2] = run_row[chosen] * w + run_end[chosen]
    return paint_runs(bounds, h * w, np.uint8(0), np.uint8(1)).reshape(h, w).view(np.bool_)


def _row_runs(free: BoolArray) -> tuple[IntArray, IntArray, IntArray]:
    """(row, start, end) of every maximal run [start, end) of True cells along the rows of
    ``free``, sorted by row then start.

    The rows are taken as one flat sequence: a run starts or ends between flat cells k - 1 and
    k where they differ, found by one contiguous comparison (SIMD speed; a per-row padded image
    is a strided, much slower one). Between rows that comparison mixes the end of one row with
    the start of the next, so those positions are cleared and both events are added from the
    first and last columns. Scanning the change image byte by byte (np.flatnonzero) is the
    slow part on a large map, so it is screened by words first (``_nonzero_bytes``). Each row
    starts outside a run and every run ends, so in (row, column) order the events alternate
    start, end, start, ..."""
    h, w = free.shape
    f = np.ascontiguousarray(free).reshape(-1)
    size = h * w
    # Not zeroed first (a pass over the map): every byte is written below.
    words = np.empty(-(-size // 8), dtype=np.uint64)
    change = words.view(np.bool_)
    change[size:] = False
    np.not_equal(f[1:], f[:-1], out=change[1:size])
    change[0:size:w] = False
    flat = _nonzero_bytes(words)
    rows, cols = np.divmod(flat, w)
    stride = w + 1
    first = np.flatnonzero(free[:, 0]) * stride
    last = np.flatnonzero(free[:, w - 1]) * stride + w
    events = np.concatenate([rows * stride + cols, first, last])
    events.sort()
    rows, cols = np.divmod(events, stride)
    return rows[0::2], cols[0::2], cols[1::2]


def _nonzero_bytes(words: NDArray[np.uint64]) -> IntArray:
    """Sorted flat indices of the non-zero bytes of ``words``, for a sparse image: np.flatnonzero
    visits every byte, so the words are screened first, eight at a time (one comparison and a
    scan of an eighth of the size), and only the non-zero ones are looked at byte by byte."""
    nonzero = words != 0
    pad = (-len(nonzero)) % 8
    if pad:
        nonzero = np.concatenate([nonzero, np.zeros(pad, dtype=bool)])
    groups = np.flatnonzero(nonzero.view(np.uint64))
    sub = np.flatnonzero(nonzero.reshape(-1, 8)[groups])
    hot = groups[sub >> 3] * 8 + (sub & 7)
    sub = np.flatnonzero(words.view(np.uint8).reshape(-1, 8)[hot])
    return hot[sub >> 3] * 8 + (sub & 7)


def _holds(sorted_keys: IntArray, keys: IntArray) -> BoolArray:
    """Whether each of ``keys`` is in ``sorted_keys`` (sorted, distinct)."""
    at = np.searchsorted(sorted_keys, keys)
    found = np.zeros(len(keys), dtype=bool)
    ok = at < len(sorted_keys)
    found[ok] = sorted_keys[at[ok]] == keys[ok]
    return found


def _reaches_both_sides(grid: OccupancyGrid, uv: FloatArray, region: BoolArray, line: IntArray) -> bool:
    """Whether the region holds the cells on both sides of the line at one place along it.

    Sample points run along every segment, one per cell, keeping 2 cells away from the ends of
    segments longer than 6 cells (short ones keep their midpoint), and each is probed 1.5 cells
    either side, off the line's cells. The region leaks iff both probes of one point are in it:
    a pair, not any left and any right probe, so that a probe that a sharp bend of the line puts
    on the far side of the next segment cannot raise a false alarm on its own."""
    a, b = uv[:-1], uv[1:]
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    ok = length > 0
    a, d, length = a[ok], d[ok], length[ok]
    if len(a) == 0:
        return False
    margin = np.where(length > 6.0, 2.0, length / 2)
    n = np.maximum(np.floor(length - 2 * margin).astype(np.int64) + 1, 1)
    k = np.repeat(np.arange(len(a)), n)
    step = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
    along = np.minimum(margin[k] + step, length[k] - margin[k])
    pts = a[k] + (along / length[k])[:, None] * d[k]
    normal = np.column_stack([-d[k, 1], d[k, 0]]) / length[k, None]
    hits = []
    for sign in (1.0, -1.0):
        q = np.floor(pts + sign * 1.5 * normal).astype(np.int64)
        on = (q[:, 0] >= 0) & (q[:, 0] < grid.width) & (q[:, 1] >= 0) & (q[:, 1] < grid.height)
        qx, qy = np.where(on, q[:, 0], 0), np.where(on, q[:, 1], 0)
        hits.append(on & ~_holds(line, qy * grid.width + qx) & region[qy, qx])
    return bool((hits[0] & hits[1]).any())


# ---------------------------------------------------------------------------------------------
# Input checks.


def _polyline_cells(grid: OccupancyGrid, polyline: ArrayLike, what: str) -> FloatArray:
    try:
        p = as_points(polyline)
    except ValueError as exc:
        raise BorderError(f"{what}: {exc}") from None
    if len(p) < 2:
        raise BorderError(f"{what}: expected at least 2 points, got {len(p)}")
    if not np.all(np.isfinite(p)):
        raise BorderError(f"{what}: points must be finite numbers")
    return grid.grid_from_world(p)


def _radius_cells(grid: OccupancyGrid, width: float) -> float:
    if not (math.isfinite(width) and width > 0):
        raise BorderError(f"wall: expected a width > 0 m, got {width}")
    return width / 2.0 / grid.resolution
