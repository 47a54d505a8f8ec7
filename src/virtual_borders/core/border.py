"""The border model: a taught polygon, its seed point (the paper's keep-off indicator P) and value."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, ClassVar, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from ..checks import MAX_COORDINATE_M, show
from ..errors import BorderError
from .geometry import (
    FloatArray,
    distance_to_polyline,
    distinct_vertices,
    perimeter,
    point_in_polygon,
    self_intersections,
    signed_area,
)
from .grid import OCCUPIED, OccupancyGrid

# Areas below this are a recording that never left the spot, not a border (m²).
MIN_AREA_M2 = 1e-6


_B = TypeVar("_B", bound="BorderFields")


@dataclass(frozen=True, eq=False, kw_only=True)
class BorderFields:
    """The fields every border kind has, after its own (by keyword only): ``value`` the
    occupancy written into the kept-off cells (100 = lethal); ``created`` seconds since the epoch
    (given by the caller, the core reads no clock); ``source`` a free label such as "markers" or
    "cli"; ``meta`` free data; ``enabled`` (a disabled border stays in the registry but keeps
    nothing off); ``label`` a name for people."""

    kind: ClassVar[str]
    value: int = OCCUPIED
    id: str = ""
    created: float = 0.0
    source: str = ""
    meta: dict[str, Any] = field(default_factory=dict)
    enabled: bool = True
    label: str = ""

    def _check_fields(self, kind: str) -> None:
        """Check the common fields, one way for every kind, and normalise ``value`` to an int."""
        who = f"{kind} {self.id or '?'}"
        value = self.value
        if isinstance(value, (bool, np.bool_)) or not (isinstance(value, (int, np.integer)) and 1 <= int(value) <= 100):
            raise BorderError(f"{who} value: expected an integer in 1..100, got {show(value)}")
        if not isinstance(self.enabled, bool):
            raise BorderError(f"{who} enabled: expected true or false, got {self.enabled!r}")
        if not isinstance(self.label, str):
            raise BorderError(f"{who} label: expected a string, got {self.label!r}")
        object.__setattr__(self, "value", int(value))

    def replace(self: _B, **changes: Any) -> _B:
        """A copy with some fields changed, checked again like a new one; the copy's ``meta`` is
        its own, not shared with the original."""
        return dataclasses.replace(self, **{"meta": dict(self.meta), **changes})


class KeepOffSide(Enum):
    """Which side of the border the robot keeps off: a keep-off area or a working area."""

    INSIDE = "inside"
    OUTSIDE = "outside"


@dataclass(frozen=True, eq=False)
class Border(BorderFields):
    """One taught virtual border.

    ``polygon`` (N, 2) metres in the map frame, implicitly closed; ``seed`` (2,) the keep-off point P;
    and the common fields (``BorderFields``).
    """

    polygon: FloatArray
    seed: FloatArray

    # The registry's name of this border kind (see core/kinds.py).
    kind: ClassVar[str] = "polygon"

    def __post_init__(self) -> None:
        try:
            poly = np.array(self.polygon, dtype=np.float64)
            seed = np.array(self.seed, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise BorderError(f"border {self.id or '?'}: polygon and seed must be numbers ({exc})") from None
        if poly.ndim != 2 or poly.shape[1] != 2:
            raise BorderError(f"border {self.id or '?'} polygon: expected shape (N, 2), got {poly.shape}")
        if seed.shape != (2,):
            raise BorderError(f"border {self.id or '?'} seed: expected 2 numbers, got {seed.shape[0]}")
        name = f"border {self.id or '?'}"
        check_coordinates(poly, f"{name} polygon")
        check_coordinates(seed.reshape(1, 2), f"{name} seed")
        poly = distinct_vertices(poly)
        n = len(np.unique(poly, axis=0))
        if n < 3:
            raise BorderError(f"{name} polygon: expected at least 3 distinct points, got {n}")
        area = signed_area(poly)
        if abs(area) < MIN_AREA_M2:
            # A bow-tie's lobes cancel in the signed area: say what is really wrong with it.
            # (Points all on one line fold back onto themselves too; "no area" says that better.)
            collinear = np.linalg.matrix_rank(poly - poly[0], tol=1e-9 * float(np.ptp(poly)) + 1e-300) < 2
            crossing = [] if collinear else self_intersections(poly, limit=1)
            if crossing:
                raise BorderError(f"{name} polygon: {_crossing_text(crossing[0])}; expected a simple polygon")
            raise BorderError(f"{name} polygon: expected a non-zero area, got {area:.3g} m²")
        self._check_fields("border")
        poly.flags.writeable = False
        seed.flags.writeable = False
        object.__setattr__(self, "polygon", poly)
        object.__setattr__(self, "seed", seed)
        inside = point_in_polygon(seed, poly)
        object.__setattr__(self, "_side", KeepOffSide.INSIDE if inside else KeepOffSide.OUTSIDE)

    @property
    def side(self) -> KeepOffSide:
        """The paper's rule: the kept-off side is the side of the border the seed lies on."""
        side: KeepOffSide = self.__dict__["_side"]
        return side

    @property
    def length(self) -> float:
        """Perimeter of the closed border in metres."""
        return perimeter(self.polygon)

    @property
    def area(self) -> float:
        return abs(signed_area(self.polygon))

    @classmethod
    def with_side(
        cls, polygon: ArrayLike, side: KeepOffSide, **kwargs: Any
    ) -> Border:
        """A border whose seed is chosen to give ``side``: a point inside, or one just outside the bbox."""
        poly = distinct_vertices(np.asarray(polygon, dtype=np.float64))
        check_coordinates(poly, f"border {kwargs.get('id') or '?'} polygon")  # before the bbox arithmetic
        if side is KeepOffSide.INSIDE:
            seed = interior_point(poly)
        else:
            lo = poly.min(axis=0)
            span = float(np.max(poly.max(axis=0) - lo))
            seed = lo - max(1e-3, 0.01 * span)
        return cls(polygon=poly, seed=seed, **kwargs)


