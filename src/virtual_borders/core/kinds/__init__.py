"""Border kinds: the one place that knows which kinds of border exist.

A kind is a model class (a frozen dataclass with ``kind``, ``id``, ``value``, ``enabled`` …) plus a
``KindSpec`` that tells fusion which cells it keeps off, tells the registry how to write and read
it, and gives front ends layer-neutral drawing primitives. Fusion, the registry, the Nav2 export,
the ROS markers and the web page dispatch through ``spec_of``; a new kind is one module here
(its model and spec) plus its tests, and one entry in ``_kinds()``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ...errors import BorderError
from ..border import BorderFields
from ..geometry import FloatArray
from ..grid import OccupancyGrid

# What every border kind has in common (the registry's and the workspace's view of it): each
# kind's model subclasses ``BorderFields``.
TaughtBorder = BorderFields


@dataclass(frozen=True, eq=False)
class Drawing:
    """How to draw a border, in map-frame metres, without importing its kind.

    ``outlines``: polylines (N, 2) with a flag, True when closed. ``fills``: closed rings (N, 2)
    whose even-odd interior is the kind's area (kept off, or speed-limited for a zone). ``keep_off``:
    "inside" or "outside" (a polygon), "line" (a wall: the band of ``width`` around the line),
    "seed" (a split: the side of the line the seed lies on; the region needs the map, so it is not
    in ``fills``) or "none" (a speed zone keeps nothing off). ``seed``: the keep-off point when the
    kind has one. ``width``: the line width of a wall (m), else 0."""

    outlines: tuple[tuple[FloatArray, bool], ...]
    fills: tuple[FloatArray, ...]
    keep_off: str
    seed: FloatArray | None = None
    width: float = 0.0


class KindSpec(Protocol):
    """The operations every kind provides."""

    name: str
    # False for kinds that only feed another mask (e.g. speed zones): fusion leaves the
    # occupancy posterior and the keepout mask unchanged for them.
    affects_occupancy: bool

    def raise_into(self, out: NDArray[np.int8], grid: OccupancyGrid, border: Any, value: np.int8) -> None:
        """out = max(out, value) on the cells ``border`` keeps off, in place (``out`` has the grid's shape)."""
        ...

    def cell_count(self, grid: OccupancyGrid, border: Any) -> int:
        """Cells of ``grid`` the border's own geometry covers (0: wholly off the map)."""
        ...

    def drawing(self, border: Any) -> Drawing: ...

    def to_json(self, border: Any) -> dict[str, Any]:
        """The kind-specific keys of a registry entry (the common ones are written by the registry)."""
        ...

    def from_json(self, item: dict[str, Any], common: dict[str, Any]) -> Any:
        """Build the border from its registry entry; ``common`` holds the validated common fields
        (id, value, created, source, meta, enabled, label). Raises BorderError or ValueError."""
        ...

    def summary(self, border: Any) -> dict[str, Any]:
        """Listing columns: side (the ``Drawing.keep_off`` vocabulary), vertices, length_m, area_m2
        (None when it depends on the map) and detail (a short kind-specific description)."""
        ...


def _kinds() -> dict[str, KindSpec]:
    from .polygon import POLYGON
    from .split import SPLIT
    from .wall import WALL
    from .zone import ZONE

    return {k.name: k for k in (POLYGON, WALL, SPLIT, ZONE)}


def kind_names() -> tuple[str, ...]:
    return tuple(_kinds())


def spec(name: str) -> KindSpec:
    """The spec of the kind called ``name``; BorderError listing the known kinds otherwise."""
    kinds = _kinds()
    try:
        return kinds[name]
    except (KeyError, TypeError):
        raise BorderError(f"border kind: expected one of {', '.join(kinds)}, got {name!r}") from None


def spec_of(border: TaughtBorder) -> KindSpec:
    return spec(border.kind)
