"""SE(2) poses and polygon geometry. Points are float arrays of shape (N, 2) in metres."""

from __future__ import annotations

import math
from collections.abc import Iterator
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


def distance_to_polyline(point: ArrayLike, polyline: ArrayLike, closed: bool = True) -> float:
    """Distance in metres from one point (2,) to the (closed) polyline, e.g. a seed to its border."""
    return float(point_segment_distances(point, polyline, closed=closed)[0])


# The grid is coarsened until its bucket entries stay below this many per edge, so a few long
# edges among short ones cannot blow up the candidate list.
_BUCKET_ENTRIES_PER_SEGMENT = 16
# Grid origin shifted by this share of a cell, so that round coordinates (integers, halves) do not
# fall on grid corners, where two edges crossing exactly at a corner could land in disjoint cells.
_GRID_SHIFT = 0.3819660112501051


def self_intersections(polygon: ArrayLike, limit: int | None = None) -> list[tuple[int, int, tuple[float, float]]]:
    """Where the closed polygon touches or crosses itself: ``(i, j, (x, y))`` with i < j, meaning
    edge i (vertex i to i+1) meets edge j at (x, y), sorted by (i, j); at most ``limit`` of them
    (the search stops early once it has found that many, so refusing a tangled polygon is cheap).

    Edges that share a vertex count only when they fold back onto each other (a spike). A
    polygon is simple when the list is empty. Consecutive duplicate vertices are removed first
    (``distinct_vertices``), so indices refer to that vertex list.

    Vectorised: each edge is entered into the grid cells it passes through (cells about two edge
    lengths wide) and only edges sharing a cell are tested, so 20 000 vertices take tens of
    milliseconds rather than 2·10⁸ pair tests.
    """
    p = distinct_vertices(polygon)
    n = len(p)
    if n < 3:
        return []
    a = p
    b = np.roll(p, -1, axis=0)
    found: dict[tuple[int, int], tuple[float, float]] = {}
    for i_idx, j_idx in _candidate_pairs(a, b):
        adjacent = (j_idx == i_idx + 1) | ((i_idx == 0) & (j_idx == n - 1))
        hit, pts = _segments_meet(a[i_idx], b[i_idx], a[j_idx], b[j_idx])
        # Adjacent edges share a vertex: they only count when they overlap (fold back).
        d1 = b[i_idx] - a[i_idx]
        d2 = b[j_idx] - a[j_idx]
        cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        dot = np.einsum("ij,ij->i", d1, d2)
        folds = adjacent & (cross == 0.0) & (dot < 0.0)
        shared = np.where((j_idx == i_idx + 1)[:, None], b[i_idx], a[i_idx])
        keep = np.where(adjacent, folds, hit)
        pts = np.where(adjacent[:, None], shared, pts)
        for k in np.flatnonzero(keep):
            found.setdefault((int(i_idx[k]), int(j_idx[k])), (float(pts[k, 0]), float(pts[k, 1])))
        if limit is not None and len(found) >= limit:
            break
    out = sorted((i, j, xy) for (i, j), xy in found.items())
    return out if limit is None else out[:limit]


def _candidate_pairs(a: FloatArray, b: FloatArray) -> Iterator[tuple[NDArray[np.int64], NDArray[np.int64]]]:
    """Batches of edge index pairs (i < j) that pass through a common grid cell."""
    n = len(a)
    length = np.hypot(*(b - a).T)
    extent = float(np.max(np.maximum(a, b).max(axis=0) - np.minimum(a, b).min(axis=0)))
    size = max(2.0 * float(np.median(length)), extent / (4.0 * n), 1e-12)
    while True:
        cells = _edge_cells(a, b, size)
        if cells is not None:
            break
        size *= 2.0
    seg, key = cells
    order = np.lexsort((seg, key))
    key, seg = key[order], seg[order]
    # Pairs at distance d in the sorted list share a cell when their keys match; batches of about
    # a million pairs keep memory bounded and let the caller stop early.
    batch_i: list[NDArray[np.int64]] = []
    batch_j: list[NDArray[np.int64]] = []
    pending = 0
    d = 1
    while d < len(key):
        same = np.flatnonzero(key[:-d] == key[d:])
        if len(same) == 0:
            break  # buckets are contiguous runs, none longer than d
        i, j = seg[same], seg[same + d]
        batch_i.append(np.minimum(i, j))
        batch_j.append(np.maximum(i, j))
        pending += len(same)
        if pending >= 1_000_000:
            yield _distinct_pairs(batch_i, batch_j, n)
            batch_i, batch_j, pending = [], [], 0
        d += 1
    if pending:
        yield _distinct_pairs(batch_i, batch_j, n)


