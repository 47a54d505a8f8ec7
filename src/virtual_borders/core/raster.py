"""Exact polygon rasterization: a cell is inside iff its centre is inside the polygon (even-odd).

The test is PNPOLY's, applied column by column. The polygon is moved into the grid's continuous
cell frame (``OccupancyGrid.grid_from_world``), where cell (ix, iy) has its centre at
(ix + 0.5, iy + 0.5). For every cell column the vertical line u = ix + 0.5 meets the edges it
crosses (half-open rule: an edge crosses when exactly one end lies strictly right of the line) at
heights v_k; a centre is inside iff an odd number of the v_k lie above it. Each crossing
therefore toggles the inside state of every cell above it, so a running XOR up each column of a
sparse toggle image gives the mask.

Cost. The crossings of all edges are computed at once with numpy (one entry per edge and cell
column or row it spans), so that part grows with the vertex count plus the polygon's size in
cells, never with a loop over edges or cells. ``rasterize``, ``rasterize_window`` and
``fill_polygon_window`` then write the mask as runs along the rows with one np.repeat (memset
speed) and re-decide by the column rule the few cells where the row and column rules could
disagree (see ``_polygon_runs``). ``fill_window``, which only has the column toggles, runs the
XOR up the columns in blocks (see ``_fill``). ``cv2.fillPoly`` (inexact: it rounds vertices to
cells and fills by its own rule) is the yardstick; ``benchmarks/bench_raster.py`` prints the
table.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .geometry import FloatArray
from .grid import OccupancyGrid

BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class Window:
    """A rectangle of cells: rows [row0, row1) and columns [col0, col1) of the grid."""

    row0: int
    row1: int
    col0: int
    col1: int

    @property
    def empty(self) -> bool:
        return self.row1 <= self.row0 or self.col1 <= self.col0

    @property
    def slices(self) -> tuple[slice, slice]:
        return (slice(self.row0, self.row1), slice(self.col0, self.col1))


def rasterize(polygon: ArrayLike, grid: OccupancyGrid) -> BoolArray:
    """Boolean mask (H, W) of the cells of ``grid`` whose centres lie inside ``polygon`` (N, 2),
    map frame, metres, implicitly closed, even-odd rule. Parts outside the grid are clipped."""
    _, flat = _polygon_runs(polygon, grid, full=True)
    return _paint(flat, grid.height * grid.width, np.uint8(0), np.uint8(1)).reshape(grid.shape).view(np.bool_)


def rasterize_window(polygon: ArrayLike, grid: OccupancyGrid) -> tuple[Window, BoolArray]:
    """The polygon's mask restricted to its bounding box within the grid: (window, mask of the
    window's shape). Fusion works on this window only, so a small border on a large map costs
    little more than the border itself."""
    window, layer = fill_polygon_window(polygon, grid, np.bool_(False), np.bool_(True))
    return window, layer


def fill_polygon_window(
    polygon: ArrayLike, grid: OccupancyGrid, outside: np.generic, inside: np.generic
) -> tuple[Window, NDArray[Any]]:
    """The polygon's bounding window and that window's cells filled with ``inside`` where the
    centre is inside the polygon and ``outside`` elsewhere (one-byte numpy scalars of one type):
    ``fill_window(*crossing_toggles(...))`` in one step, and faster (see ``_polygon_runs``)."""
    dtype = np.asarray(outside).dtype
    if dtype.itemsize != 1 or np.asarray(inside).dtype != dtype:
        raise TypeError(f"fill_polygon_window: expected two one-byte values of one type, got {dtype}")
    off = np.uint8(np.asarray(outside).view(np.uint8)[()])
    on = np.uint8(np.asarray(inside).view(np.uint8)[()])
    window, flat = _polygon_runs(polygon, grid, full=False)
    bh, bw = _height(window), _width(window)
    return window, _paint(flat, bh * bw, off, on).reshape(bh, bw).view(dtype)


def cell_centre_bounds(lo: float, hi: float, n: int) -> tuple[int, int]:
    """Index range [i0, i1) of the cells 0..n-1 whose centres i + 0.5 lie in [lo, hi)."""
    i0 = max(0, int(np.ceil(lo - 0.5)))
    i1 = min(n, int(np.ceil(hi - 0.5)))
    return i0, max(i0, i1)


def crossing_toggles(polygon: ArrayLike, grid: OccupancyGrid) -> tuple[Window, IntArray]:
    """The polygon's bounding window on the grid and the flat indices (row * window width + col,
    window-relative), sorted and each once, of the cells where the inside state flips when
    walking up each column."""
    window, rows, cols = _crossings(polygon, grid)
    if len(rows) == 0:
        return window, rows
    flat = np.sort(rows * _width(window) + cols)
    return window, _odd_multiplicity(flat)


def fill_window(window: Window, toggles: IntArray, outside: np.generic, inside: np.generic) -> NDArray[Any]:
    """The window's cells filled with ``inside`` where the centre is inside the polygon and
    ``outside`` elsewhere (both of one numpy scalar type, one byte wide), from
    ``crossing_toggles``."""
    bh, bw = _height(window), _width(window)
    dtype = np.asarray(outside).dtype
    if dtype.itemsize != 1 or np.asarray(inside).dtype != dtype:
        raise TypeError(f"fill_window: expected two one-byte values of one type, got {dtype}")
    off = np.asarray(outside).view(np.uint8)[()]
    on = np.asarray(inside).view(np.uint8)[()]
    out = np.empty((bh, bw), dtype=np.uint8)
    if out.size:
        rows, cols = np.divmod(np.asarray(toggles, dtype=np.int64), bw)
        _fill(out, Window(0, bh, 0, bw), rows, cols, np.uint8(off), np.uint8(on))
    return out.view(dtype)


# ---------------------------------------------------------------------------------------------
# Kernels.


def _height(window: Window) -> int:
    return max(window.row1 - window.row0, 0)


def _width(window: Window) -> int:
    return max(window.col1 - window.col0, 0)


def _crossings(polygon: ArrayLike, grid: OccupancyGrid) -> tuple[Window, IntArray, IntArray]:
    """The bounding window and every crossing (window-relative row, col) of an edge with a column
    centre line, duplicates included (two crossings in one cell cancel; ``_fill`` counts parity).
    A crossing below the window is moved to its row 0 (it flips the whole column); one above it
    is dropped (it flips nothing in the window)."""
    window, rows, cols, _, _ = _crossings_full(grid.grid_from_world(polygon), grid)
    return window, rows, cols


def _crossings_full(uv: FloatArray, grid: OccupancyGrid) -> tuple[Window, IntArray, IntArray, FloatArray, IntArray]:
    """``_crossings`` from cell-frame vertices, plus every crossing's height and (absolute)
    column before the window's rows are applied."""
    cp = _column_pass(_Edges.of(uv), grid)
    return cp.window, cp.rows, cp.cols, cp.vcross, cp.abs_cols


