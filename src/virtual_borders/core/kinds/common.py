"""Checks and registry helpers shared by the kinds that are not ``core.border.Border``."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ...errors import BorderError
from ..geometry import FloatArray, as_points
from ..lines import Extension

# How far a line's ends are extended to the walls when the caller asks for an extension without
# giving a distance (m): a person teaching a line stops within about a metre of a wall.
DEFAULT_EXTEND_M = 2.0


def frozen_points(points: ArrayLike, what: str, minimum: int) -> FloatArray:
    """``points`` as a read-only (N, 2) float array with consecutive repeats removed and at least
    ``minimum`` points; BorderError naming ``what`` otherwise."""
    try:
        p = np.array(as_points(points), dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise BorderError(f"{what}: expected points x,y ({exc})") from None
    if not np.all(np.isfinite(p)):
        raise BorderError(f"{what}: points must be finite numbers")
    if len(p):
        keep = np.ones(len(p), dtype=bool)
        keep[1:] = np.any(p[1:] != p[:-1], axis=1)
        p = p[keep]
    if len(p) < minimum:
        raise BorderError(f"{what}: expected at least {minimum} distinct points, got {len(p)}")
    p.flags.writeable = False
    return p


def frozen_point(point: ArrayLike, what: str) -> FloatArray:
    try:
        s = np.array(point, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise BorderError(f"{what}: expected x,y ({exc})") from None
    if s.shape != (2,) or not np.all(np.isfinite(s)):
        raise BorderError(f"{what}: expected 2 finite numbers, got {s.tolist()}")
    s.flags.writeable = False
    return s


def drawn_part(polyline: FloatArray, extension: Extension | None) -> FloatArray:
    """The line as drawn: ``extend_ends`` adds one point at each end it extended by > 0."""
    if extension is None:
        return polyline
    lo = 1 if extension.start else 0
    hi = len(polyline) - (1 if extension.end else 0)
    return polyline[lo:hi]


def extension_to_json(max_m: float | None, extension: Extension | None) -> dict[str, Any] | None:
    if max_m is None or extension is None:
        return None
    return {"max_m": float(max_m), "start_m": extension.start, "end_m": extension.end}


def extension_from_json(doc: Any) -> tuple[float | None, Extension | None]:
    """``(max_m, Extension)`` from a registry entry's ``extend`` (absent or null: no extension)."""
    if doc is None:
        return None, None
    if not isinstance(doc, dict) or "max_m" not in doc:
        raise ValueError(f"extend: expected an object with max_m, start_m and end_m, got {doc!r}")
    vals = []
    for key in ("start_m", "end_m"):
        v = doc.get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0):
            raise ValueError(f"extend: {key} must be a distance >= 0 m or null, got {v!r}")
        vals.append(None if v is None else float(v))
    max_m = doc["max_m"]
    if isinstance(max_m, bool) or not isinstance(max_m, (int, float)) or not math.isfinite(max_m) or max_m < 0:
        raise ValueError(f"extend: max_m must be a distance >= 0 m, got {max_m!r}")
    return float(max_m), Extension(vals[0], vals[1])


def describe_extension(max_m: float | None, extension: Extension | None) -> str:
    """'extended 0.84 m / 1.20 m' (None: 'no wall within 2 m'), or '' when not asked."""
    if max_m is None or extension is None:
        return ""

    def one(v: float | None) -> str:
        return f"no wall within {max_m:g} m" if v is None else f"{v:.2f} m"

    return f"ends extended {one(extension.start)} / {one(extension.end)}"
