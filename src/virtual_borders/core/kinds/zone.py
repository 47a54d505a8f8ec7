"""The ``zone`` kind: a polygon where the robot must drive slower (a Nav2 speed filter zone).

A zone keeps nothing off: ``affects_occupancy`` is False, so fusion leaves the occupancy posterior
and the keepout mask unchanged, and the zone only feeds the speed filter mask
(``io/speedmask.py``). A speed limit is not an obstacle: the planner must still be free to route
through the zone, which it would not be if the zone's cells were raised in the costmap's
occupancy. Zone cells are the cells whose centre lies inside the polygon (the polygon rule).

The speed limit vocabulary (``SpeedLimit``: percent of the robot's maximum speed or m/s) lives
here, so the core model can hold it; the mask encoding is io/speedmask.py's.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from enum import Enum
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from ...errors import BorderError
from ..border import MIN_AREA_M2, BorderFields
from ..geometry import FloatArray, distinct_vertices, perimeter, signed_area
from ..grid import OccupancyGrid
from ..raster import rasterize, rasterize_window
from . import Drawing, TaughtBorder
from .common import frozen_points

_LIMIT = re.compile(r"\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*(%|m/s)\s*")


class SpeedUnit(Enum):
    PERCENT = "%"
    MPS = "m/s"


@dataclass(frozen=True)
class SpeedLimit:
    """A speed limit: ``value`` percent of the robot's maximum speed, or ``value`` m/s."""

    value: float
    unit: SpeedUnit

    def __post_init__(self) -> None:
        v = self.value
        if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise BorderError(f"speed limit: expected a number > 0, got {v!r}")
        if self.unit is SpeedUnit.PERCENT and v > 100:
            raise BorderError(f"speed limit: expected a percentage in (0, 100], got {v:g}%")

    @classmethod
    def parse(cls, text: str) -> SpeedLimit:
        """'30%' or '0.3m/s' (spaces allowed)."""
        m = _LIMIT.fullmatch(text) if isinstance(text, str) else None
        if m is None:
            raise BorderError(f"speed limit: expected a percentage such as 30% or a speed such as 0.3m/s, got {text!r}")
        return cls(float(m.group(1)), SpeedUnit(m.group(2)))

    def __str__(self) -> str:
        return f"{self.value:g}{self.unit.value}"


@dataclass(frozen=True, eq=False)
class Zone(BorderFields):
    """A speed zone: ``polygon`` (N >= 3, 2) metres, map frame, implicitly closed, and its
    ``limit``. ``value`` is kept for the common border fields but unused (a zone keeps nothing off)."""

    polygon: FloatArray
    limit: SpeedLimit

    kind: ClassVar[str] = "zone"

    def __post_init__(self) -> None:
        who = f"zone {self.id or '?'}"
        poly = np.array(distinct_vertices(frozen_points(self.polygon, f"{who} polygon", 3)))
        if len(np.unique(poly, axis=0)) < 3 or abs(signed_area(poly)) < MIN_AREA_M2:
            raise BorderError(f"{who} polygon: expected at least 3 distinct points enclosing a non-zero area")
        poly.flags.writeable = False
        object.__setattr__(self, "polygon", poly)
        if not isinstance(self.limit, SpeedLimit):
            raise BorderError(f"{who} limit: expected a SpeedLimit such as 30% or 0.3m/s, got {self.limit!r}")
        self._check_fields("zone")

    @property
    def length(self) -> float:
        return perimeter(self.polygon)

    @property
    def area(self) -> float:
        return abs(signed_area(self.polygon))

    def cells(self, grid: OccupancyGrid) -> NDArray[np.bool_]:
        """The zone's cells on ``grid`` (centres inside the polygon)."""
        return rasterize(self.polygon, grid)


def speed_zones(grid: OccupancyGrid, borders: Iterable[TaughtBorder]) -> list[tuple[NDArray[np.bool_], SpeedLimit]]:
    """(cells, limit) of every enabled zone among ``borders``, oldest first: the input of
    ``io.speedmask.speed_mask``."""
    return [(b.cells(grid), b.limit) for b in borders if isinstance(b, Zone) and b.enabled]


class ZoneKind:
    name = "zone"
    # Speed zones limit speed, they keep nothing off (see the module docstring).
    affects_occupancy = False

    def raise_into(self, out: NDArray[np.int8], grid: OccupancyGrid, border: Zone, value: np.int8) -> None:
        """Raises the zone's cells (fusion never calls it: the kind does not affect occupancy; a
        front end may, to draw the zone over a map)."""
        np.maximum(out, value, out=out, where=border.cells(grid))

    def cell_count(self, grid: OccupancyGrid, border: Zone) -> int:
        window, sub = rasterize_window(border.polygon, grid)
        return 0 if window.empty else int(np.count_nonzero(sub))

    def drawing(self, border: Zone) -> Drawing:
        ring = np.asarray(border.polygon, dtype=np.float64)
        return Drawing(((ring, True),), (ring,), "none")

    def to_json(self, border: Zone) -> dict[str, Any]:
        return {
            "speed_limit": str(border.limit),
            "polygon": [[float(x), float(y)] for x, y in border.polygon],
        }

    def from_json(self, item: dict[str, Any], common: dict[str, Any]) -> Zone:
        for key in ("polygon", "speed_limit"):
            if key not in item:
                raise ValueError(f"missing key {key!r}")
        try:
            limit = SpeedLimit.parse(item["speed_limit"])
        except BorderError as exc:
            raise ValueError(f"speed_limit: {str(exc).removeprefix('speed limit: ')}") from None
        return Zone(np.asarray(item["polygon"], dtype=np.float64), limit, **common)

    def summary(self, border: Zone) -> dict[str, Any]:
        return {
            "side": "inside",
            "vertices": len(border.polygon),
            "length_m": round(border.length, 3),
            "area_m2": round(border.area, 3),
            "detail": f"speed limit {border.limit}",
            "speed_limit": str(border.limit),
        }


ZONE = ZoneKind()
