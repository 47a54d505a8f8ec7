"""The border model: validation at construction, the paper's side rule, with_side, replace."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from virtual_borders import Border, BorderError, KeepOffSide
from virtual_borders.core.border import interior_point
from virtual_borders.core.geometry import point_in_polygon, signed_area

SQUARE = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]])
# An L shape: its bounding-box centre (1.5, 1.5) lies outside it.
ELL = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 1.0], [1.0, 1.0], [1.0, 3.0], [0.0, 3.0]])


def pt(x: float, y: float) -> NDArray[np.float64]:
    return np.array([x, y])


def test_valid_border_keeps_its_fields() -> None:
    b = Border(SQUARE, seed=pt(1.0, 0.5), value=60, id="b7", created=12.5, source="cli", meta={"k": 1})
    np.testing.assert_array_equal(b.polygon, SQUARE)
    np.testing.assert_array_equal(b.seed, [1.0, 0.5])
    assert (b.value, b.id, b.created, b.source, b.meta) == (60, "b7", 12.5, "cli", {"k": 1})
    assert b.polygon.dtype == np.float64
    assert b.seed.shape == (2,)
    assert b.length == pytest.approx(6.0)
    assert b.area == pytest.approx(2.0)


def test_default_value_is_lethal() -> None:
    assert Border(SQUARE, seed=pt(1.0, 0.5)).value == 100


def test_polygon_and_seed_are_read_only_and_detached_from_the_input() -> None:
    poly = SQUARE.copy()
    seed = np.array([1.0, 0.5])
    b = Border(poly, seed=seed)
    with pytest.raises(ValueError):
        b.polygon[0, 0] = 9.0
    with pytest.raises(ValueError):
        b.seed[0] = 9.0
    poly[0, 0] = 9.0
    seed[0] = 9.0
    assert b.polygon[0, 0] == 0.0
    assert b.seed[0] == 1.0


def test_repeated_closing_vertex_and_consecutive_duplicates_are_dropped() -> None:
    closed = np.vstack([SQUARE[:2], SQUARE[1:2], SQUARE[2:], SQUARE[:1]])
    b = Border(closed, seed=pt(1.0, 0.5))
    np.testing.assert_array_equal(b.polygon, SQUARE)


@pytest.mark.parametrize(
    ("polygon", "fragment"),
    [
        ([[0, 0], [1, 0]], "at least 3 distinct points, got 2"),
        ([[0, 0], [1, 0], [0, 0], [1, 0]], "at least 3 distinct points, got 2"),
        ([[0, 0], [0, 0], [0, 0]], "at least 3 distinct points, got 1"),
        ([[0, 0], [1, 1], [2, 2], [3, 3]], "non-zero area"),  # collinear
        ([[0, 0], [1, 0], [1, 1e-9]], "non-zero area"),  # a sliver far below 1e-6 m²
        ([[0, 0], [1, 0], [1, 1], [0, 1], [1, 0]], None),  # a real polygon: must be accepted
    ],
)
def test_polygon_validation(polygon: list[list[float]], fragment: str | None) -> None:
    if fragment is None:
        Border(np.array(polygon, dtype=float), seed=pt(0.5, 0.2))
        return
    with pytest.raises(BorderError, match=fragment):
        Border(np.array(polygon, dtype=float), seed=pt(0.5, 0.5), id="b3")
    with pytest.raises(BorderError, match="b3"):
        Border(np.array(polygon, dtype=float), seed=pt(0.5, 0.5), id="b3")


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_polygon_or_seed_is_refused(bad: float) -> None:
    poly = SQUARE.copy()
    poly[2, 1] = bad
    with pytest.raises(BorderError, match="finite"):
        Border(poly, seed=pt(1.0, 0.5))
    with pytest.raises(BorderError, match="finite"):
        Border(SQUARE, seed=pt(bad, 0.5))


@pytest.mark.parametrize(
    ("polygon", "seed", "fragment"),
    [
        (np.zeros((4, 3)), (0.0, 0.0), "shape"),
        (np.zeros(8), (0.0, 0.0), "shape"),
        (SQUARE, (1.0, 2.0, 3.0), "seed: expected 2 numbers, got 3"),
        (SQUARE, (1.0,), "seed: expected 2 numbers, got 1"),
        ([["a", "b"], ["c", "d"], ["e", "f"]], (0.0, 0.0), "numbers"),
    ],
)
def test_bad_shapes_are_border_errors(polygon: object, seed: object, fragment: str) -> None:
    with pytest.raises(BorderError, match=fragment):
        Border(polygon, seed=seed)  # type: ignore[arg-type]


@pytest.mark.parametrize("value", [0, -1, 101, 1000, 50.0, "100", None])
def test_bad_value_is_refused(value: object) -> None:
    with pytest.raises(BorderError, match="value"):
        Border(SQUARE, seed=pt(1.0, 0.5), value=value)  # type: ignore[arg-type]


@pytest.mark.parametrize("value", [1, 65, 100, np.int8(100), np.int64(7)])
def test_values_1_to_100_are_accepted_as_int(value: int) -> None:
    b = Border(SQUARE, seed=pt(1.0, 0.5), value=value)
    assert b.value == int(value)
    assert type(b.value) is int


def test_side_follows_the_seed() -> None:
    assert Border(SQUARE, seed=pt(1.0, 0.5)).side is KeepOffSide.INSIDE
    assert Border(SQUARE, seed=pt(3.0, 0.5)).side is KeepOffSide.OUTSIDE
    # A non-convex border: the notch of the L is outside.
    assert Border(ELL, seed=pt(2.0, 2.0)).side is KeepOffSide.OUTSIDE
    assert Border(ELL, seed=pt(0.5, 2.5)).side is KeepOffSide.INSIDE
    # Self-crossing path: even-odd, the doubly covered part is outside.
    bow = np.array([[0, 0], [2, 0], [2, 2], [0, 2], [0, 0], [1, 1], [3, 1], [3, 3], [1, 3], [1, 1]], dtype=float)
    assert Border(bow, seed=pt(1.5, 1.5)).side is KeepOffSide.OUTSIDE
    assert Border(bow, seed=pt(0.5, 0.5)).side is KeepOffSide.INSIDE


def test_side_of_a_seed_on_the_boundary_follows_the_half_open_rule() -> None:
    # PNPOLY counts the left and bottom edges as inside, the right and top as outside.
    assert Border(SQUARE, seed=pt(0.0, 0.5)).side is KeepOffSide.INSIDE
    assert Border(SQUARE, seed=pt(2.0, 0.5)).side is KeepOffSide.OUTSIDE
    assert Border(SQUARE, seed=pt(1.0, 1.0)).side is KeepOffSide.OUTSIDE


@pytest.mark.parametrize("side", list(KeepOffSide))
@pytest.mark.parametrize("polygon", [SQUARE, ELL, ELL[::-1], ELL * 1e-2 + 5.0])
def test_with_side_gives_the_requested_side(polygon: NDArray[np.float64], side: KeepOffSide) -> None:
    b = Border.with_side(polygon, side, value=70, id="x", source="test")
    assert b.side is side
    assert (b.value, b.id, b.source) == (70, "x", "test")


def star(radii: list[float], phase: float, centre: tuple[float, float]) -> NDArray[np.float64]:
    n = len(radii)
    ang = phase + 2 * np.pi * np.arange(n) / n
    r = np.asarray(radii)
    return np.column_stack([centre[0] + r * np.cos(ang), centre[1] + r * np.sin(ang)])


@settings(max_examples=200, deadline=None)
@given(
    radii=st.lists(st.floats(0.05, 10.0), min_size=3, max_size=20),
    phase=st.floats(0.0, 2 * math.pi),
    centre=st.tuples(st.floats(-100, 100), st.floats(-100, 100)),
    convex=st.booleans(),
    side=st.sampled_from(list(KeepOffSide)),
)
def test_with_side_for_random_convex_and_non_convex_polygons(
    radii: list[float], phase: float, centre: tuple[float, float], convex: bool, side: KeepOffSide
) -> None:
    if convex:
        radii = [radii[0]] * len(radii)  # a regular polygon
    poly = star(radii, phase, centre)
    assume(abs(signed_area(poly)) > 1e-4)
    b = Border.with_side(poly, side)
    assert b.side is side
    assert point_in_polygon(b.seed, poly) == (side is KeepOffSide.INSIDE)


@settings(max_examples=200, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(3, 30),
    side=st.sampled_from(list(KeepOffSide)),
)
def test_with_side_for_random_self_crossing_paths(seed: int, n: int, side: KeepOffSide) -> None:
    poly = np.random.default_rng(seed).uniform(-3.0, 3.0, size=(n, 2))
    assume(abs(signed_area(poly)) > 1e-3)
    assert Border.with_side(poly, side).side is side


def test_interior_point_is_inside() -> None:
    for poly in (SQUARE, ELL, ELL[::-1]):
        assert point_in_polygon(interior_point(poly), poly)


def test_with_side_of_a_degenerate_polygon_is_a_border_error() -> None:
    with pytest.raises(BorderError):
        Border.with_side(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]), KeepOffSide.INSIDE)
    with pytest.raises(BorderError):
        Border.with_side(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]), KeepOffSide.OUTSIDE)
    with pytest.raises(BorderError):
        Border.with_side(np.array([[0.0, 0.0], [1.0, 1.0]]), KeepOffSide.INSIDE)


def test_replace_changes_one_field_and_revalidates() -> None:
    a = Border(SQUARE, seed=pt(1.0, 0.5), id="b1", source="cli", meta={"k": [1]})
    b = a.replace(id="b2", created=5.0)
    assert (b.id, b.created, b.source, b.value) == ("b2", 5.0, "cli", 100)
    np.testing.assert_array_equal(b.polygon, a.polygon)
    assert (a.id, a.created) == ("b1", 0.0)
    # The side is recomputed from the new seed.
    c = a.replace(seed=np.array([5.0, 5.0]))
    assert (a.side, c.side) == (KeepOffSide.INSIDE, KeepOffSide.OUTSIDE)
    # meta is copied: changing the new border's meta leaves the old one alone.
    b.meta["new"] = True
    assert "new" not in a.meta
    with pytest.raises(BorderError):
        a.replace(value=0)
    with pytest.raises(BorderError):
        a.replace(polygon=np.array([[0.0, 0.0], [1.0, 0.0]]))


def test_border_is_frozen() -> None:
    b = Border(SQUARE, seed=pt(1.0, 0.5))
    with pytest.raises(AttributeError):
        b.value = 5  # type: ignore[misc]


# ---------------------------------------------------------------- numbers and self-crossings

import warnings  # noqa: E402

from virtual_borders.core.border import check_simple  # noqa: E402


@pytest.mark.parametrize("big", [1e300, -1e300, 1e308, -1e308, 2e6])
def test_huge_coordinates_are_one_error_without_numpy_warnings(big: float) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow RuntimeWarning would fail the test
        with pytest.raises(BorderError, match=r"polygon: expected coordinates within ±1e\+06 m"):
            Border(np.array([[big, 0.0], [1.0, 1.0], [1.0, 0.0]]), seed=pt(0.9, 0.5))
        with pytest.raises(BorderError, match="within ±1e"):
            Border.with_side(np.array([[big, 0.0], [1.0, 1.0], [-big, 0.0]]), KeepOffSide.OUTSIDE)
        with pytest.raises(BorderError, match="seed: expected coordinates within"):
            Border(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), seed=pt(big, 0.0))


@pytest.mark.parametrize("value", [True, False, 50.0, "50", np.bool_(True)])
def test_value_must_be_an_integer(value: object) -> None:
    with pytest.raises(BorderError, match=r"value: expected an integer in 1\.\.100"):
        Border(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), seed=pt(0.9, 0.5), value=value)  # type: ignore[arg-type]
    assert Border(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), seed=pt(0.9, 0.5), value=np.int64(40)).value == 40


def test_symmetric_bow_tie_is_reported_as_self_intersecting_not_zero_area() -> None:
    bow = np.array([[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]])  # signed area exactly 0
    with pytest.raises(BorderError) as info:
        Border(bow, seed=pt(1.5, 1.0), id="b7")
    msg = str(info.value)
    assert "self-intersecting" in msg and "segments 0 and 2" in msg and "(1, 1)" in msg
    assert "area" not in msg


def test_check_simple_names_the_crossing_of_an_asymmetric_bow_tie() -> None:
    bow = np.array([[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 3.0]])
    Border(bow, seed=pt(1.8, 1.0))  # a Border may cross itself (taught paths do); apply may not
    with pytest.raises(BorderError, match=r"segments 0 and 2 .* meet at \(1.2, 1.2\)"):
        check_simple(bow)
    assert check_simple([[0, 0], [1, 0], [1, 1]]).shape == (3, 2)