def check_coordinates(points: FloatArray, what: str) -> None:
    """Refuse non-finite coordinates and any beyond ±MAX_COORDINATE_M, before arithmetic on them
    can overflow (1e300² is inf; float -> cell index of 1e308 raises OverflowError)."""
    finite = np.isfinite(points)
    if not finite.all():
        k = int(np.flatnonzero(~finite.all(axis=1))[0])
        raise BorderError(f"{what}: expected finite numbers, got point {k} = {show(points[k].tolist())}")
    big = np.abs(points) > MAX_COORDINATE_M
    if big.any():
        k = int(np.flatnonzero(big.any(axis=1))[0])
        raise BorderError(
            f"{what}: expected coordinates within ±{MAX_COORDINATE_M:g} m, got point {k} = {show(points[k].tolist())}"
        )


def check_simple(polygon: ArrayLike, what: str = "polygon") -> FloatArray:
    """The polygon's distinct vertices if it is simple (no edge touches or crosses another);
    else BorderError naming the first crossing: which edges, and where."""
    p = distinct_vertices(np.asarray(polygon, dtype=np.float64))
    crossing = self_intersections(p, limit=1)
    if crossing:
        raise BorderError(f"{what}: {_crossing_text(crossing[0])}; expected a simple polygon")
    return p


def _crossing_text(crossing: tuple[int, int, tuple[float, float]]) -> str:
    i, j, (x, y) = crossing
    return f"self-intersecting: segments {i} and {j} (from vertex {i} and from vertex {j}) meet at ({x:.6g}, {y:.6g})"


def interior_point(polygon: ArrayLike) -> FloatArray:
    """A point strictly inside the (even-odd) polygon: the midpoint of the widest interior span
    of a horizontal line through the middle of the polygon's vertical extent."""
    p = distinct_vertices(polygon)
    if len(p) < 3:
        raise BorderError("polygon: expected at least 3 distinct points")
    ys = np.unique(p[:, 1])
    # Scan lines halfway between vertex heights never pass through a vertex.
    mids = (ys[:-1] + ys[1:]) / 2.0
    order = np.argsort(np.abs(mids - (ys[0] + ys[-1]) / 2.0))
    best: tuple[float, float, float] | None = None
    for y in mids[order][:16]:
        xs = _crossings(p, float(y))
        for a, b in zip(xs[0::2], xs[1::2]):
            if best is None or b - a > best[0]:
                best = (b - a, (a + b) / 2.0, float(y))
        if best is not None and best[0] > 0:
            break
    if best is None or not math.isfinite(best[1]):
        raise BorderError("polygon: expected a non-zero area")
    return np.array([best[1], best[2]])


def _crossings(p: FloatArray, y: float) -> list[float]:
    a = p
    b = np.roll(p, -1, axis=0)
    m = (a[:, 1] > y) != (b[:, 1] > y)
    xs = a[m, 0] + (y - a[m, 1]) * (b[m, 0] - a[m, 0]) / (b[m, 1] - a[m, 1])
    return sorted(float(x) for x in xs)


def polygon_miss(grid: OccupancyGrid, polygon: ArrayLike, what: str = "polygon") -> str:
    """Why a polygon (or a line: ``what``) covers no cell centre of ``grid``: it lies wholly
    outside the map, or it is smaller than a cell (it fits between cell centres). For messages;
    call only when it misses."""
    uv = grid.grid_from_world(np.asarray(polygon, dtype=np.float64))
    lo, hi = uv.min(axis=0), uv.max(axis=0)
    if hi[0] < 0 or hi[1] < 0 or lo[0] > grid.width or lo[1] > grid.height:
        return f"the {what} lies wholly outside the map"
    return f"the {what} covers no cell centre (smaller than a cell of {grid.resolution:g} m)"


def check_seed_clear(border: Border, resolution: float) -> None:
    """Refuse a keep-off point given by hand nearer than half a cell to the border line: which
    side it means is ambiguous, and rasterised it may fall on either (BorderError)."""
    clear = 0.5 * resolution
    if distance_to_polyline(border.seed, border.polygon) < clear:
        raise BorderError(
            f"expected a point at least half a cell ({clear:g} m) from the border line, got "
            f"({border.seed[0]:g}, {border.seed[1]:g}); which side it means is ambiguous"
        )
