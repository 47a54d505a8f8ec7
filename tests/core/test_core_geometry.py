"""SE(2) poses and polygon geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from virtual_borders.core.geometry import (
    Pose2D,
    as_points,
    distinct_vertices,
    perimeter,
    point_in_polygon,
    point_segment_distances,
    points_in_polygon,
    resample_polyline,
    signed_area,
    simplify,
    wrap_angle,
)

poses = st.builds(
    Pose2D,
    st.floats(-50, 50, allow_nan=False),
    st.floats(-50, 50, allow_nan=False),
    st.floats(-10, 10, allow_nan=False),
)


def close_pose(a: Pose2D, b: Pose2D, tol: float = 1e-9) -> bool:
    dtheta = abs(wrap_angle(a.theta - b.theta))
    return abs(a.x - b.x) < tol and abs(a.y - b.y) < tol and dtheta < tol


# ---------------------------------------------------------------------------------------------
# Poses


def test_compose_by_hand() -> None:
    a = Pose2D(1.0, 2.0, math.pi / 2)
    b = Pose2D(3.0, 0.5, math.pi / 4)
    c = a.compose(b)
    # b's translation rotated by 90° is (-0.5, 3.0).
    assert close_pose(c, Pose2D(0.5, 5.0, 3 * math.pi / 4))


def test_inverse_by_hand() -> None:
    a = Pose2D(1.0, 0.0, math.pi / 2)
    # The point (1, 0) of the parent lies at the child's origin: the inverse maps it there.
    np.testing.assert_allclose(a.inverse().transform_points([[1.0, 0.0]]), [[0.0, 0.0]], atol=1e-12)
    assert close_pose(a.inverse(), Pose2D(0.0, 1.0, -math.pi / 2))


@settings(max_examples=200, deadline=None)
@given(a=poses)
def test_compose_with_inverse_is_identity(a: Pose2D) -> None:
    assert close_pose(a.compose(a.inverse()), Pose2D(), 1e-9)
    assert close_pose(a.inverse().compose(a), Pose2D(), 1e-9)
    assert close_pose(a.inverse().inverse(), a, 1e-9)
    assert close_pose(a.compose(Pose2D()), a, 1e-12)
    assert close_pose(Pose2D().compose(a), a, 1e-12)


@settings(max_examples=200, deadline=None)
@given(a=poses, b=poses, c=poses)
def test_compose_is_associative_and_matches_transform_points(a: Pose2D, b: Pose2D, c: Pose2D) -> None:
    assert close_pose(a.compose(b).compose(c), a.compose(b.compose(c)), 1e-7)
    # a_from_b . b_from_c applied to a point equals a_from_b(b_from_c(point)).
    pts = np.array([[0.3, -1.2], [5.0, 2.0], [0.0, 0.0]])
    np.testing.assert_allclose(
        a.compose(b).transform_points(pts), a.transform_points(b.transform_points(pts)), atol=1e-8
    )
    np.testing.assert_allclose(a.compose(b).xy, a.transform_points(b.xy)[0], atol=1e-9)
    # inverse undoes transform_points.
    np.testing.assert_allclose(a.inverse().transform_points(a.transform_points(pts)), pts, atol=1e-8)


@settings(max_examples=200, deadline=None)
@given(a=poses)
def test_composed_heading_is_wrapped(a: Pose2D) -> None:
    c = a.compose(a)
    assert -math.pi <= c.theta < math.pi
    assert -math.pi <= a.inverse().theta < math.pi


@pytest.mark.parametrize(
    ("angle", "wrapped"),
    [
        (0.0, 0.0),
        (math.pi, -math.pi),
        (-math.pi, -math.pi),
        (3 * math.pi / 2, -math.pi / 2),
        (-7.0, -7.0 + 2 * math.pi),
    ],
)
def test_wrap_angle(angle: float, wrapped: float) -> None:
    assert wrap_angle(angle) == pytest.approx(wrapped)


def test_pose_accessors() -> None:
    p = Pose2D(1.5, -2.0, 0.25)
    np.testing.assert_array_equal(p.xy, [1.5, -2.0])
    assert p.as_tuple() == (1.5, -2.0, 0.25)


# ---------------------------------------------------------------------------------------------
# Points and polygons

UNIT = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def test_as_points_shapes() -> None:
    assert as_points([1.0, 2.0]).shape == (1, 2)
    assert as_points([[1, 2], [3, 4]]).dtype == np.float64
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        as_points([[1, 2, 3]])
    with pytest.raises(ValueError):
        as_points([1.0, 2.0, 3.0])


def test_distinct_vertices() -> None:
    p = np.array([[0, 0], [0, 0], [1, 0], [1, 1], [1, 1], [0, 0]], dtype=float)
    np.testing.assert_array_equal(distinct_vertices(p), [[0, 0], [1, 0], [1, 1]])
    assert distinct_vertices(np.zeros((0, 2))).shape == (0, 2)


def test_signed_area_and_perimeter() -> None:
    assert signed_area(UNIT) == pytest.approx(1.0)
    assert signed_area(UNIT[::-1]) == pytest.approx(-1.0)
    assert signed_area(UNIT * [3.0, 2.0] + 7.0) == pytest.approx(6.0)  # translation invariant
    assert signed_area(UNIT[:2]) == 0.0
    assert perimeter(UNIT) == pytest.approx(4.0)
    assert perimeter(UNIT, closed=False) == pytest.approx(3.0)
    assert perimeter(UNIT[:1]) == 0.0
    tri = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]])
    assert signed_area(tri) == pytest.approx(6.0)
    assert perimeter(tri) == pytest.approx(12.0)


def test_bow_tie_area_cancels() -> None:
    bow = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
    assert signed_area(bow) == pytest.approx(0.0)


def test_points_in_polygon_half_open_boundary() -> None:
    # PNPOLY: left and bottom boundary inside, right and top outside; vertices likewise.
    pts = [[0.5, 0.5], [0.0, 0.5], [1.0, 0.5], [0.5, 0.0], [0.5, 1.0], [0.0, 0.0], [1.0, 1.0], [2.0, 0.5]]
    assert points_in_polygon(pts, UNIT).tolist() == [True, True, False, True, False, True, False, False]


def test_points_in_polygon_even_odd_and_degenerate() -> None:
    bow = np.array([[0, 0], [2, 0], [2, 2], [0, 2], [0, 0], [1, 1], [3, 1], [3, 3], [1, 3], [1, 1]], dtype=float)
    assert points_in_polygon([[0.5, 0.5], [1.5, 1.5], [2.5, 2.5]], bow).tolist() == [True, False, True]
    assert not points_in_polygon([[0.5, 0.0]], UNIT[:2]).any()
    assert points_in_polygon(np.zeros((0, 2)), UNIT).shape == (0,)
    assert point_in_polygon((0.5, 0.5), UNIT) is True
    assert point_in_polygon((1.5, 0.5), UNIT) is False


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 12))
def test_points_in_polygon_matches_a_scalar_pnpoly(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    poly = rng.uniform(-1, 1, size=(n, 2))
    pts = rng.uniform(-1.2, 1.2, size=(200, 2))
    want = []
    for px, py in pts:
        inside = False
        j = n - 1
        for i in range(n):
            (ax, ay), (bx, by) = poly[i], poly[j]
            if ((ay > py) != (by > py)) and px < (bx - ax) * (py - ay) / (by - ay) + ax:
                inside = not inside
            j = i
        want.append(inside)
    assert points_in_polygon(pts, poly).tolist() == want


def test_point_segment_distances() -> None:
    seg = np.array([[0.0, 0.0], [2.0, 0.0]])
    pts = [[1.0, 1.0], [-3.0, 4.0], [2.0, -0.5], [1.5, 0.0]]
    np.testing.assert_allclose(point_segment_distances(pts, seg, closed=False), [1.0, 5.0, 0.5, 0.0])
    # Closed square: the centre is 0.5 from every side; a point outside is measured to the nearest.
    np.testing.assert_allclose(point_segment_distances([[0.5, 0.5], [1.5, 2.0]], UNIT), [0.5, math.hypot(0.5, 1.0)])
    # The closing edge counts only when closed.
    assert point_segment_distances([[0.0, 0.5]], UNIT, closed=False)[0] == pytest.approx(0.5)
    assert point_segment_distances([[0.0, 0.5]], UNIT, closed=True)[0] == pytest.approx(0.0)
    # A zero-length segment is a point.
    assert point_segment_distances([[3.0, 4.0]], np.zeros((2, 2)), closed=False)[0] == pytest.approx(5.0)


def test_resample_polyline() -> None:
    r = resample_polyline(UNIT, 0.25)
    steps = np.hypot(*np.diff(r, axis=0).T)
    np.testing.assert_allclose(steps, 0.25, atol=1e-12)
    np.testing.assert_allclose(r[0], r[-1])  # closed: back at the start
    assert len(r) == 17
    assert np.all(point_segment_distances(r, UNIT) < 1e-12)
    ro = resample_polyline(UNIT, 0.3, closed=False)
    np.testing.assert_allclose(ro[[0, -1]], UNIT[[0, -1]])
    assert np.all(np.hypot(*np.diff(ro, axis=0).T) <= 0.3 + 1e-12)


# ---------------------------------------------------------------------------------------------
# Simplification


def as_set(p: NDArray[np.float64]) -> set[tuple[float, float]]:
    return {(float(x), float(y)) for x, y in p}


@settings(max_examples=150, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(2, 80),
    tol=st.floats(0.0, 0.5),
    closed=st.booleans(),
)
def test_simplify_keeps_every_point_within_the_tolerance(seed: int, n: int, tol: float, closed: bool) -> None:
    rng = np.random.default_rng(seed)
    path = np.cumsum(rng.normal(0.0, 0.2, size=(n, 2)), axis=0)
    out = simplify(path, tol, closed=closed)
    assert len(out) <= len(path)
    # Only input vertices, in input order.
    assert as_set(out) <= as_set(path)
    idx = [int(np.flatnonzero(np.all(path == q, axis=1))[0]) for q in out]
    assert idx == sorted(idx)
    if len(out) >= 2:
        d = point_segment_distances(path, out, closed=closed)
        assert np.all(d <= tol + 1e-9)
    if not closed and len(path) > 3:
        np.testing.assert_array_equal(out[[0, -1]], path[[0, -1]])


def test_simplify_drops_collinear_points() -> None:
    line = np.column_stack([np.linspace(0, 1, 11), np.zeros(11)])
    np.testing.assert_allclose(simplify(line, 1e-6, closed=False), [[0, 0], [1, 0]])
    square = np.vstack([np.column_stack([np.linspace(0, 1, 5)[:-1], np.zeros(4)]),
                        np.column_stack([np.ones(4), np.linspace(0, 1, 5)[:-1]]),
                        np.column_stack([np.linspace(1, 0, 5)[:-1], np.ones(4)]),
                        np.column_stack([np.zeros(4), np.linspace(1, 0, 5)[:-1]])])
    assert as_set(simplify(square, 1e-6)) == as_set(UNIT)


def test_simplify_with_zero_tolerance_keeps_everything() -> None:
    p = np.random.default_rng(5).uniform(size=(20, 2))
    np.testing.assert_array_equal(simplify(p, 0.0), p)


def noisy_blob() -> NDArray[np.float64]:
    rng = np.random.default_rng(0)
    t = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    r = 1 + 0.3 * np.cos(3 * t)
    return np.column_stack([r * np.cos(t), r * np.sin(t)]) + rng.normal(0, 0.01, (60, 2))


def test_closed_simplify_does_not_depend_on_the_starting_vertex() -> None:
    p = noisy_blob()
    want = as_set(simplify(p, 0.05))
    for k in (7, 13, 30):
        assert as_set(simplify(np.roll(p, k, axis=0), 0.05)) == want


# ------------------------------------------------------------------ simplicity and distances

from itertools import combinations  # noqa: E402

from virtual_borders.core.geometry import (  # noqa: E402
    distance_to_polyline,
    self_intersections,
)


def brute_force_crossings(poly: NDArray[np.float64]) -> set[tuple[int, int]]:
    """Every edge pair tested exactly (rational-free but exact for small integer coordinates)."""

    def orient(p: NDArray[np.float64], q: NDArray[np.float64], r: NDArray[np.float64]) -> float:
        return float(np.sign((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])))

    def on(p: NDArray[np.float64], q: NDArray[np.float64], r: NDArray[np.float64]) -> bool:
        return bool(min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1]))

    n = len(poly)
    out = set()
    for i, j in combinations(range(n), 2):
        a, b, c, d = poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n]
        if j == i + 1 or (i == 0 and j == n - 1):
            d1, d2 = b - a, d - c
            if d1[0] * d2[1] - d1[1] * d2[0] == 0 and d1 @ d2 < 0:
                out.add((i, j))
            continue
        o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
        if (o1 * o2 < 0 and o3 * o4 < 0) or (o1 == 0 and on(a, b, c)) or (o2 == 0 and on(a, b, d)) \
                or (o3 == 0 and on(c, d, a)) or (o4 == 0 and on(c, d, b)):
            out.add((i, j))
    return out


def test_asymmetric_bow_tie_names_the_crossing() -> None:
    # The lobes do not cancel: the signed area is -0.15 m², so an area test alone accepts it.
    bow = np.array([[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 3.0]])
    assert abs(signed_area(bow)) > 0.1
    assert self_intersections(bow) == [(0, 2, (1.2, 1.2))]


def test_simple_polygons_have_no_crossings() -> None:
    assert self_intersections([[0, 0], [1, 0], [1, 1], [0, 1]]) == []
    assert self_intersections([[0, 0], [1, 0], [0.5, 1]]) == []
    assert self_intersections([[0, 0], [1, 0], [1, 0], [1, 1], [0, 0]]) == []  # duplicates and closing vertex


def test_touching_vertex_and_fold_back_count() -> None:
    # Vertex 3 touches edge 0; the second polygon doubles back along its first edge.
    assert [c[:2] for c in self_intersections([[0, 0], [4, 0], [4, 4], [2, 0], [0, 4]])] == [(0, 2), (0, 3)]
    assert (0, 1) in [c[:2] for c in self_intersections([[0, 0], [2, 0], [1, 0], [1, 1]])]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 5), st.integers(0, 5)), min_size=3, max_size=9))
def test_self_intersections_match_brute_force(points: list[tuple[int, int]]) -> None:
    poly = distinct_vertices(np.array(points, dtype=float))
    if len(poly) < 3:
        return
    assert {c[:2] for c in self_intersections(poly)} == brute_force_crossings(poly)


def test_self_intersections_on_20000_vertices() -> None:
    t = np.linspace(0.0, 2.0 * np.pi, 20_000, endpoint=False)
    r = 10.0 + 0.5 * np.sin(7 * t)
    ring = np.column_stack([r * np.cos(t), r * np.sin(t)])
    assert self_intersections(ring) == []
    # Swap two far-apart vertices: exactly the four edges at them now cross others.
    tangled = ring.copy()
    tangled[[100, 10_100]] = tangled[[10_100, 100]]
    found = self_intersections(tangled)
    assert found and all(i in (99, 100, 10_099, 10_100) or j in (99, 100, 10_099, 10_100) for i, j, _ in found)
    assert len(self_intersections(tangled, limit=1)) == 1


def test_distance_to_polyline() -> None:
    square = [[0, 0], [2, 0], [2, 2], [0, 2]]
    assert distance_to_polyline([1, 0], square) == 0.0
    assert distance_to_polyline([1, 0.5], square) == pytest.approx(0.5)
    assert distance_to_polyline([-1, 1], square) == pytest.approx(1.0)
    assert distance_to_polyline([1, -1], [[0, 0], [2, 0], [2, 2]], closed=False) == pytest.approx(1.0)
