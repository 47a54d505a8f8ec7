"""SE(2) poses and polygon geometry. Points are float arrays of shape (N, 2) in metres."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Pose2D:
    """A planar pose: position (x, y) in metres and heading ``theta`` in radians.

    Read ``a_from_b`` as "the pose of frame b expressed in frame a"; composition chains
    ``a_from_b.compose(b_from_c) -> a_from_c``.
    """

    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0

    def compose(self, other: Pose2D) -> Pose2D:
        c, s = math.cos(self.theta), math.sin(self.theta)
        return Pose2D(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            wrap_angle(self.theta + other.theta),
        )

    def inverse(self) -> Pose2D:
        c, s = math.cos(self.theta), math.sin(self.theta)
        return Pose2D(-c * self.x - s * self.y, s * self.x - c * self.y, wrap_angle(-self.theta))

    def transform_points(self, points: ArrayLike) -> FloatArray:
        """Map points (N, 2) given in this pose's child frame into its parent frame."""
        p = as_points(points)
        c, s = math.cos(self.theta), math.sin(self.theta)
        out = np.empty_like(p)
        out[:, 0] = self.x + c * p[:, 0] - s * p[:, 1]
        out[:, 1] = self.y + s * p[:, 0] + c * p[:, 1]
        return out

    @property
    def xy(self) -> FloatArray:
        return np.array([self.x, self.y], dtype=np.float64)

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.theta)


def wrap_angle(a: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def as_points(points: ArrayLike) -> FloatArray:
    """Coerce to a float64 array of shape (N, 2); raises ValueError otherwise."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 1 and p.shape[0] == 2:
        p = p.reshape(1, 2)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"expected points of shape (N, 2), got {p.shape}")
    return p


def distinct_vertices(polygon: ArrayLike) -> FloatArray:
    """Vertices with consecutive duplicates and a repeated closing vertex removed."""
    p = as_points(polygon)
    if len(p) == 0:
        return p
    keep = np.ones(len(p), dtype=bool)
    keep[1:] = np.any(p[1:] != p[:-1], axis=1)
    p = p[keep]
    if len(p) > 1 and np.all(p[0] == p[-1]):
        p = p[:-1]
    return p


def signed_area(polygon: ArrayLike) -> float:
    """Shoelace area in m² (positive when counter-clockwise); self-crossings cancel as usual."""
    p = as_points(polygon)
    if len(p) < 3:
        return 0.0
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def perimeter(polygon: ArrayLike, closed: bool = True) -> float:
    """Length of the polyline in metres, including the closing edge when ``closed``."""
    p = as_points(polygon)
    if len(p) < 2:
        return 0.0
    q = np.vstack([p, p[:1]]) if closed else p
    return float(np.sum(np.hypot(*np.diff(q, axis=0).T)))


def points_in_polygon(points: ArrayLike, polygon: ArrayLike) -> NDArray[np.bool_]:
    """Even-odd point-in-polygon test Φ for many points (N, 2) against one polygon (M, 2).

    The polygon is implicitly closed. The crossing rule is PNPOLY's half-open one, so a point
    on a shared vertex is counted once and self-crossing paths give the even-odd regions.
    """
    p = as_points(points)
    poly = distinct_vertices(polygon)
    inside = np.zeros(len(p), dtype=bool)
    if len(poly) < 3 or len(p) == 0:
        return inside
    ax, ay = poly[:, 0], poly[:, 1]
    bx, by = np.roll(ax, 1), np.roll(ay, 1)
    # Points x edges in blocks of about a million pairs: vectorised both ways, bounded memory.
    chunk = max(1, 1_000_000 // len(poly))
    for start in range(0, len(p), chunk):
        px = p[start : start + chunk, 0:1]
        py = p[start : start + chunk, 1:2]
        crosses = (ay > py) != (by > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = (bx - ax) * (py - ay) / (by - ay) + ax
        hits = np.count_nonzero(crosses & (px < xc), axis=1)
        inside[start : start + chunk] = (hits % 2) == 1
    return inside


def point_in_polygon(point: ArrayLike, polygon: ArrayLike) -> bool:
    """Φ(x, y, B) of the paper for a single point."""
    return bool(points_in_polygon(point, polygon)[0])


def point_segment_distances(points: ArrayLike, polyline: ArrayLike, closed: bool = True) -> FloatArray:
    """Distance (N,) in metres from each point to the nearest segment of the polyline."""
    p = as_points(points)
    q = as_points(polyline)
    if closed:
        q = np.vstack([q, q[:1]])
    a, b = q[:-1], q[1:]
    ab = b - a
    best = np.full(len(p), np.inf)
    denom = np.einsum("ij,ij->i", ab, ab)
    # Chunked so that (points x segments) never grows beyond a few MB.
    chunk = max(1, 200_000 // max(1, len(a)))
    for start in range(0, len(p), chunk):
        pc = p[start : start + chunk, None, :]
        ap = pc - a[None]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(denom > 0, np.einsum("nij,ij->ni", ap, ab) / denom, 0.0)
        t = np.clip(t, 0.0, 1.0)
        d = np.hypot(*(ap - t[..., None] * ab[None]).transpose(2, 0, 1))
        best[start : start + chunk] = d.min(axis=1)
    return best


def resample_polyline(polyline: ArrayLike, spacing: float, closed: bool = True) -> FloatArray:
    """Points every ``spacing`` metres along the polyline (the vertices' arc length order)."""
    q = as_points(polyline)
    if closed:
        q = np.vstack([q, q[:1]])
    seg = np.hypot(*np.diff(q, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] == 0.0:
        return q[:1].copy()
    n = max(2, math.ceil(s[-1] / spacing) + 1)
    t = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(t, s, q[:, 0]), np.interp(t, s, q[:, 1])])


def simplify(polyline: ArrayLike, tolerance: float, closed: bool = True) -> FloatArray:
    """Ramer–Douglas–Peucker simplification keeping every point within ``tolerance`` metres.

    For a closed path the recursion is anchored at the vertex farthest from the centroid and the
    vertex farthest from that one, so the result does not depend on where the recording happened
    to start.
    """
    p = distinct_vertices(polyline)
    if len(p) <= 3 or tolerance <= 0:
        return p.copy()
    if not closed:
        keep = _rdp_mask(p, tolerance)
        return p[keep]
    a = int(np.argmax(np.hypot(*(p - p.mean(axis=0)).T)))
    b = int(np.argmax(np.hypot(*(p - p[a]).T)))
    i0, i1 = min(a, b), max(a, b)
    ring = np.vstack([p, p[:1]])
    first = _rdp_mask(ring[i0 : i1 + 1], tolerance)
    # The second half runs from i1 around the end of the ring back to i0.
    wrap = np.concatenate([np.arange(i1, len(p)), np.arange(0, i0 + 1)])
    second = _rdp_mask(p[wrap], tolerance)
    idx = np.concatenate([np.arange(i0, i1 + 1)[first], wrap[second]])
    return p[np.unique(idx)]


def _rdp_mask(p: FloatArray, tol: float) -> NDArray[np.bool_]:
    keep = np.zeros(len(p), dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, len(p) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = p[i], p[j]
        seg = p[i + 1 : j]
        d = point_segment_distances(seg, np.vstack([a, b]), closed=False)
        k = int(np.argmax(d))
        if d[k] > tol:
            m = i + 1 + k
            keep[m] = True
            stack.append((i, m))
            stack.append((m, j))
    return keep
