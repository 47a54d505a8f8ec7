"""From a recorded path to a border polygon: trim the overshoot, close, simplify, validate.

Failures raise ``TeachingError`` with a reason a person can act on; the session turns it into a
FAILED outcome and leaves the map as it was.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..core.geometry import (
    FloatArray,
    Pose2D,
    as_points,
    distinct_vertices,
    point_segment_distances,
    signed_area,
    simplify,
)
from ..core.grid import OccupancyGrid
from ..core.raster import rasterize
from ..errors import TeachingError


def even_odd_area(polygon: ArrayLike, cells_per_side: int = 256) -> float:
    """Area (m²) the even-odd rule fills, rasterized on a grid of ``cells_per_side`` cells across
    the polygon's larger bounding-box side (relative error ~1/cells_per_side).

    The shoelace area would let the two lobes of a figure eight cancel to zero, although fusion
    fills both.
    """
    p = distinct_vertices(polygon)
    if len(p) < 3:
        return 0.0
    lo, hi = p.min(axis=0), p.max(axis=0)
    span = float(np.max(hi - lo))
    if span <= 0:
        return 0.0
    res = span / cells_per_side
    w, h = (int(np.ceil(float(x) / res)) + 1 for x in (hi - lo))
    grid = OccupancyGrid.filled(w, h, res, origin=Pose2D(float(lo[0]), float(lo[1])))
    return float(np.count_nonzero(rasterize(p, grid))) * res * res


def trim_closing_overshoot(path: ArrayLike, close_distance: float) -> FloatArray:
    """Cut the tail of a path (N, 2) that ran past its start and retraced its beginning.

    A person closing a loop walks a little past the start, and the robot follows; closing that
    path as recorded would add a thin sliver along the first edge. The path is cut at the point
    of its second half nearest the start when (a) that point is within ``close_distance`` of the
    start and (b) every point after it lies within ``close_distance`` of the path's first half.
    Anything else (an open path, a loop that stops short) is returned unchanged.
    """
    p = as_points(path)
    if len(p) < 4 or close_distance <= 0:
        return p.copy()
    seg = np.hypot(*np.diff(p, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    half = int(np.searchsorted(s, s[-1] / 2.0))
    if half >= len(p) - 1 or half < 1:
        return p.copy()
    d0 = np.hypot(*(p[half:] - p[0]).T)
    k = half + int(np.argmin(d0))
    if d0[k - half] > close_distance or k >= len(p) - 1:
        return p.copy()
    tail = p[k + 1 :]
    head = p[: half + 1]
    if np.all(point_segment_distances(tail, head, closed=False) <= close_distance):
        return p[: k + 1].copy()
    return p.copy()


def remove_retraces(path: ArrayLike, width_m: float, max_leg_m: float) -> FloatArray:
    """The path (N, 2) with every out-and-back excursion cut out: a sub-path that leaves a point
    and returns to within ``width_m`` of it, its return leg everywhere within ``width_m`` of its
    outgoing leg, and each leg at most ``max_leg_m`` long.

    A person who overshoots a corner and walks back, steps back and on again, or stands and
    shuffles, leaves such a there-and-back in the trail (and the robot, following, in its path).
    Closed as recorded it is a spike of no width: after simplification its two legs cross or
    nearly do, and the border is refused as self-crossing. The excursion carries no border (the
    line is where the person came back to), so it is replaced by the point it returned to.

    Only retraced paths go: a genuine narrow part of a border (a strip ``w`` wide) has legs
    ``w`` apart and survives whenever ``w > width_m``; the two lobes of a figure eight are far
    from retracing each other, so the crossing is still judged (and refused) afterwards. The
    scan is greedy from the start, taking at each point the longest excursion that qualifies,
    so nested hesitations within an overshoot go with it.
    """
    p = as_points(path)
    n = len(p)
    if n < 4 or width_m <= 0 or max_leg_m <= 0:
        return p.copy()
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    keep: list[int] = []
    i = 0
    while i < n:
        keep.append(i)
        hi = int(np.searchsorted(s, s[i] + 2.0 * max_leg_m, side="right"))
        j_next = i + 1
        if hi > i + 2:
            cand = np.arange(i + 2, hi)
            # Returned near the start point, after travelling a real excursion (a few
            # noisy steps on the spot need no cutting: simplification absorbs them).
            ok = (np.hypot(*(p[cand] - p[i]).T) <= width_m) & (s[cand] - s[i] > 2.0 * width_m)
            for j in cand[ok][::-1]:
                if _retraces(p[i : j + 1], width_m):
                    j_next = int(j)
                    break
        i = j_next
    return p[keep].copy()


def _retraces(sub: FloatArray, width_m: float) -> bool:
    """Whether the sub-path ``sub`` goes out and comes back the same
    way: split at its farthest point from the start, each leg lies within ``width_m`` of the
    other."""
    reach = np.hypot(*(sub - sub[0]).T)
    far = int(np.argmax(reach))
    # It went somewhere and came back: its tip is farther than ``width_m`` from both ends (a
    # sub-path that only moves on along the line, or jitters on the spot, is not one).
    if far == 0 or far == len(sub) - 1 or reach[far] <= width_m:
        return False
    if float(np.hypot(*(sub[far] - sub[-1]))) <= width_m:
        return False
    out, back = sub[: far + 1], sub[far:]
    return bool(
        np.all(point_segment_distances(back, out, closed=False) <= width_m)
        and np.all(point_segment_distances(out, back, closed=False) <= width_m)
    )


def _first_crossing(p: FloatArray) -> tuple[int, int, FloatArray] | None:
    """The first proper crossing (i, j, point) of edges i and j > i + 1 of the closed polygon."""
    n = len(p)
    if n < 4:
        return None
    a, b = p, np.roll(p, -1, axis=0)
    d = b - a
    for i in range(n - 2):
        j = np.arange(i + 2, n if i > 0 else n - 1)
        if len(j) == 0:
            continue
        r, q = d[i], d[j]
        den = r[0] * q[:, 1] - r[1] * q[:, 0]
        w = a[j] - a[i]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[:, 0] * q[:, 1] - w[:, 1] * q[:, 0]) / den
            u = (w[:, 0] * r[1] - w[:, 1] * r[0]) / den
        hit = (den != 0) & (t > 0) & (t < 1) & (u > 0) & (u < 1)
        if np.any(hit):
            k = int(np.argmax(hit))
            return i, int(j[k]), a[i] + float(t[k]) * r
    return None


def remove_small_loops(polygon: ArrayLike, max_loop_m2: float, what: str = "recorded path") -> FloatArray:
    """The polygon with every self-crossing resolved by cutting off the loop it closes, when that
    loop is smaller than ``max_loop_m2`` (a wobble: the overlap where a recorded loop closes, a
    curl where the person overshot a corner). A crossing whose both loops are larger is a
    genuinely self-intersecting border: TeachingError naming the crossing."""
    p = distinct_vertices(polygon)
    for _ in range(len(p)):
        hit = _first_crossing(p)
        if hit is None:
            return p
        i, j, x = hit
        inner = np.vstack([x, p[i + 1 : j + 1]])  # the loop between the two crossing edges
        outer = np.vstack([p[: i + 1], x, p[j + 1 :]])
        a_in, a_out = abs(signed_area(inner)), abs(signed_area(outer))
        if min(a_in, a_out) > max_loop_m2:
            raise TeachingError(
                f"{what}: the border crosses itself at ({x[0]:.2f}, {x[1]:.2f}) m, enclosing "
                f"{a_in:.2f} m² and {a_out:.2f} m²; record again without crossing your own path"
            )
        p = distinct_vertices(outer if a_out >= a_in else inner)
    return p


def extract_polygon(
    path: ArrayLike,
    tolerance_m: float,
    min_area_m2: float,
    close_distance_m: float = 0.0,
    what: str = "recorded path",
    max_loop_m2: float | None = None,
    retrace_width_m: float = 0.0,
    max_retrace_leg_m: float = 0.0,
) -> FloatArray:
    """The border polygon (M, 2), implicitly closed, from a recorded path (N, 2) in metres.

    With ``retrace_width_m`` > 0 out-and-back excursions are first cut out (see
    ``remove_retraces``). The path is trimmed of a closing overshoot (see ``trim_closing_overshoot``), closed, and
    simplified with RDP so that no recorded point is farther than ``tolerance_m`` from it.
    With ``max_loop_m2`` self-crossings are resolved by ``remove_small_loops`` (a genuine one
    raises); without it they are kept and fusion fills them by the even-odd rule. Raises
    TeachingError when fewer than 3 distinct points remain or the enclosed area is below
    ``min_area_m2``.
    """
    try:
        p = as_points(path)
    except ValueError as exc:
        raise TeachingError(f"{what}: {exc}") from None
    if not np.all(np.isfinite(p)):
        raise TeachingError(f"{what}: expected finite coordinates")
    n_distinct = len(np.unique(p, axis=0)) if len(p) else 0
    if n_distinct < 3:
        raise TeachingError(
            f"{what}: expected at least 3 distinct positions, got {n_distinct}; "
            "record for longer before finishing"
        )
    if retrace_width_m > 0 and max_retrace_leg_m > 0:
        p = remove_retraces(p, retrace_width_m, max_retrace_leg_m)
    trimmed = trim_closing_overshoot(p, close_distance_m)
    poly = simplify(distinct_vertices(trimmed), tolerance_m, closed=True)
    n_poly = len(np.unique(poly, axis=0))
    if n_poly < 3:
        raise TeachingError(
            f"{what}: expected a path around an area, got {n_poly} distinct corners after "
            f"simplification (the path runs along a line)"
        )
    if max_loop_m2 is not None:
        poly = remove_small_loops(poly, max_loop_m2, what)
        if len(poly) < 3:
            raise TeachingError(f"{what}: expected a path around an area, got a line after removing loops")
    area = even_odd_area(poly) if max_loop_m2 is None else abs(signed_area(poly))
    if area < min_area_m2:
        raise TeachingError(
            f"{what}: expected an enclosed area of at least {min_area_m2:g} m², got {area:.3g} m²; "
            "lead the robot around the area and back to the start"
        )
    return poly
