"""Differential-drive kinematics, limits, and the exact disc-against-cells collision test."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.errors import ConfigError
from virtual_borders.sim.robot import DiffDriveRobot, RobotConfig, integrate_arc
from virtual_borders.sim.world import CollisionChecker


def test_velocity_and_acceleration_limits() -> None:
    cfg = RobotConfig()
    robot = DiffDriveRobot(Pose2D(), cfg)
    dt = 1.0 / cfg.physics_hz
    robot.step(5.0, 10.0, dt)
    assert robot.v == pytest.approx(cfg.max_accel_m_s2 * dt)
    assert robot.omega == pytest.approx(cfg.max_alpha_rad_s2 * dt)
    for _ in range(int(3 * cfg.physics_hz)):
        robot.step(5.0, 10.0, dt)
    assert robot.v == pytest.approx(cfg.max_v_m_s)
    assert robot.omega == pytest.approx(cfg.max_omega_rad_s)


def test_arc_integration_closes_a_circle() -> None:
    # v = 0.5 m/s, omega = 0.5 rad/s: a circle of radius 1 m in 4 pi s.
    p = Pose2D(1.0, 2.0, 0.3)
    steps = 1000
    dt = 4 * math.pi / steps
    q = p
    for _ in range(steps):
        q = integrate_arc(q, 0.5, 0.5, dt)
    assert (q.x, q.y) == pytest.approx((p.x, p.y), abs=1e-9)
    half = integrate_arc(p, 0.5, 0.5, 2 * math.pi)
    # Half a turn: the diametrically opposite point, 2 m to the robot's left.
    assert (half.x, half.y) == pytest.approx((p.x - 2 * math.sin(0.3), p.y + 2 * math.cos(0.3)), abs=1e-9)


def test_config_rejects_slow_physics() -> None:
    with pytest.raises(ConfigError, match="physics_hz"):
        RobotConfig(physics_hz=20.0)


def _grid() -> OccupancyGrid:
    rng = np.random.default_rng(7)
    data = np.where(rng.random((40, 40)) < 0.03, 100, 0).astype(np.int8)
    return OccupancyGrid(data, 0.05, Pose2D(-1.0, -1.0, 0.0))


def _nearest(grid: OccupancyGrid, x: float, y: float) -> float:
    """Distance (m) from (x, y) to the nearest occupied square, cell by cell."""
    best = math.inf
    for iy, ix in zip(*np.nonzero(grid.data >= 65)):
        x0 = grid.origin.x + ix * grid.resolution
        y0 = grid.origin.y + iy * grid.resolution
        dx = max(x0 - x, 0.0, x - (x0 + grid.resolution))
        dy = max(y0 - y, 0.0, y - (y0 + grid.resolution))
        best = min(best, math.hypot(dx, dy))
    return best


def _brute(grid: OccupancyGrid, x: float, y: float, r: float) -> bool:
    return _nearest(grid, x, y) < r


GRID = _grid()
CHECKER = CollisionChecker(GRID, 0.18)


@settings(max_examples=150, deadline=None)
@given(st.floats(-1.2, 1.2), st.floats(-1.2, 1.2))
def test_collision_matches_brute_force(x: float, y: float) -> None:
    # A centre exactly at the clearance (to the last bits) is decided by rounding, differently in
    # metres and in cells (hypothesis found x = 0.3125, y = 0.33); test_collision_at_exact_clearance
    # pins the rule there.
    assume(abs(_nearest(GRID, x, y) - 0.18) > 1e-9)
    assert CHECKER.collides(x, y) == _brute(GRID, x, y, 0.18)


def test_collision_at_exact_clearance() -> None:
    data = np.zeros((20, 20), dtype=np.int8)
    data[10, 10] = 100  # the square [0.5, 0.55) x [0.5, 0.55) at 5 cm cells
    checker = CollisionChecker(OccupancyGrid(data, 0.05), 0.18)
    assert checker.collides(0.5 - 0.17, 0.52)
    assert not checker.collides(0.5 - 0.19, 0.52)