@dataclass(frozen=True)
class _Edges:
    """A polygon's closed edges in the cell frame, edge i running from b = vertex i - 1 to
    a = vertex i (as in the reference), with each vertex's first centre column and row at or
    right of / above it: cu = ceil(u - 0.5), cv = ceil(v - 0.5). An edge crosses the centre
    lines of the columns [min(cu_a, cu_b), max(cu_a, cu_b)) and of the rows likewise (ceil is
    monotone), so integer work on these finds every crossing without a float test per edge."""

    au: FloatArray
    av: FloatArray
    bu: FloatArray
    bv: FloatArray
    cu: FloatArray
    cv: FloatArray

    @staticmethod
    def of(uv: FloatArray) -> _Edges:
        au = np.ascontiguousarray(uv[:, 0])
        av = np.ascontiguousarray(uv[:, 1])
        cu = np.ceil(au - 0.5)
        cv = np.ceil(av - 0.5)
        return _Edges(au, av, np.roll(au, 1), np.roll(av, 1), cu, cv)


@dataclass(frozen=True)
class _ColumnPass:
    """The crossings of the edges with the column centre lines (the reference's rule)."""

    window: Window
    rows: IntArray  # window-relative row of each crossing in the window (moved up to row 0)
    cols: IntArray  # window-relative column of those crossings
    vcross: FloatArray  # every crossing's height
    abs_cols: IntArray  # every crossing's absolute column
    rows_f: FloatArray  # every crossing's first row above it, ceil(vcross - 0.5)


