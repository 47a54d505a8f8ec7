"""The ``split`` kind: an open line across a room, and a seed on the side to keep off.

Kept-off cells: the region reachable from the seed over free cells of the grid (known, below the
occupied threshold) without entering the line's cells, moving 4-connected
(``core.lines.split_region``; the connectivity rule is explained there). The line cells
themselves are not kept off, they are the boundary. The region depends on the grid, so it is
computed at fusion time from the grid fusion is given; a region that leaks round an end of the
line or reaches the map's edge is a BorderError, so nothing is written.

The line's ends are extended to the walls when the split is made (``make_split``): a person
cannot stop the cube exactly on a wall. The stored ``polyline`` is the extended line.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import BorderError
from ..border import BorderFields
from ..geometry import FloatArray, perimeter
from ..grid import OccupancyGrid
from ..lines import Extension, extend_ends, split_region
from . import Drawing
from .common import (
    DEFAULT_EXTEND_M,
    describe_extension,
    drawn_part,
    extension_from_json,
    extension_to_json,
    frozen_point,
    frozen_points,
)


@dataclass(frozen=True, eq=False)
class Split(BorderFields):
    """A line splitting a room. ``polyline`` (N >= 2, 2) metres, map frame (ends already extended),
    ``seed`` (2,) a point on the side to keep off; ``extend_max_m``/``extension`` as for a wall."""

    polyline: FloatArray
    seed: FloatArray
    extend_max_m: float | None = None
    extension: Extension | None = None

    kind: ClassVar[str] = "split"

    def __post_init__(self) -> None:
        who = f"split {self.id or '?'}"
        object.__setattr__(self, "polyline", frozen_points(self.polyline, f"{who} polyline", 2))
        object.__setattr__(self, "seed", frozen_point(self.seed, f"{who} seed"))
        if (self.extend_max_m is None) != (self.extension is None):
            raise BorderError(f"{who} extension: give both the maximum and the result, or neither")
        self._check_fields("split")

    @property
    def drawn(self) -> FloatArray:
        return drawn_part(self.polyline, self.extension)

    @property
    def length(self) -> float:
        return perimeter(self.polyline, closed=False)

    def region(self, grid: OccupancyGrid) -> NDArray[np.bool_]:
        """The kept-off cells on ``grid`` (BorderError if the line does not split it; the message
        names an end that found no wall)."""
        try:
            return split_region(grid, self.polyline, self.seed)
        except BorderError as exc:
            hint = ""
            if self.extension is not None and "leaks" in str(exc):
                missing = [n for n, v in (("start", self.extension.start), ("end", self.extension.end)) if v is None]
                if missing:
                    hint = (f" (the line's {' and '.join(missing)} found no occupied cell within "
                            f"{self.extend_max_m:g} m)")
            raise BorderError(f"{exc}{hint}") from None


def make_split(
    grid: OccupancyGrid,
    polyline: ArrayLike,
    seed: ArrayLike,
    extend_m: float = DEFAULT_EXTEND_M,
    **common: Any,
) -> Split:
    """A split on ``grid``: the line's ends extended to the first occupied cell within
    ``extend_m`` (0: as drawn), the region checked (BorderError if it leaks or reaches the edge)."""
    line = frozen_points(polyline, "split line", 2)
    extended, how = extend_ends(grid, line, extend_m)
    split = Split(extended, frozen_point(seed, "split seed"), float(extend_m), how, **common)
    split.region(grid)
    return split


class SplitKind:
    name = "split"
    affects_occupancy = True

    def raise_into(self, out: NDArray[np.int8], grid: OccupancyGrid, border: Split, value: np.int8) -> None:
        np.maximum(out, value, out=out, where=border.region(grid))

    def cell_count(self, grid: OccupancyGrid, border: Split) -> int:
        return int(np.count_nonzero(border.region(grid)))

    def drawing(self, border: Split) -> Drawing:
        line = np.asarray(border.polyline, dtype=np.float64)
        return Drawing(((line, False),), (), "seed", np.asarray(border.seed, dtype=np.float64))

    def to_json(self, border: Split) -> dict[str, Any]:
        doc: dict[str, Any] = {
            "seed": [float(v) for v in border.seed],
            "polyline": [[float(x), float(y)] for x, y in border.polyline],
        }
        ext = extension_to_json(border.extend_max_m, border.extension)
        if ext is not None:
            doc["extend"] = ext
        return doc

    def from_json(self, item: dict[str, Any], common: dict[str, Any]) -> Split:
        for key in ("polyline", "seed"):
            if key not in item:
                raise ValueError(f"missing key {key!r}")
        max_m, ext = extension_from_json(item.get("extend"))
        return Split(np.asarray(item["polyline"], dtype=np.float64), np.asarray(item["seed"], dtype=np.float64),
                     max_m, ext, **common)

    def summary(self, border: Split) -> dict[str, Any]:
        ext = describe_extension(border.extend_max_m, border.extension)
        sx, sy = (float(v) for v in border.seed)
        return {
            "side": "seed",
            "vertices": len(border.polyline),
            "length_m": round(border.length, 3),
            "area_m2": None,  # the region's area depends on the map
            "detail": f"side of ({sx:.2f}, {sy:.2f})" + (f", {ext}" if ext else ""),
        }


SPLIT = SplitKind()
