"""Border extraction from recorded paths: convex, non-convex, self-crossing, overshoot, failures."""

from __future__ import annotations

import numpy as np
import pytest

from virtual_borders.core.geometry import point_segment_distances, points_in_polygon, resample_polyline
from virtual_borders.errors import TeachingError
from virtual_borders.teaching.extraction import even_odd_area, extract_polygon, trim_closing_overshoot

TOL = 0.0125  # half a 2.5 cm cell


def _walk(corners: list[tuple[float, float]], spacing: float = 0.013, noise: float = 0.0, seed: int = 0) -> np.ndarray:
    path = resample_polyline(np.array(corners, dtype=float), spacing, closed=True)[:-1]
    rng = np.random.default_rng(seed)
    return path + rng.normal(0.0, noise, path.shape)


@pytest.mark.parametrize(
    ("name", "corners", "area"),
    [
        ("convex square", [(0, 0), (2, 0), (2, 2), (0, 2)], 4.0),
        ("convex pentagon", [(0, 0), (2, 0), (2.6, 1.2), (1, 2.2), (-0.5, 1.2)], None),
        ("non-convex L", [(0, 0), (3, 0), (3, 1), (1, 1), (1, 2.5), (0, 2.5)], 4.5),
        ("non-convex U", [(0, 0), (3, 0), (3, 2), (2, 2), (2, 0.7), (1, 0.7), (1, 2), (0, 2)], 4.7),
    ],
)
def test_simple_polygons(name: str, corners: list[tuple[float, float]], area: float | None) -> None:
    path = _walk(corners, noise=0.003)
    poly = extract_polygon(path, TOL, 0.05)
    # At most half a cell from every recorded point, with far fewer vertices than poses.
    assert point_segment_distances(path, poly).max() <= TOL + 1e-9
    assert len(poly) < len(path) / 5
    expected = area if area is not None else even_odd_area(np.array(corners, float), 1024)
    assert even_odd_area(poly, 512) == pytest.approx(expected, rel=0.02)


def test_self_crossing_figure_eight_keeps_both_lobes() -> None:
    # A bow tie: its two lobes wind opposite ways, so their shoelace areas cancel to ~0.
    path = _walk([(0.0, 0.0), (2.0, 2.0), (2.0, 0.0), (0.0, 2.0)], spacing=0.01)
    poly = extract_polygon(path, TOL, 0.05)
    inside = points_in_polygon([[0.2, 1.0], [1.8, 1.0], [1.0, 0.2], [1.0, 1.8]], poly)
    assert inside.tolist() == [True, True, False, False]
    assert even_odd_area(poly) == pytest.approx(2.0, rel=0.03)


def test_closing_overshoot_is_trimmed() -> None:
    square = _walk([(0, 0), (2, 0), (2, 2), (0, 2)], noise=0.002)
    extra = np.column_stack([np.linspace(0.02, 0.4, 30), np.full(30, 0.03)])  # past the start
    path = np.vstack([square, extra])
    trimmed = trim_closing_overshoot(path, 0.5)
    assert len(trimmed) == len(square)
    poly = extract_polygon(path, TOL, 0.05, close_distance_m=0.5)
    assert even_odd_area(poly, 512) == pytest.approx(4.0, rel=0.01)
    assert point_segment_distances(square, poly).max() <= TOL + 0.002


def test_open_or_short_loops_are_not_trimmed() -> None:
    u_shape = _walk([(0, 0), (3, 0), (3, 2), (0, 2)])[: -int(2.0 / 0.013)]  # stops 2 m short
    assert len(trim_closing_overshoot(u_shape, 0.5)) == len(u_shape)
    stops_short = _walk([(0, 0), (2, 0), (2, 2), (0, 2)])[:-20]
    assert len(trim_closing_overshoot(stops_short, 0.5)) == len(stops_short)


@pytest.mark.parametrize(
    ("path", "match"),
    [
        (np.zeros((0, 2)), "at least 3 distinct positions, got 0"),
        (np.array([[0.0, 0.0]] * 50), "at least 3 distinct positions, got 1"),
        (np.array([[0, 0], [1, 0], [0, 0], [1, 0.0]]), "at least 3 distinct positions, got 2"),
        (np.column_stack([np.linspace(0, 3, 100), np.zeros(100)]), "runs along a line"),
        (np.array([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]]), r"at least 0.05 m², got 0.01"),
        (np.array([[0, 0], [1, np.nan], [2, 2]]), "finite"),
    ],
)
def test_failures_have_a_clear_reason(path: np.ndarray, match: str) -> None:
    with pytest.raises(TeachingError, match=match):
        extract_polygon(path, TOL, 0.05)


def test_even_odd_area_of_degenerate_inputs() -> None:
    assert even_odd_area(np.array([[0, 0], [1, 1.0]])) == 0.0
    assert even_odd_area(np.array([[0, 0], [1, 0], [2, 0.0]])) == 0.0