def _spans(lo: FloatArray, hi: FloatArray, floor: int, ceiling: int) -> tuple[IntArray, IntArray]:
    """For the integer ranges [lo[k], hi[k]) (as floats) clipped to [floor, ceiling): (k, value)
    for every value, k ascending. Many-vertex polygons have most edges within one cell, so the
    ranges are mostly empty or of one value and the expansion is skipped for those."""
    if lo.size and (float(lo.min()) < floor or float(hi.max()) > ceiling):
        lo = np.maximum(lo, floor)
        hi = np.minimum(hi, ceiling)
    counts = hi - lo
    k = np.flatnonzero(counts > 0)
    counts = counts[k].astype(np.int64)
    first = lo[k].astype(np.int64)
    total = int(counts.sum())
    if total == len(k):
        return k, first
    ends = np.cumsum(counts)
    rep = np.repeat(np.arange(len(k)), counts)
    values = np.arange(total, dtype=np.int64) - np.repeat(ends - counts - first, counts)
    return k[rep], values


_NONE = np.zeros(0, dtype=np.int64)
_NOWHERE = np.zeros(0, dtype=np.float64)


def _column_pass(e: _Edges, grid: OccupancyGrid) -> _ColumnPass:
    # Vertices are used as given: a repeated vertex makes a zero-length edge, which crosses no
    # column, so it changes nothing here nor in the per-point test; removing it first would make
    # a degenerate (two-point) polygon differ from that test where float rounding lets its two
    # opposite edges cross a column at slightly different heights.
    if len(e.au) < 2:
        return _ColumnPass(Window(0, 0, 0, 0), _NONE, _NONE, _NOWHERE, _NONE, _NOWHERE)
    # A centre on the right boundary (u = max u) is outside: no edge has an end strictly right
    # of it, an exact test. So the columns are [min, max) in centres. The rows are not taken
    # from the vertices: crossing heights are rounded, and a crossing computed a hair beyond the
    # lowest or highest vertex (found by hypothesis: 1.75 * x / x != 1.75) decides a centre
    # just outside the bounding box. They are the rows between the lowest and the highest
    # crossing, below.
    col0 = int(min(max(float(e.cu.min()), 0.0), grid.width))
    col1 = max(int(min(float(e.cu.max()), grid.width)), col0)
    row0 = int(min(max(float(e.cv.min()), 0.0), grid.height))
    row1 = max(int(min(float(e.cv.max()), grid.height)), row0)
    if col1 <= col0:
        return _ColumnPass(Window(row0, row1, col0, col1), _NONE, _NONE, _NOWHERE, _NONE, _NOWHERE)
    cub = np.roll(e.cu, 1)
    edge, cols = _spans(np.minimum(e.cu, cub), np.maximum(e.cu, cub), col0, col1)
    if len(edge) == 0:
        return _ColumnPass(Window(row0, row0, col0, col1), _NONE, _NONE, _NOWHERE, _NONE, _NOWHERE)
    # The same expression, term for term, as the per-point reference (PNPOLY with axes swapped),
    # so that centres lying exactly on an edge are decided identically: (bv - av) and (bu - au)
    # are the same IEEE operations whether done per edge or per crossing.
    au, av = e.au[edge], e.av[edge]
    vcross = (e.bv[edge] - av) * (cols + 0.5 - au) / (e.bu[edge] - au) + av
    # A centre v = iy + 0.5 is above the crossing iff iy >= ceil(vcross - 0.5); such a crossing
    # flips the parity of every centre from that row upwards.
    rows_f = np.ceil(vcross - 0.5)
    # Centres below every crossing or at or above every one are outside: the rows are
    # [lowest, highest) crossing row, clipped to the grid.
    row0 = int(min(max(float(rows_f.min()), 0.0), grid.height))
    row1 = int(max(min(float(rows_f.max()), grid.height), row0))
    window = Window(row0, row1, col0, col1)
    rel = rows_f - row0
    np.maximum(rel, 0.0, out=rel)
    keep = rel < row1 - row0
    return _ColumnPass(window, rel[keep].astype(np.int64), cols[keep] - col0, vcross, cols, rows_f)


