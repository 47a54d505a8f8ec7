"""Merging borders into a map: the paper's M_virtual and M_posterior = max(M_prior, M_virtual).

One deliberate departure from the literal formula: M_virtual is 0 outside the kept-off cells and
max(-1, 0) = 0 would turn every unknown cell of the prior into free space. Here a cell the border
does not keep off keeps its prior value, unknown included; only kept-off cells are raised to the
border's value (an unknown kept-off cell becomes that value, since the border makes it occupied).

Every kind of border is merged through its ``KindSpec`` (core/kinds); disabled borders and kinds
that do not affect occupancy (speed zones) leave the posterior and the keepout mask unchanged.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from .grid import OccupancyGrid
from .kinds import TaughtBorder, spec_of


def border_cells(grid: OccupancyGrid, border: TaughtBorder) -> int:
    """Number of cells of ``grid`` the border's geometry covers (for a polygon: cell centres
    inside it); 0 means the border lies wholly off the map and fusion ignores it."""
    return spec_of(border).cell_count(grid, border)


def occupancy_borders(borders: Iterable[TaughtBorder]) -> list[TaughtBorder]:
    """The borders that change the occupancy posterior: enabled, of a kind that keeps cells off."""
    return [b for b in borders if b.enabled and spec_of(b).affects_occupancy]


def virtual_mask(grid: OccupancyGrid, borders: Iterable[TaughtBorder]) -> NDArray[np.bool_]:
    """Boolean mask (H, W): the union of the cells the borders keep off (M_virtual = 1)."""
    out = np.zeros(grid.shape, dtype=np.int8)
    for border in occupancy_borders(borders):
        spec_of(border).raise_into(out, grid, border, np.int8(1))
    return out.view(np.bool_)


def apply_border(prior: OccupancyGrid, border: TaughtBorder) -> OccupancyGrid:
    """The posterior of one border; ``prior`` is left untouched."""
    return apply_borders(prior, (border,))


def apply_borders(prior: OccupancyGrid, borders: Iterable[TaughtBorder]) -> OccupancyGrid:
    """The posterior of several borders (max-fusion commutes, so their order does not matter).
    A border with no cell on the map is ignored: it changes nothing."""
    out = prior.data.copy()
    for border in occupancy_borders(borders):
        spec_of(border).raise_into(out, prior, border, np.int8(border.value))
    return prior.with_data(out)
