"""The ``wall`` kind: an open polyline with a width, an "invisible wall" the robot must not cross.

Kept-off cells: those whose centre lies within ``width / 2`` of the line (``core.lines.wall_cells``,
exact). Optionally each end was extended, when the wall was made, along its direction to the
first occupied cell of the prior within a maximum distance, so a wall drawn across a doorway
really closes it; the stored ``polyline`` is the extended one and ``extension`` says by how much
(the drawn line is ``drawn``). Storing the result, not re-extending at every fusion, keeps a
wall where the person saw it even if the prior is re-mapped.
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
from ..lines import Extension, extend_ends, wall_cells, wall_index_chunks
from . import Drawing
from .common import (
    describe_extension,
    drawn_part,
    extension_from_json,
    extension_to_json,
    frozen_points,
)

DEFAULT_WALL_WIDTH_M = 0.1


@dataclass(frozen=True, eq=False)
class Wall(BorderFields):
    """A virtual wall. ``polyline`` (N >= 2, 2) metres, map frame (ends already extended);
    ``width`` metres; ``extend_max_m`` the extension asked for (None: none) and ``extension`` what
    it found per end (None for an end that found no occupied cell)."""

    polyline: FloatArray
    width: float = DEFAULT_WALL_WIDTH_M
    extend_max_m: float | None = None
    extension: Extension | None = None

    kind: ClassVar[str] = "wall"

    def __post_init__(self) -> None:
        who = f"wall {self.id or '?'}"
        object.__setattr__(self, "polyline", frozen_points(self.polyline, f"{who} polyline", 2))
        w = self.width
        if isinstance(w, bool) or not isinstance(w, (int, float, np.floating)) or not (np.isfinite(w) and w > 0):
            raise BorderError(f"{who} width: expected a width > 0 m, got {w!r}")
        object.__setattr__(self, "width", float(w))
        if (self.extend_max_m is None) != (self.extension is None):
            raise BorderError(f"{who} extension: give both the maximum and the result, or neither")
        self._check_fields("wall")

    @property
    def drawn(self) -> FloatArray:
        """The line as drawn, without the extended ends."""
        return drawn_part(self.polyline, self.extension)

    @property
    def length(self) -> float:
        return perimeter(self.polyline, closed=False)


def make_wall(
    grid: OccupancyGrid,
    polyline: ArrayLike,
    width: float = DEFAULT_WALL_WIDTH_M,
    extend_m: float | None = None,
    **common: Any,
) -> Wall:
    """A wall on ``grid``; with ``extend_m`` each end is first extended to the first occupied cell
    of ``grid`` within that distance (``core.lines.extend_ends``)."""
    line = frozen_points(polyline, "wall polyline", 2)
    if extend_m is None:
        return Wall(line, width, **common)
    extended, how = extend_ends(grid, line, extend_m)
    return Wall(extended, width, float(extend_m), how, **common)


class WallKind:
    name = "wall"
    affects_occupancy = True

    def raise_into(self, out: NDArray[np.int8], grid: OccupancyGrid, border: Wall, value: np.int8) -> None:
        # Through the wall's cell indices, not a full-map mask: the cost follows the wall's area.
        for rows, cols in wall_index_chunks(grid, border.polyline, border.width):
            out[rows, cols] = np.maximum(out[rows, cols], value)

    def cell_count(self, grid: OccupancyGrid, border: Wall) -> int:
        return int(np.count_nonzero(wall_cells(grid, border.polyline, border.width)))

    def drawing(self, border: Wall) -> Drawing:
        line = np.asarray(border.polyline, dtype=np.float64)
        return Drawing(((line, False),), (), "line", None, border.width)

    def to_json(self, border: Wall) -> dict[str, Any]:
        doc: dict[str, Any] = {
            "width": border.width,
            "polyline": [[float(x), float(y)] for x, y in border.polyline],
        }
        ext = extension_to_json(border.extend_max_m, border.extension)
        if ext is not None:
            doc["extend"] = ext
        return doc

    def from_json(self, item: dict[str, Any], common: dict[str, Any]) -> Wall:
        if "polyline" not in item:
            raise ValueError("missing key 'polyline'")
        width = item.get("width", DEFAULT_WALL_WIDTH_M)
        if isinstance(width, bool) or not isinstance(width, (int, float)):
            raise ValueError(f"width: expected a width > 0 m, got {width!r}")
        max_m, ext = extension_from_json(item.get("extend"))
        return Wall(np.asarray(item["polyline"], dtype=np.float64), float(width), max_m, ext, **common)

    def summary(self, border: Wall) -> dict[str, Any]:
        ext = describe_extension(border.extend_max_m, border.extension)
        return {
            "side": "line",
            "vertices": len(border.polyline),
            "length_m": round(border.length, 3),
            "area_m2": round(border.length * border.width, 3),
            "detail": f"width {border.width:g} m" + (f", {ext}" if ext else ""),
        }


WALL = WallKind()
