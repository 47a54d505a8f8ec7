"""Out-and-back excursions in a recorded path (a corner overshot and walked back, a step back, a
pause) are cut before the border is judged; narrow borders and genuine crossings are kept."""

from __future__ import annotations

import numpy as np
import pytest

from virtual_borders.core.geometry import points_in_polygon, resample_polyline
from virtual_borders.errors import TeachingError
from virtual_borders.teaching.config import TeachingConfig
from virtual_borders.teaching.extraction import even_odd_area, extract_polygon, remove_retraces

CFG = TeachingConfig()
STEP = 0.0125  # the recorder's step: half a 2.5 cm cell


def _line(*corners: tuple[float, float]) -> np.ndarray:
    return resample_polyline(np.array(corners, dtype=float), STEP, closed=False)


def _extract(path: np.ndarray) -> np.ndarray:
    """The session's polygon path with its default settings."""
    return extract_polygon(
        path,
        tolerance_m=CFG.simplify_tolerance_cells * 0.025,
        min_area_m2=CFG.min_area_m2,
        close_distance_m=CFG.close_loop_distance_m,
        max_loop_m2=CFG.max_crossing_loop_m2,
        retrace_width_m=CFG.retrace_width_m,
        max_retrace_leg_m=CFG.max_retrace_leg_m,
    )


def _region_iou(a: np.ndarray, b: np.ndarray) -> float:
    lo = np.minimum(a.min(axis=0), b.min(axis=0)) - 0.1
    hi = np.maximum(a.max(axis=0), b.max(axis=0)) + 0.1
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0], 0.01), np.arange(lo[1], hi[1], 0.01))
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    ia, ib = points_in_polygon(pts, a), points_in_polygon(pts, b)
    return float(np.count_nonzero(ia & ib)) / float(np.count_nonzero(ia | ib))


SQUARE = np.array([[1.0, 1.0], [3.0, 1.0], [3.0, 3.0], [1.0, 3.0]])


def _square_with_overshoot(seed: int, over_m: float, offset_m: float) -> np.ndarray:
    """Walk the square from (1, 1), overshoot the corner (3, 3) by ``over_m`` along the edge
    just walked, come back ``offset_m`` beside the outgoing leg, and close past the start."""
    rng = np.random.default_rng(seed)
    path = np.vstack(
        [
            _line((1, 1), (3, 1), (3, 3)),
            _line((3, 3), (3, 3 + over_m)),
            _line((3 + offset_m, 3 + over_m), (3, 3)),
            _line((3, 3), (1, 3), (1, 1), (1.3, 1)),
        ]
    )
    # Detection noise per point plus a slowly drifting localization error.
    drift = 0.015 * np.sin(np.arange(len(path))[:, None] / 60.0 + rng.uniform(0, 6, 2))
    return path + rng.normal(0.0, 0.004, path.shape) + drift


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize(("over_m", "offset_m"), [(0.2, 0.02), (0.4, -0.04), (0.8, 0.05)])
def test_square_with_an_overshot_corner_is_the_square(seed: int, over_m: float, offset_m: float) -> None:
    path = _square_with_overshoot(seed, over_m, offset_m)
    poly = _extract(path)
    assert _region_iou(poly, SQUARE) >= 0.95
    # The spike is gone, not just thin: nothing of the polygon reaches up the overshoot.
    assert poly[:, 1].max() < 3.06


def test_overshoot_is_replaced_by_the_point_it_returned_to() -> None:
    out = _line((0, 0), (1, 0), (1.5, 0))  # 0.5 m past the corner (1, 0) ...
    back = _line((1.5, 0.03), (1.0, 0.0))  # ... and back, 3 cm beside
    on = _line((1.0, 0.0), (1.0, 1.0))[1:]
    kept = remove_retraces(np.vstack([out, back, on]), CFG.retrace_width_m, CFG.max_retrace_leg_m)
    assert kept[:, 0].max() <= 1.0 + CFG.retrace_width_m  # the tip at x = 1.5 is cut
    # The corner stays, to within about two recorder steps (the cut joins the legs there).
    assert np.hypot(*(kept - [1.0, 0.0]).T).min() <= 2.5 * STEP


def test_back_step_and_pause_are_collapsed() -> None:
    rng = np.random.default_rng(1)
    path = np.vstack(
        [
            _line((0, 0), (1.0, 0)),
            _line((1.0, 0.0), (0.75, 0.02)),  # a step back along the line ...
            _line((0.75, 0.02), (1.0, 0.0)),  # ... and on again
            np.array([1.0, 0.0]) + rng.normal(0.0, 0.01, (60, 2)),  # standing, shuffling
            _line((1.0, 0.0), (2.0, 0.0)),
        ]
    )
    kept = remove_retraces(path, CFG.retrace_width_m, CFG.max_retrace_leg_m)
    # What is left moves on along the line: it never goes back by more than the shuffling
    # (1 cm sigma; jitter that never leaves the width is left to the simplification).
    x = kept[:, 0]
    assert np.all(np.maximum.accumulate(x) - x <= 0.05)
    assert len(kept) <= len(path) - 35  # the 0.25 m step back and forth (40 points) is gone


def test_a_thin_strip_survives() -> None:
    # A strip 0.3 m wide: its long sides are legs 0.3 m apart, far from retracing each other.
    corners = [(0.0, 0.0), (2.5, 0.0), (2.5, 0.3), (0.0, 0.3)]
    path = resample_polyline(np.array(corners), STEP, closed=True)
    path = path + np.random.default_rng(2).normal(0.0, 0.004, path.shape)
    poly = _extract(path)
    assert even_odd_area(poly, 512) == pytest.approx(0.75, rel=0.04)
    assert _region_iou(poly, np.array(corners)) >= 0.93


def test_a_small_square_survives() -> None:
    # The whole loop returns to its start: a small border is not an excursion of itself.
    corners = np.array([(0.0, 0.0), (0.4, 0.0), (0.4, 0.4), (0.0, 0.4)])
    path = resample_polyline(corners, STEP, closed=True)
    poly = _extract(path)
    assert _region_iou(poly, corners) >= 0.95


def test_a_genuine_figure_eight_still_fails() -> None:
    path = resample_polyline(np.array([(0.0, 0.0), (2.0, 2.0), (2.0, 0.0), (0.0, 2.0)]), STEP, closed=True)
    with pytest.raises(TeachingError, match="crosses itself"):
        _extract(path)


def test_switched_off_keeps_the_path() -> None:
    path = _square_with_overshoot(0, 0.4, 0.03)
    assert np.array_equal(remove_retraces(path, 0.0, CFG.max_retrace_leg_m), path)
