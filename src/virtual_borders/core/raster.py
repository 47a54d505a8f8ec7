"""Exact polygon rasterization: a cell is inside iff its centre is inside the polygon (even-odd).

The test is PNPOLY's, applied column by column. The polygon is moved into the grid's continuous
cell frame (``OccupancyGrid.grid_from_world``), where cell (ix, iy) has its centre at
(ix + 0.5, iy + 0.5). For every cell column the vertical line u = ix + 0.5 meets the edges it
crosses (half-open rule: an edge crosses when exactly one end lies strictly right of the line) at
heights v_k; a centre is inside iff an odd number of the v_k lie above it. Each crossing
therefore toggles the inside state of every cell above it, so a cumulative XOR down each column
of a toggle image gives the mask. The work is proportional to the number of crossings plus one
pass over the polygon's bounding box, and the accumulation runs along axis 0, where numpy
processes whole contiguous rows at a time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .grid import OccupancyGrid

BoolArray = NDArray[np.bool_]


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
    mask = np.zeros(grid.shape, dtype=bool)
    window, sub = rasterize_window(polygon, grid)
    if not window.empty:
        mask[window.slices] = sub
    return mask


def rasterize_window(polygon: ArrayLike, grid: OccupancyGrid) -> tuple[Window, BoolArray]:
    """The polygon's mask restricted to its bounding box within the grid: (window, mask of the
    window's shape). Fusion works on this window only, so a small border on a large map costs
    little more than the border itself."""
    window, toggles = crossing_toggles(polygon, grid)
    return window, fill_window(window, toggles, np.bool_(False), np.bool_(True))


def cell_centre_bounds(lo: float, hi: float, n: int) -> tuple[int, int]:
    """Index range [i0, i1) of the cells 0..n-1 whose centres i + 0.5 lie in [lo, hi)."""
    i0 = max(0, int(np.ceil(lo - 0.5)))
    i1 = min(n, int(np.ceil(hi - 0.5)))
    return i0, max(i0, i1)


def crossing_toggles(polygon: ArrayLike, grid: OccupancyGrid) -> tuple[Window, NDArray[np.int64]]:
    """The polygon's bounding window on the grid and the flat indices (row * window width + col,
    window-relative) of the cells where the inside state flips when walking up each column."""
    # Vertices are used as given: a repeated vertex makes a zero-length edge, which crosses no
    # column, so it changes nothing here nor in the per-point test; removing it first would make
    # a degenerate (two-point) polygon differ from that test where float rounding lets its two
    # opposite edges cross a column at slightly different heights.
    uv = grid.grid_from_world(polygon)
    nothing = np.zeros(0, dtype=np.int64)
    if len(uv) < 2:
        return Window(0, 0, 0, 0), nothing
    u, v = uv[:, 0], uv[:, 1]
    # A centre on the top or right boundary is outside under the half-open rule, so the bounding
    # box is [min, max) in centres, which cell_centre_bounds computes.
    col0, col1 = cell_centre_bounds(float(u.min()), float(u.max()), grid.width)
    row0, row1 = cell_centre_bounds(float(v.min()), float(v.max()), grid.height)
    window = Window(row0, row1, col0, col1)
    if window.empty:
        return window, nothing

    au, av = u, v
    bu, bv = np.roll(u, 1), np.roll(v, 1)
    # Columns whose centre line the edge crosses: (au > c) != (bu > c)  <=>  min <= c < max.
    lo = np.minimum(au, bu)
    hi = np.maximum(au, bu)
    c_start = np.maximum(np.ceil(lo - 0.5), col0).astype(np.int64)
    c_end = np.minimum(np.ceil(hi - 0.5), col1).astype(np.int64)
    counts = np.maximum(c_end - c_start, 0)
    total = int(counts.sum())
    if total == 0:
        return window, nothing
    bh, bw = row1 - row0, col1 - col0
    edge = np.repeat(np.arange(len(u)), counts)
    first = np.repeat(np.cumsum(counts) - counts, counts)
    cols = np.repeat(c_start, counts) + (np.arange(total) - first)
    uc = cols + 0.5
    eau, eav, ebu, ebv = au[edge], av[edge], bu[edge], bv[edge]
    # The same expression, term for term, as the per-point reference (PNPOLY with axes swapped),
    # so that centres lying exactly on an edge are decided identically.
    vcross = (ebv - eav) * (uc - eau) / (ebu - eau) + eav
    # A centre v = iy + 0.5 is above the crossing iff iy >= ceil(vcross - 0.5); such a crossing
    # flips the parity of every centre from that row upwards.
    rows = np.maximum(np.ceil(vcross - 0.5) - row0, 0).astype(np.int64)
    keep = rows < bh
    flat = rows[keep] * bw + (cols[keep] - col0)
    # Two crossings at the same cell cancel; only odd multiplicities toggle.
    flat.sort()
    if len(flat) == 0:
        return window, nothing
    starts = np.concatenate([[0], np.flatnonzero(np.diff(flat)) + 1])
    mult = np.diff(np.concatenate([starts, [len(flat)]]))
    return window, flat[starts[mult % 2 == 1]]


def fill_window(
    window: Window, toggles: NDArray[np.int64], outside: np.generic, inside: np.generic
) -> NDArray[Any]:
    """The window's cells filled with ``inside`` where the centre is inside the polygon and
    ``outside`` elsewhere (both of one numpy scalar type), from ``crossing_toggles``.

    Cells hold ``outside ^ inside`` at toggles, then a running XOR up each column turns that into
    exactly the two values. numpy's ``xor.accumulate`` along axis 0 is not vectorised (about 20x
    slower than this), so the running XOR is a loop over rows, each row one vectorised XOR done
    on 64-bit words of a row padded to a multiple of 8 bytes.
    """
    bh, bw = window.row1 - window.row0, window.col1 - window.col0
    dtype = np.asarray(outside).dtype
    if bh <= 0 or bw <= 0:
        return np.zeros((max(bh, 0), max(bw, 0)), dtype=dtype)
    off = np.asarray(outside).view(np.uint8) if dtype.itemsize == 1 else None
    on = np.asarray(inside).view(np.uint8) if dtype.itemsize == 1 else None
    if off is None or on is None:
        raise TypeError(f"fill_window: expected one-byte values, got {dtype}")
    flip = np.uint8(off ^ on)
    pad = -bw % 8
    cells = np.zeros((bh, bw + pad), dtype=np.uint8)
    if len(toggles):
        rows, cols = np.divmod(toggles, bw)
        cells[rows, cols] = flip
    cells[0] ^= np.uint8(off)
    words = cells.view(np.uint64)
    for i in range(1, bh):
        np.bitwise_xor(words[i], words[i - 1], out=words[i])
    return cells[:, :bw].view(dtype)