def _distinct_pairs(
    first: list[NDArray[np.int64]], second: list[NDArray[np.int64]], n: int
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    code = np.concatenate(first) * n + np.concatenate(second)
    code.sort()
    code = code[np.concatenate(([True], code[1:] != code[:-1]))]
    i, j = code // n, code % n
    keep = i != j
    return i[keep], j[keep]


def _edge_cells(a: FloatArray, b: FloatArray, size: float) -> tuple[NDArray[np.int64], NDArray[np.int64]] | None:
    """(edge index, cell key) for every grid cell of side ``size`` each edge passes through
    (split at its crossings with the grid lines), or None when that is too many entries."""
    n = len(a)
    origin = np.minimum(a, b).min(axis=0) - _GRID_SHIFT * size
    pa = (a - origin) / size
    pb = (b - origin) / size
    ca = np.floor(pa).astype(np.int64)
    cb = np.floor(pb).astype(np.int64)
    nx = np.abs(cb[:, 0] - ca[:, 0])
    ny = np.abs(cb[:, 1] - ca[:, 1])
    total = int(nx.sum() + ny.sum()) + 2 * n
    if total > _BUCKET_ENTRIES_PER_SEGMENT * n + 4 * n and size < 1e300:
        return None
    width = int(max(ca[:, 0].max(), cb[:, 0].max())) + 2

    def crossings(axis: int, count: NDArray[np.int64]) -> tuple[NDArray[np.int64], FloatArray]:
        seg = np.repeat(np.arange(n, dtype=np.int64), count)
        local = np.arange(int(count.sum()), dtype=np.int64) - np.repeat(np.cumsum(count) - count, count)
        line = np.minimum(ca[seg, axis], cb[seg, axis]) + 1 + local
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (line - pa[seg, axis]) / (pb[seg, axis] - pa[seg, axis])
        return seg, t

    sx, tx = crossings(0, nx)
    sy, ty = crossings(1, ny)
    every = np.arange(n, dtype=np.int64)
    seg = np.concatenate([every, every, sx, sy])
    t = np.concatenate([np.zeros(n), np.ones(n), tx, ty])
    order = np.lexsort((t, seg))
    seg, t = seg[order], t[order]
    # One cell per piece between consecutive split points, found at the piece's midpoint; the
    # end points' own cells are added so an edge ending on a grid line is in both cells.
    inner = seg[:-1] == seg[1:]
    ms = seg[:-1][inner]
    mid = 0.5 * (t[:-1][inner] + t[1:][inner])
    pts = pa[ms] + mid[:, None] * (pb[ms] - pa[ms])
    c = np.vstack([np.floor(pts).astype(np.int64), ca, cb])
    owner = np.concatenate([ms, every, every])
    key = c[:, 1] * width + c[:, 0]
    return owner, key


def _segments_meet(
    a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray
) -> tuple[NDArray[np.bool_], FloatArray]:
    """For row-wise segments ab and cd: whether they share a point, and one such point."""

    def orient(p: FloatArray, q: FloatArray, r: FloatArray) -> FloatArray:
        return np.sign((q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0]))

    def on_segment(p: FloatArray, q: FloatArray, r: FloatArray) -> NDArray[np.bool_]:
        # r collinear with pq: is it within pq's box?
        return bool_and(
            (np.minimum(p[:, 0], q[:, 0]) <= r[:, 0]) & (r[:, 0] <= np.maximum(p[:, 0], q[:, 0])),
            (np.minimum(p[:, 1], q[:, 1]) <= r[:, 1]) & (r[:, 1] <= np.maximum(p[:, 1], q[:, 1])),
        )

    o1, o2 = orient(a, b, c), orient(a, b, d)
    o3, o4 = orient(c, d, a), orient(c, d, b)
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)
    c_on = (o1 == 0) & on_segment(a, b, c)
    d_on = (o2 == 0) & on_segment(a, b, d)
    a_on = (o3 == 0) & on_segment(c, d, a)
    b_on = (o4 == 0) & on_segment(c, d, b)
    hit = proper | c_on | d_on | a_on | b_on
    r = b - a
    s = d - c
    denom = r[:, 0] * s[:, 1] - r[:, 1] * s[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((c[:, 0] - a[:, 0]) * s[:, 1] - (c[:, 1] - a[:, 1]) * s[:, 0]) / denom
    cross_pt = a + np.clip(np.nan_to_num(t), 0.0, 1.0)[:, None] * r
    pt = np.where(proper[:, None], cross_pt, a)
    pt = np.where((~proper & b_on)[:, None], b, pt)
    pt = np.where((~proper & d_on)[:, None], d, pt)
    pt = np.where((~proper & c_on)[:, None], c, pt)
    pt = np.where((~proper & a_on)[:, None], a, pt)
    return hit, pt


def bool_and(x: NDArray[np.bool_], y: NDArray[np.bool_]) -> NDArray[np.bool_]:
    return np.logical_and(x, y)
