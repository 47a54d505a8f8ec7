"""OccupancyGrid: nav_msgs semantics, cell <-> world conversions (rotated origins too), immutability."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from virtual_borders import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from virtual_borders.core.geometry import Pose2D


def test_constants_follow_nav_msgs() -> None:
    assert (UNKNOWN, FREE, OCCUPIED) == (-1, 0, 100)


def test_filled_grid_geometry() -> None:
    g = OccupancyGrid.filled(7, 3, 0.05, value=-1, origin=Pose2D(1.0, 2.0, 0.5))
    assert (g.width, g.height, g.shape) == (7, 3, (3, 7))
    assert g.data.shape == (3, 7)
    assert g.data.dtype == np.int8
    assert np.all(g.data == -1)
    assert g.origin == Pose2D(1.0, 2.0, 0.5)
    assert OccupancyGrid.filled(2, 2, 1.0).origin == Pose2D()


def test_row_zero_is_the_lowest_y() -> None:
    data = np.zeros((3, 4), dtype=np.int8)
    data[0, 1] = 100  # row 0, column 1
    data[2, 3] = 50
    g = OccupancyGrid(data, 0.5, Pose2D(-1.0, -1.0, 0.0))
    # Row 0 spans y in [-1.0, -0.5); column 1 spans x in [-0.5, 0.0).
    np.testing.assert_array_equal(g.cell_from_world([[-0.25, -0.75]]), [[1, 0]])
    assert g.values_at([[-0.25, -0.75], [0.75, 0.25], [-0.9, 0.4]]).tolist() == [100, 50, 0]
    np.testing.assert_allclose(g.world_from_cell([[1, 0], [3, 2]]), [[-0.25, -0.75], [0.75, 0.25]])


def test_origin_is_the_lower_left_corner_of_cell_zero() -> None:
    g = OccupancyGrid.filled(4, 4, 0.25, origin=Pose2D(2.0, 3.0, 0.0))
    cells = g.cell_from_world([[2.0, 3.0], [2.2499, 3.2499], [2.25, 3.25]])
    np.testing.assert_array_equal(cells, [[0, 0], [0, 0], [1, 1]])
    np.testing.assert_allclose(g.grid_from_world([[2.0, 3.0], [2.5, 3.125]]), [[0.0, 0.0], [2.0, 0.5]])
    # Just left of / below the origin is outside the map.
    cells = g.cell_from_world([[1.99, 3.1], [2.1, 2.99]])
    np.testing.assert_array_equal(cells, [[-1, 0], [0, -1]])
    assert not g.in_bounds(cells).any()


def test_rotated_origin_quarter_turn() -> None:
    # Yaw +90°: the grid's u (columns) axis points along map +y, its v (rows) axis along map -x.
    g = OccupancyGrid.filled(5, 4, 1.0, origin=Pose2D(1.0, 1.0, math.pi / 2))
    np.testing.assert_allclose(g.world_from_cell([[0, 0], [2, 1]]), [[0.5, 1.5], [-0.5, 3.5]], atol=1e-12)
    np.testing.assert_array_equal(g.cell_from_world([[-0.5, 3.5], [0.9, 1.1]]), [[2, 1], [0, 0]])
    np.testing.assert_allclose(g.extent(), [[1, 1], [1, 6], [-3, 6], [-3, 1]], atol=1e-12)


origins = st.builds(
    Pose2D,
    st.floats(-100, 100, allow_nan=False),
    st.floats(-100, 100, allow_nan=False),
    st.floats(-math.pi, math.pi, allow_nan=False),
)


@settings(max_examples=200, deadline=None)
@given(
    origin=origins,
    res=st.floats(0.01, 2.0),
    cells=st.lists(st.tuples(st.integers(-50, 500), st.integers(-50, 500)), min_size=1, max_size=20),
)
def test_cell_world_round_trip(origin: Pose2D, res: float, cells: list[tuple[int, int]]) -> None:
    g = OccupancyGrid.filled(10, 10, res, origin=origin)
    c = np.array(cells, dtype=np.int64)
    centres = g.world_from_cell(c)
    np.testing.assert_array_equal(g.cell_from_world(centres), c)
    assert g.cell_from_world(centres).dtype == np.int64
    # Continuous coordinates round-trip too, and centres sit at +0.5.
    np.testing.assert_allclose(g.grid_from_world(centres), c + 0.5, atol=1e-6)
    np.testing.assert_allclose(g.world_from_grid(g.grid_from_world(centres)), centres, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(origin=origins, res=st.floats(0.01, 2.0), du=st.floats(0.01, 0.99), dv=st.floats(0.01, 0.99))
def test_every_point_of_a_cell_maps_to_that_cell(origin: Pose2D, res: float, du: float, dv: float) -> None:
    g = OccupancyGrid.filled(10, 10, res, origin=origin)
    p = g.world_from_grid([[3 + du, 7 + dv]])
    np.testing.assert_array_equal(g.cell_from_world(p), [[3, 7]])
    # Distance from the origin is preserved by the rotation.
    d = math.hypot(p[0, 0] - origin.x, p[0, 1] - origin.y)
    assert d == pytest.approx(res * math.hypot(3 + du, 7 + dv), rel=1e-9)


def test_in_bounds_and_values_at_outside() -> None:
    g = OccupancyGrid.filled(3, 2, 1.0, value=0)
    np.testing.assert_array_equal(
        g.in_bounds([[0, 0], [2, 1], [3, 0], [0, 2], [-1, 0], [0, -1]]), [True, True, False, False, False, False]
    )
    assert g.values_at([[0.5, 0.5], [5.0, 0.5], [0.5, -0.1]]).tolist() == [0, -1, -1]
    assert g.values_at([[5.0, 0.5]], outside=100).tolist() == [100]


def test_data_is_read_only() -> None:
    g = OccupancyGrid.filled(3, 3, 1.0)
    assert not g.data.flags.writeable
    with pytest.raises(ValueError):
        g.data[0, 0] = 100
    with pytest.raises(AttributeError):
        g.resolution = 2.0  # type: ignore[misc]


def test_other_integer_dtypes_are_converted_to_int8() -> None:
    g = OccupancyGrid(np.array([[0, 100], [-1, 50]], dtype=np.int64), 1.0)
    assert g.data.dtype == np.int8
    assert g.data.tolist() == [[0, 100], [-1, 50]]


@pytest.mark.parametrize("res", [0.0, -0.05, math.nan, math.inf])
def test_bad_resolution_is_refused(res: float) -> None:
    with pytest.raises(ValueError, match="resolution"):
        OccupancyGrid.filled(2, 2, res)


@pytest.mark.parametrize("origin", [Pose2D(math.nan, 0, 0), Pose2D(0, math.inf, 0), Pose2D(0, 0, math.nan)])
def test_non_finite_origin_is_refused(origin: Pose2D) -> None:
    with pytest.raises(ValueError, match="origin"):
        OccupancyGrid.filled(2, 2, 0.1, origin=origin)


def test_data_must_be_two_dimensional() -> None:
    with pytest.raises(ValueError, match="2-D"):
        OccupancyGrid(np.zeros((2, 2, 2), dtype=np.int8), 1.0)


def test_with_data_keeps_geometry_and_checks_shape() -> None:
    g = OccupancyGrid.filled(4, 3, 0.1, origin=Pose2D(1, 2, 0.3))
    h = g.with_data(np.full((3, 4), 100, dtype=np.int8))
    assert h.same_geometry(g)
    assert np.all(h.data == 100)
    assert np.all(g.data == 0)
    with pytest.raises(ValueError, match="shape"):
        g.with_data(np.zeros((4, 3), dtype=np.int8))


def test_equality_compares_geometry_and_cells() -> None:
    a = OccupancyGrid.filled(4, 3, 0.1)
    assert a == OccupancyGrid.filled(4, 3, 0.1)
    assert a != OccupancyGrid.filled(4, 3, 0.1, value=100)
    assert a != OccupancyGrid.filled(4, 3, 0.2)
    assert a != OccupancyGrid.filled(4, 3, 0.1, origin=Pose2D(0.1, 0, 0))
    assert a != OccupancyGrid.filled(3, 4, 0.1)
    assert a != "grid"


def test_counts() -> None:
    g = OccupancyGrid(np.array([[-1, 0, 0, 100], [65, 64, 1, -1]], dtype=np.int8), 1.0)
    assert g.counts() == {"free": 2, "occupied": 2, "intermediate": 2, "unknown": 2}
    assert sum(g.counts().values()) == g.data.size


def test_extent_of_an_unrotated_grid() -> None:
    g = OccupancyGrid.filled(4, 2, 0.5, origin=Pose2D(-1.0, 3.0, 0.0))
    np.testing.assert_allclose(g.extent(), [[-1, 3], [1, 3], [1, 4], [-1, 4]])
