"""Merging borders into a map: the paper's M_virtual and M_posterior = max(M_prior, M_virtual).

One deliberate departure from the literal formula: M_virtual is 0 outside the kept-off cells and
max(-1, 0) = 0 would turn every unknown cell of the prior into free space. Here a cell the border
does not keep off keeps its prior value, unknown included; only kept-off cells are raised to the
border's value (an unknown kept-off cell becomes that value, since the border makes it occupied).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from .border import Border, KeepOffSide
from .grid import UNKNOWN, OccupancyGrid
from .raster import Window, crossing_toggles, fill_window, rasterize_window


def border_cells(grid: OccupancyGrid, border: Border) -> int:
    """Number of cells of ``grid`` whose centres lie inside the border polygon; 0 means the
    border lies wholly off the map and fusion ignores it."""
    window, sub = rasterize_window(border.polygon, grid)
    return 0 if window.empty else int(np.count_nonzero(sub))


def virtual_mask(grid: OccupancyGrid, borders: Iterable[Border]) -> NDArray[np.bool_]:
    """Boolean mask (H, W): the union of the cells the borders keep off (M_virtual = 1)."""
    out = np.zeros(grid.shape, dtype=np.int8)
    for border in borders:
        _raise_kept_off(out, grid, border, np.int8(1))
    return out.view(np.bool_)


def apply_border(prior: OccupancyGrid, border: Border) -> OccupancyGrid:
    """The posterior of one border; ``prior`` is left untouched."""
    return apply_borders(prior, (border,))


def apply_borders(prior: OccupancyGrid, borders: Iterable[Border]) -> OccupancyGrid:
    """The posterior of several borders (max-fusion commutes, so their order does not matter).
    A border with no cell centre on the map is ignored: it changes nothing."""
    out = prior.data.copy()
    for border in borders:
        _raise_kept_off(out, prior, border, np.int8(border.value))
    return prior.with_data(out)


def _raise_kept_off(out: NDArray[np.int8], grid: OccupancyGrid, border: Border, value: np.int8) -> None:
    """out = max(out, value) on the cells ``border`` keeps off, in place."""
    window, toggles = crossing_toggles(border.polygon, grid)
    if window.empty or len(toggles) == 0:
        return
    # The window holds ``value`` on kept-off cells and UNKNOWN (-1, below every valid cell value)
    # elsewhere, so one plain np.maximum merges it: cheaper than a masked maximum or copyto.
    keep_off = np.int8(UNKNOWN)
    if border.side is KeepOffSide.INSIDE:
        layer = fill_window(window, toggles, keep_off, value)
    else:
        layer = fill_window(window, toggles, value, keep_off)
        _raise_outside_window(out, window, value)
    view = out[window.slices]
    np.maximum(view, layer, out=view)


def _raise_outside_window(out: NDArray[np.int8], window: Window, value: np.int8) -> None:
    """max(out, value) on every cell outside ``window`` (four bands around it)."""
    bands = (
        out[: window.row0, :],
        out[window.row1 :, :],
        out[window.row0 : window.row1, : window.col0],
        out[window.row0 : window.row1, window.col1 :],
    )
    for band in bands:
        if band.size:
            np.maximum(band, value, out=band)
