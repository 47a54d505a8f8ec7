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
cells, never with a loop over edges or cells; over all edges it is one comparison per axis, the
rest runs on the edges that cross a centre line (see ``_spans``). ``rasterize``,
``rasterize_window`` and ``fill_polygon_window`` then write the mask as runs along the rows,
eight cells per step (see ``_paint``), and re-decide by the column rule the few cells where the
row and column rules could disagree (see ``_polygon_runs``). ``fill_window``, which only has
the column toggles, runs the XOR up the columns in blocks (see ``_fill``). ``cv2.fillPoly``
(inexact: it rounds vertices to cells and fills by its own rule) is the yardstick;
``benchmarks/bench_raster.py`` prints the table.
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
    window, flat = _polygon_runs(polygon, grid, full=False)
    bh, bw = _height(window), _width(window)
    return window, _paint(flat, bh * bw, np.uint8(0), np.uint8(1)).reshape(bh, bw).view(np.bool_)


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
    a = vertex i (as in the reference; index -1 is the last vertex, so b is a gather, not a
    copy), with each vertex's first centre column and row at or right of / above it:
    cu = ceil(u - 0.5), cv = ceil(v - 0.5). An edge crosses the centre lines of the columns
    [min(cu_a, cu_b), max(cu_a, cu_b)) and of the rows likewise (ceil is monotone), so integer
    work on these finds every crossing without a float test per edge, and the many edges of a
    many-vertex polygon that stay within one cell cost one comparison each."""

    au: FloatArray
    av: FloatArray
    cu: FloatArray
    cv: FloatArray

    @staticmethod
    def of(uv: FloatArray) -> _Edges:
        au = np.ascontiguousarray(uv[:, 0])
        av = np.ascontiguousarray(uv[:, 1])
        return _Edges(au, av, np.ceil(au - 0.5), np.ceil(av - 0.5))


@dataclass(frozen=True)
class _ColumnPass:
    """The crossings of the edges with the column centre lines (the reference's rule)."""

    window: Window
    rows: IntArray  # window-relative row of each crossing in the window (moved up to row 0)
    cols: IntArray  # window-relative column of those crossings
    vcross: FloatArray  # every crossing's height
    abs_cols: IntArray  # every crossing's absolute column
    rows_f: FloatArray  # every crossing's first row above it, ceil(vcross - 0.5)
    extent: tuple[float, float, float, float]  # min and max of cu, then of cv


def _spans(c: FloatArray, floor: int, ceiling: int) -> tuple[IntArray, IntArray, tuple[float, float] | None]:
    """For every edge i and every integer value in [min(c[i - 1], c[i]), max(...)) clipped to
    [floor, ceiling): (i, value), i ascending; and the least and greatest of ``c`` (None if all
    are equal). ``c`` holds the vertices' cu or cv (floats).

    The extremes come from the edges where ``c`` changes: walking the closed polygon from a
    vertex with the least value, the first change is on an edge ending there. So the work over
    all edges is one comparison, and the rest runs on the (few) edges that cross a line."""
    n = len(c)
    changed = np.empty(n, dtype=bool)
    changed[0] = c[0] != c[-1]
    np.not_equal(c[1:], c[:-1], out=changed[1:])
    k = changed.nonzero()[0]
    if len(k) == 0:
        return _NONE, _NONE, None
    ca, cb = c[k], c[k - 1]
    lo, hi = np.minimum(ca, cb), np.maximum(ca, cb)
    extent = (float(_least(lo)), float(_greatest(hi)))
    if extent[0] < floor or extent[1] > ceiling:
        np.maximum(lo, floor, out=lo)
        np.minimum(hi, ceiling, out=hi)
        some = hi > lo
        k, lo, hi = k[some], lo[some], hi[some]
    counts = (hi - lo).astype(np.int64)
    first = lo.astype(np.int64)
    total = int(_total(counts))
    if total == len(k):
        # Every crossing edge spans one value (typical of many-vertex polygons): no expansion.
        return k, first, extent
    ends = np.cumsum(counts)
    rep = np.arange(len(k)).repeat(counts)
    values = np.arange(total, dtype=np.int64) - (ends - counts - first).repeat(counts)
    return k[rep], values, extent


# The ufunc reductions themselves: ndarray.min/max/sum/any pass through Python wrappers, whose
# cost is most of a call on the small arrays a polygon's crossings make.
_least = np.minimum.reduce
_greatest = np.maximum.reduce
_total = np.add.reduce
_any = np.logical_or.reduce

_NONE = np.zeros(0, dtype=np.int64)
_NOWHERE = np.zeros(0, dtype=np.float64)


def _column_pass(e: _Edges, grid: OccupancyGrid) -> _ColumnPass:
    # Vertices are used as given: a repeated vertex makes a zero-length edge, which crosses no
    # column, so it changes nothing here nor in the per-point test; removing it first would make
    # a degenerate (two-point) polygon differ from that test where float rounding lets its two
    # opposite edges cross a column at slightly different heights.
    if len(e.au) < 2:
        return _ColumnPass(Window(0, 0, 0, 0), _NONE, _NONE, _NOWHERE, _NONE, _NOWHERE, (0.0, 0.0, 0.0, 0.0))
    # A centre on the right boundary (u = max u) is outside: no edge has an end strictly right
    # of it, an exact test. So the columns are [min, max) in centres. The rows are not taken
    # from the vertices: crossing heights are rounded, and a crossing computed a hair beyond the
    # lowest or highest vertex (found by hypothesis: 1.75 * x / x != 1.75) decides a centre
    # just outside the bounding box. They are the rows between the lowest and the highest
    # crossing, below.
    extent = (float(e.cu.min()), float(e.cu.max()), float(e.cv.min()), float(e.cv.max()))
    col0 = int(min(max(extent[0], 0.0), grid.width))
    col1 = max(int(min(extent[1], grid.width)), col0)
    row0 = int(min(max(extent[2], 0.0), grid.height))
    row1 = max(int(min(extent[3], grid.height)), row0)
    if col1 <= col0:
        return _ColumnPass(Window(row0, row1, col0, col1), _NONE, _NONE, _NOWHERE, _NONE, _NOWHERE, extent)
    edge, cols, _ = _spans(e.cu, col0, col1)
    if len(edge) == 0:
        return _ColumnPass(Window(row0, row0, col0, col1), _NONE, _NONE, _NOWHERE, _NONE, _NOWHERE, extent)
    # The same expression, term for term, as the per-point reference (PNPOLY with axes swapped),
    # so that centres lying exactly on an edge are decided identically: (bv - av) and (bu - au)
    # are the same IEEE operations whether done per edge or per crossing.
    au, av = e.au[edge], e.av[edge]
    vcross = (e.av[edge - 1] - av) * (cols + 0.5 - au) / (e.au[edge - 1] - au) + av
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
    return _ColumnPass(window, rel[keep].astype(np.int64), cols[keep] - col0, vcross, cols, rows_f, extent)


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
_BYTE_RUNS_UP_TO = 1 << 20
_ONES = np.uint64(0x0101010101010101)


def _paint(flat: tuple[IntArray, IntArray, IntArray], size: int, off: np.uint8, on: np.uint8) -> NDArray[np.uint8]:
    """A flat array of ``size`` cells from sorted, distinct run boundaries (where the state flips
    along the flat order, ``off`` first) and exact corrections (cells, states)."""
    bounds, fix_cells, fix_states = flat
    out = paint_runs(bounds, size, off, on)
    if len(fix_cells):
        out[fix_cells] = np.where(fix_states, on, off)
    return out


def paint_runs(bounds: IntArray, size: int, off: np.uint8, on: np.uint8) -> NDArray[np.uint8]:
    """A fresh flat array of ``size`` one-byte cells, ``off`` up to the first of the sorted
    ``bounds`` (in 0..size), then flipping between ``on`` and ``off`` at each (a value given
    twice flips twice, i.e. not at all: one run ending where the next begins): the one home for
    writing a mask given as runs (polygons here, a split's region in core.lines)."""
    if size <= _BYTE_RUNS_UP_TO:
        return _runs_by_bytes(bounds, size, off, on)
    return _runs_by_words(bounds, size, off, on)


def _runs_by_bytes(bounds: IntArray, size: int, off: np.uint8, on: np.uint8) -> NDArray[np.uint8]:
    """The runs by one np.repeat of bytes: a loop step per cell, but few numpy calls, the cheaper
    way for a small window."""
    edges = np.empty(len(bounds) + 2, dtype=np.int64)
    edges[0], edges[-1] = 0, size
    edges[1:-1] = bounds
    values = np.empty(len(bounds) + 1, dtype=np.uint8)
    values[0::2], values[1::2] = off, on
    return values.repeat(edges[1:] - edges[:-1])


def _runs_by_words(bounds: IntArray, size: int, off: np.uint8, on: np.uint8) -> NDArray[np.uint8]:
    """The runs written eight cells at a time: np.repeat of 8-byte words runs at memory speed,
    where repeating single bytes costs a loop step per cell. A word holding no boundary takes
    the state after the last boundary before it; each word holding one or more boundaries (a
    few per row of the mask) is then set byte by byte from the parity of the boundaries before
    it and a mask per boundary (its byte and those after it flip), combined by XOR."""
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
    return words.view(np.uint8)[:size]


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
    the column's crossings at or below the cell); every other cell is already right.

    This is the same computation as ``_column_pass`` followed by the row crossings, written out
    once with every step that only the rare ties need deferred to them: on a small window the
    cost is the count of numpy calls, not the cells."""
    uv = grid.grid_from_world(polygon)
    empty = (_NONE, _NONE, np.zeros(0, dtype=bool))
    if len(uv) < 2:
        return Window(0, 0, 0, 0), empty
    # Contiguous copies: the gathers below are 1-D, cheaper than indexing the (N, 2) array.
    u = np.ascontiguousarray(uv[:, 0])
    v = np.ascontiguousarray(uv[:, 1])
    xu = u - 0.5
    xv = v - 0.5
    cu = np.ceil(xu)
    cv = np.ceil(xv)
    # Column crossings, by the reference's expression term for term (see _column_pass).
    cedge, ccols, u_ext = _spans(cu, 0, grid.width)
    umin, umax = u_ext if u_ext is not None else (float(cu[0]), float(cu[0]))
    col0 = int(min(max(umin, 0.0), grid.width))
    col1 = max(int(min(umax, grid.width)), col0)
    if col1 <= col0 or len(cedge) == 0:
        vmin, vmax = float(_least(cv)), float(_greatest(cv))
        row0 = int(min(max(vmin, 0.0), grid.height))
        if col1 <= col0:
            return Window(row0, max(int(min(vmax, grid.height)), row0), col0, col1), empty
        return Window(row0, row0, col0, col1), empty
    prev = cedge - 1
    au, av = u[cedge], v[cedge]
    vcross = (v[prev] - av) * (ccols + 0.5 - au) / (u[prev] - au) + av
    xc = vcross - 0.5
    rows_f = np.ceil(xc)
    row0 = int(min(max(float(_least(rows_f)), 0.0), grid.height))
    row1 = int(max(min(float(_greatest(rows_f)), grid.height), row0))
    window = Window(row0, row1, col0, col1)
    if row1 <= row0:
        return window, empty
    bh, bw = row1 - row0, col1 - col0
    stride = grid.width if full else bw
    base = row0 * stride + col0 if full else 0

    # Row crossings: the runs.
    edge, rows, v_ext = _spans(cv, row0, row1)
    vmin, vmax = v_ext if v_ext is not None else (float(cv[0]), float(cv[0]))
    prev = edge - 1
    au, av = u[edge], v[edge]
    xs = (u[prev] - au) * (rows + 0.5 - av) / (v[prev] - av) + au - 0.5
    t = np.ceil(xs)
    keys = np.minimum(np.maximum(t, col0), col1).astype(np.int64)
    keys += rows * stride + (base - row0 * stride - col0)
    keys.sort()
    if len(keys) > 1 and bool(_any(keys[1:] == keys[:-1])):
        keys = _odd_multiplicity(keys)

    # Possible ties: a crossing within tol of a centre (ceil(x) - x is in [0, 1); the centre is
    # ceil(x) or ceil(x) - 1), or a vertex within tol of one in both directions.
    scale = 2.0 + max(-umin, umax, -vmin, vmax, grid.width, grid.height)
    tol = 1e-9 * scale
    d_row = t - xs
    near_row = np.abs(d_row - 0.5) >= 0.5 - tol
    d_col = rows_f - xc
    near_col = np.abs(d_col - 0.5) >= 0.5 - tol
    d_u = cu - xu
    near_u = np.abs(d_u - 0.5) >= 0.5 - tol
    if not (_any(near_row) or _any(near_col) or _any(near_u)):
        return window, (keys, _NONE, np.zeros(0, dtype=bool))
    k = near_row.nonzero()[0]
    cand_r = [rows[k], (rows_f[j := near_col.nonzero()[0]] - (d_col[j] > 0.5)).astype(np.int64)]
    cand_c = [(t[k] - (d_row[k] > 0.5)).astype(np.int64), ccols[j]]
    k = near_u.nonzero()[0]
    d_v = cv[k] - xv[k]
    both = np.abs(d_v - 0.5) >= 0.5 - tol
    k = k[both]
    cand_r.append((cv[k] - (d_v[both] > 0.5)).astype(np.int64))
    cand_c.append((cu[k] - (d_u[k] > 0.5)).astype(np.int64))
    cr, cc = np.concatenate(cand_r), np.concatenate(cand_c)
    ok = (cr >= row0) & (cr < row1) & (cc >= col0) & (cc < col1)
    cr, cc = cr[ok] - row0, cc[ok] - col0
    if len(cr) == 0:
        return window, (keys, _NONE, np.zeros(0, dtype=bool))
    # The column rule at those cells: parity of the column's crossings at or below the cell
    # (a crossing below the window flips the whole column, one above it nothing).
    rel = np.maximum(rows_f - row0, 0.0)
    keep = rel < bh
    col_keys = np.sort((ccols[keep] - col0) * (bh + 1) + rel[keep].astype(np.int64))
    below = np.searchsorted(col_keys, cc * (bh + 1) + cr, side="right") - np.searchsorted(
        col_keys, cc * (bh + 1), side="left"
    )
    return window, (keys, cr * stride + cc + base, (below & 1) == 1)
