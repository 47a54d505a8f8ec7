"""The border model: a taught polygon, its seed point (the paper's keep-off indicator P) and value."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from ..errors import BorderError
from .geometry import FloatArray, distinct_vertices, perimeter, point_in_polygon, signed_area
from .grid import OCCUPIED

# Areas below this are a recording that never left the spot, not a border (m²).
MIN_AREA_M2 = 1e-6


class KeepOffSide(Enum):
    """Which side of the border the robot keeps off: a keep-off area or a working area."""

    INSIDE = "inside"
    OUTSIDE = "outside"


@dataclass(frozen=True, eq=False)
class Border:
    """One taught virtual border.

    ``polygon`` (N, 2) metres in the map frame, implicitly closed; ``seed`` (2,) the keep-off point P;
    ``value`` the occupancy written into the kept-off cells (100 = lethal); ``created`` seconds since
    the epoch (given by the caller, the core reads no clock); ``source`` a free label such as
    "markers" or "cli".
    """

    polygon: FloatArray
    seed: FloatArray
    value: int = OCCUPIED
    id: str = ""
    created: float = 0.0
    source: str = ""
    meta: dict[str, Any] = field(default_factory=dict)
    # A disabled border stays in the registry but keeps nothing off (fusion skips it).
    enabled: bool = True
    label: str = ""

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
        if not (np.all(np.isfinite(poly)) and np.all(np.isfinite(seed))):
            raise BorderError(f"border {self.id or '?'}: polygon and seed must be finite numbers")
        poly = distinct_vertices(poly)
        if len(np.unique(poly, axis=0)) < 3:
            n = len(np.unique(poly, axis=0))
            raise BorderError(f"border {self.id or '?'} polygon: expected at least 3 distinct points, got {n}")
        if abs(signed_area(poly)) < MIN_AREA_M2:
            area = signed_area(poly)
            raise BorderError(f"border {self.id or '?'} polygon: expected a non-zero area, got {area:.3g} m²")
        if not (isinstance(self.value, (int, np.integer)) and 1 <= int(self.value) <= 100):
            raise BorderError(f"border {self.id or '?'} value: expected an integer in 1..100, got {self.value!r}")
        if not isinstance(self.enabled, bool):
            raise BorderError(f"border {self.id or '?'} enabled: expected true or false, got {self.enabled!r}")
        if not isinstance(self.label, str):
            raise BorderError(f"border {self.id or '?'} label: expected a string, got {self.label!r}")
        poly.flags.writeable = False
        seed.flags.writeable = False
        object.__setattr__(self, "polygon", poly)
        object.__setattr__(self, "seed", seed)
        object.__setattr__(self, "value", int(self.value))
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

    def replace(self, **changes: Any) -> Border:
        fields: dict[str, Any] = {
            "polygon": self.polygon,
            "seed": self.seed,
            "value": self.value,
            "id": self.id,
            "created": self.created,
            "source": self.source,
            "meta": dict(self.meta),
            "enabled": self.enabled,
            "label": self.label,
        }
        fields.update(changes)
        return Border(**fields)

    @classmethod
    def with_side(
        cls, polygon: ArrayLike, side: KeepOffSide, **kwargs: Any
    ) -> Border:
        """A border whose seed is chosen to give ``side``: a point inside, or one just outside the bbox."""
        poly = distinct_vertices(np.asarray(polygon, dtype=np.float64))
        if side is KeepOffSide.INSIDE:
            seed = interior_point(poly)
        else:
            lo = poly.min(axis=0)
            span = float(np.max(poly.max(axis=0) - lo))
            seed = lo - max(1e-3, 0.01 * span)
        return cls(polygon=poly, seed=seed, **kwargs)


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
