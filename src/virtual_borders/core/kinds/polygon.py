"""The ``polygon`` kind: a closed border and a seed; the side of it the seed lies on is kept off
(the paper's border). The model is ``core.border.Border``; this module is its kind spec."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..border import Border, KeepOffSide
from ..grid import UNKNOWN, OccupancyGrid
from ..raster import Window, fill_polygon_window, rasterize_window
from . import Drawing


class PolygonKind:
    name = "polygon"
    affects_occupancy = True

    def raise_into(self, out: NDArray[np.int8], grid: OccupancyGrid, border: Border, value: np.int8) -> None:
        # The window holds ``value`` on kept-off cells and UNKNOWN (-1, below every valid cell
        # value) elsewhere, so one plain np.maximum merges it: cheaper than a masked maximum.
        keep_off = np.int8(UNKNOWN)
        if border.side is KeepOffSide.INSIDE:
            window, layer = fill_polygon_window(border.polygon, grid, keep_off, value)
        else:
            window, layer = fill_polygon_window(border.polygon, grid, value, keep_off)
        if window.empty:
            return  # no cell centre inside: the border changes nothing (callers refuse it first)
        if border.side is KeepOffSide.OUTSIDE:
            if not np.any(layer == keep_off):
                return  # no cell centre inside: ignored, as a keep-off area would be
            _raise_outside_window(out, window, value)
        view = out[window.slices]
        np.maximum(view, layer, out=view)

    def cell_count(self, grid: OccupancyGrid, border: Border) -> int:
        window, sub = rasterize_window(border.polygon, grid)
        return 0 if window.empty else int(np.count_nonzero(sub))

    def drawing(self, border: Border) -> Drawing:
        ring = np.asarray(border.polygon, dtype=np.float64)
        return Drawing(((ring, True),), (ring,), border.side.value, np.asarray(border.seed, dtype=np.float64))

    def to_json(self, border: Border) -> dict[str, Any]:
        return {
            "side": border.side.value,
            "seed": [float(v) for v in border.seed],
            "polygon": [[float(x), float(y)] for x, y in border.polygon],
        }

    def from_json(self, item: dict[str, Any], common: dict[str, Any]) -> Border:
        for key in ("polygon", "seed"):
            if key not in item:
                raise ValueError(f"missing key {key!r}")
        border = Border(
            polygon=np.asarray(item["polygon"], dtype=np.float64),
            seed=np.asarray(item["seed"], dtype=np.float64),
            **common,
        )
        side = item.get("side")
        if side is not None and side != border.side.value:
            raise ValueError(f"side: expected {border.side.value!r} (from the seed), got {side!r}")
        return border

    def summary(self, border: Border) -> dict[str, Any]:
        return {
            "side": border.side.value,
            "vertices": len(border.polygon),
            "length_m": round(border.length, 3),
            "area_m2": round(border.area, 3),
            "detail": f"seed ({border.seed[0]:.2f}, {border.seed[1]:.2f})",
        }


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


POLYGON = PolygonKind()