def _odd_multiplicity(sorted_keys: IntArray) -> IntArray:
    """The distinct values of a sorted array that occur an odd number of times."""
    if len(sorted_keys) < 2:
        return sorted_keys
    new = np.empty(len(sorted_keys), dtype=bool)
    new[0] = True
    np.not_equal(sorted_keys[1:], sorted_keys[:-1], out=new[1:])
    starts = np.flatnonzero(new)
    mult = np.empty(len(starts), dtype=np.int64)
    mult[:-1] = starts[1:] - starts[:-1]
    mult[-1] = len(sorted_keys) - starts[-1]
    return sorted_keys[starts[(mult & 1) == 1]]


def _block_rows(height: int) -> int:
    """Rows per block of the running XOR. The loop costs about one numpy call per row of a block
    plus one per block, so blocks of ~sqrt(height) rows minimise the calls (~2 sqrt(height))."""
    return max(1, int(np.sqrt(height)))


def _fill(out: NDArray[np.uint8], window: Window, rows: IntArray, cols: IntArray, off: np.uint8, on: np.uint8) -> None:
    """Write ``on`` where the centre is inside and ``off`` elsewhere into ``out[window.slices]``
    (``out`` C-contiguous), from the crossings (window-relative rows and cols, duplicates allowed).

    The running XOR up each column is sequential along the rows, and numpy's accumulate along
    axis 0 is not vectorised, while a Python loop over rows costs a call per row. So the window is
    cut into blocks of B consecutive rows and the XOR runs inside all blocks at once, B steps of
    one call over every block's i-th row:

    - the first row of each block is written directly: its state is ``off`` flipped by the parity
      of the column's crossings at or below it, counted from the sparse crossings (a bincount over
      blocks and a running XOR over the few block rows), not from the cells;
    - row i of every block is a copy of row i - 1, then flipped at the crossings of that row,
      applied as one fancy-indexed XOR on the flat buffer.

    Every cell is written once and no zeroed toggle image is needed, so the cost is about one
    memory pass over the window plus ~2 sqrt(height) numpy calls and a sort of the crossings.
    """
    bh, bw = _height(window), _width(window)
    flip = np.uint8(off ^ on)
    block = _block_rows(bh)
    nblocks = -(-bh // block)
    stride = out.shape[1]
    base = window.row0 * stride + window.col0
    cells = out[window.slices]

    # Crossings, grouped by their row within a block and each cell once (odd multiplicity):
    # sorting on (row mod B, flat index) does both.
    phase = rows % block
    flat = rows * stride + cols + base
    size = out.size
    keys = _odd_multiplicity(np.sort(phase * size + flat))
    phase, flat = np.divmod(keys, size)
    r = (flat - base) // stride
    c = (flat - base) - r * stride

    # State of each block's first row: off, flipped by every crossing at or below it. A crossing
    # in row r first reaches the first row of block ceil(r / B).
    reach = -(-r // block)
    ok = reach < nblocks
    counts = np.bincount(reach[ok] * bw + c[ok], minlength=nblocks * bw)
    heads = (counts & 1).astype(np.uint8).reshape(nblocks, bw)
    for k in range(1, nblocks):
        np.bitwise_xor(heads[k], heads[k - 1], out=heads[k])
    heads *= flip
    heads ^= off
    cells[0::block] = heads

    # Rows 1 .. B-1 of every block. The crossings of phase 0 are in the heads already.
    bounds = np.searchsorted(phase, np.arange(block + 1))
    buf = out.reshape(-1)
    for i in range(1, min(block, bh)):
        cur = cells[i::block]
        np.copyto(cur, cells[i - 1 :: block][: len(cur)])
        lo, hi = bounds[i], bounds[i + 1]
        if hi > lo:
            buf[flat[lo:hi]] ^= flip


_WORD = np.dtype("<u8")
_ONES = np.uint64(0x0101010101010101)


def _paint(flat: tuple[IntArray, IntArray, IntArray], size: int, off: np.uint8, on: np.uint8) -> NDArray[np.uint8]:
    """A flat array of ``size`` cells from sorted, distinct run boundaries (where the state flips
    along the flat order, ``off`` first) and exact corrections (cells, states).

    The runs are written eight cells at a time: np.repeat of 8-byte words runs at memory speed,
    where repeating single bytes costs a loop step per cell. A word holding no boundary takes
    the state after the last boundary before it; each word holding one or more boundaries (a
    few per row of the mask) is then set byte by byte from the parity of the boundaries before
    it and a mask per boundary (its byte and those after it flip), combined by XOR."""
    bounds, fix_cells, fix_states = flat
    n_words = -(-size // 8)
    edges = np.empty(len(bounds) + 2, dtype=np.int64)
    edges[0], edges[-1] = 0, n_words
    np.right_shift(bounds + 7, 3, out=edges[1:-1])
    values = np.empty(len(bounds) + 1, dtype=_WORD)
    off_word = np.uint64(int(off) * 0x0101010101010101)
    flip = np.uint64(int(off ^ on))
    values[0::2], values[1::2] = off_word, off_word ^ (_ONES * flip)
    words = np.repeat(values, edges[1:] - edges[:-1])
    split = np.flatnonzero(bounds & 7)
    if len(split):
        b = bounds[split]
        word = b >> 3
        # Boundaries are sorted, so those of one word are consecutive; the first of them has
        # index split[first] in ``bounds``, which is the number of boundaries before the word.
        first = np.flatnonzero(np.concatenate([[True], word[1:] != word[:-1]]))
        masks = _ONES << (np.uint64(8) * (b & 7).astype(np.uint64))
        state = np.bitwise_xor.reduceat(masks, first)
        state ^= (split[first] & 1).astype(np.uint64) * _ONES
        words[word[first]] = off_word ^ (state * flip)
    out = words.view(np.uint8)[:size]
    if len(fix_cells):
        out[fix_cells] = np.where(fix_states, on, off)
    return out


def _polygon_runs(
    polygon: ArrayLike, grid: OccupancyGrid, full: bool
) -> tuple[Window, tuple[IntArray, IntArray, IntArray]]:
    """The polygon's window and its mask as runs along the flat (row-major) order of the window
    (``full=False``) or of the whole grid (``full=True``), plus exact corrections.

    Runs come from the crossings of the edges with the rows' centre lines v = iy + 0.5 (PNPOLY
    with the ray along +u): a crossing at u_x flips the state of the row's cells from column
    ceil(u_x - 0.5) on. Each row line meets the closed polygon an even number of times and the
    cells right of the window are outside, so every row ends outside and the flips of all rows
    can be laid out along the flat order and written by one np.repeat.

    That row rule is the even-odd rule as the column rule of the reference is, and the two agree
    on every centre except (a) centres on the boundary, where their half-open tie-breaks differ,
    and (b) centres within float rounding of an edge. Such a centre p lies within a tiny eta of
    an edge; then a steep edge (|dv| >= |du|) crosses p's row line within ~3 eta of p, a shallow
    one crosses p's column line within ~3 eta of p, or one of the edge's ends lies within ~3 eta
    of p. So the cells where a row crossing, a column crossing or a vertex falls within ``tol``
    (far above 3 eta) of a cell centre are re-decided by the column rule itself (the parity of
    the column's crossings at or below the cell, from ``_crossings``); every other cell is
    already right. For generic polygons there are no such cells and the column crossings are
    computed only for the edges' tie check."""
    e = _Edges.of(grid.grid_from_world(polygon))
    cp = _column_pass(e, grid)
    window = cp.window
    empty = (_NONE, _NONE, np.zeros(0, dtype=bool))
    if window.empty:
        return window, empty
    bh, bw = _height(window), _width(window)
    stride = grid.width if full else bw
    base = window.row0 * stride + window.col0 if full else 0
    # Rows whose centre line the edge straddles, within the window.
    cvb = np.roll(e.cv, 1)
    edge, rows = _spans(np.minimum(e.cv, cvb), np.maximum(e.cv, cvb), window.row0, window.row1)
    au, av = e.au[edge], e.av[edge]
    xs = (e.bu[edge] - au) * (rows + 0.5 - av) / (e.bv[edge] - av) + au - 0.5
    t = np.ceil(xs)
    keys = np.clip(t, window.col0, window.col1).astype(np.int64)
    keys += (rows - window.row0) * stride + (base - window.col0)
    keys.sort()
    if len(keys) > 1 and bool((keys[1:] == keys[:-1]).any()):
        keys = _odd_multiplicity(keys)

    # Cells where a tie is possible: a crossing within tol of a centre (t - x is in [0, 1), and
    # the centre is t or t - 1), or a vertex within tol of one in both directions.
    scale = 1.0 + max(float(np.abs(e.au).max()), float(np.abs(e.av).max()), float(grid.width), float(grid.height))
    tol = 1e-9 * scale
    cand_r: list[IntArray] = []
    cand_c: list[IntArray] = []
    d = t - xs
    near = np.flatnonzero(np.abs(d - 0.5) >= 0.5 - tol)
    cand_r.append(rows[near])
    cand_c.append((t[near] - (d[near] > 0.5)).astype(np.int64))
    d = cp.rows_f - (cp.vcross - 0.5)
    near = np.flatnonzero(np.abs(d - 0.5) >= 0.5 - tol)
    cand_r.append((cp.rows_f[near] - (d[near] > 0.5)).astype(np.int64))
    cand_c.append(cp.abs_cols[near])
    d = e.cu - (e.au - 0.5)
    near = np.flatnonzero(np.abs(d - 0.5) >= 0.5 - tol)
    dv = e.cv[near] - (e.av[near] - 0.5)
    both = np.abs(dv - 0.5) >= 0.5 - tol
    near = near[both]
    cand_r.append((e.cv[near] - (dv[both] > 0.5)).astype(np.int64))
    cand_c.append((e.cu[near] - (d[near] > 0.5)).astype(np.int64))
    cr, cc = np.concatenate(cand_r), np.concatenate(cand_c)
    ok = (cr >= window.row0) & (cr < window.row1) & (cc >= window.col0) & (cc < window.col1)
    cr, cc = cr[ok] - window.row0, cc[ok] - window.col0
    if len(cr) == 0:
        return window, (keys, _NONE, np.zeros(0, dtype=bool))
    # The column rule at those cells: parity of the column's crossings at or below the cell.
    col_keys = np.sort(cp.cols * (bh + 1) + cp.rows)
    below = np.searchsorted(col_keys, cc * (bh + 1) + cr, side="right") - np.searchsorted(
        col_keys, cc * (bh + 1), side="left"
    )
    return window, (keys, cr * stride + cc + base, (below & 1) == 1)
