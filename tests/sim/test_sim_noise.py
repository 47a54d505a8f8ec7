"""Odometry drift and the amcl-like localization error."""

from __future__ import annotations

import math

import numpy as np
import pytest

from virtual_borders.core.geometry import Pose2D
from virtual_borders.errors import ConfigError
from virtual_borders.sim.noise import LocalizationNoise, Localizer, Odometry, OdometryNoise
from virtual_borders.sim.robot import integrate_arc


def _drive(odom: Odometry, dt: float, seconds: float, v: float = 0.3, omega: float = 0.2) -> Pose2D:
    truth = Pose2D()
    for _ in range(round(seconds / dt)):
        after = integrate_arc(truth, v, omega, dt)
        odom.update(truth, after)
        truth = after
    return truth


def test_noise_free_odometry_is_exact() -> None:
    zero = OdometryNoise(0.0, 0.0, 0.0, 0.0)
    odom = Odometry(zero, np.random.default_rng(0), 1 / 60)
    truth = _drive(odom, 1 / 60, 10.0)
    assert odom.pose.as_tuple() == pytest.approx(truth.as_tuple(), abs=1e-9)


def test_odometry_drifts() -> None:
    odom = Odometry(OdometryNoise(), np.random.default_rng(1), 1 / 60)
    truth = _drive(odom, 1 / 60, 20.0)
    err = math.hypot(odom.pose.x - truth.x, odom.pose.y - truth.y)
    assert 1e-4 < err < 0.5


def _final_errors(hz: float, n: int) -> np.ndarray:
    errs = []
    for seed in range(n):
        odom = Odometry(OdometryNoise(), np.random.default_rng(seed), 1 / hz)
        truth = _drive(odom, 1 / hz, 10.0)
        errs.append((odom.pose.x - truth.x, odom.pose.y - truth.y))
    return np.asarray(errs)


def test_drift_does_not_depend_on_the_tick_rate() -> None:
    """The alphas are per odometry interval, scaled to the tick: 50 Hz and 200 Hz drift alike."""
    a = _final_errors(50.0, 60).std()
    b = _final_errors(200.0, 60).std()
    assert 0.6 < a / b < 1.6


def test_localization_error_has_the_configured_size() -> None:
    cfg = LocalizationNoise()
    rng = np.random.default_rng(3)
    truth = Pose2D(1.0, 1.0, 0.0)
    loc = Localizer(cfg, rng, truth, Pose2D())
    errs = []
    for k in range(4000):
        truth = Pose2D(1.0 + 0.05 * k, 1.0, 0.1 * math.sin(k / 10))
        loc.update(truth, truth)  # perfect odometry: the error is the localizer's alone
        est = loc.estimate(truth)
        errs.append((est.x - truth.x, est.y - truth.y, est.theta - truth.theta))
    e = np.asarray(errs)
    assert e[:, 0].std() == pytest.approx(cfg.sigma_xy_m, rel=0.25)
    assert e[:, 1].std() == pytest.approx(cfg.sigma_xy_m, rel=0.25)
    assert e[:, 2].std() == pytest.approx(math.radians(cfg.sigma_theta_deg), rel=0.25)
    # Correlated along the way: neighbouring updates (5 cm apart) barely differ.
    assert np.abs(np.diff(e[:, 0])).mean() < 0.3 * cfg.sigma_xy_m


def test_still_robot_gets_no_correction() -> None:
    loc = Localizer(LocalizationNoise(), np.random.default_rng(4), Pose2D(1, 1, 0), Pose2D())
    before = loc.map_from_odom
    assert not loc.update(Pose2D(1.001, 1.0, 0.0), Pose2D(0.001, 0.0, 0.0))
    assert loc.map_from_odom == before
    assert loc.update(Pose2D(1.5, 1.0, 0.0), Pose2D(0.5, 0.0, 0.0))


def test_estimate_chains_map_from_odom_and_odometry() -> None:
    loc = Localizer(LocalizationNoise(), np.random.default_rng(5), Pose2D(2, 1, 0.5), Pose2D(0.3, 0.1, 0.2))
    odom = Pose2D(0.7, -0.2, 0.4)
    est = loc.estimate(odom)
    assert est.as_tuple() == pytest.approx(loc.map_from_odom.compose(odom).as_tuple())


def test_bad_noise_values_are_config_errors() -> None:
    with pytest.raises(ConfigError, match="alpha1"):
        OdometryNoise(alpha1=-0.1)
    with pytest.raises(ConfigError, match="rate_hz"):
        LocalizationNoise(rate_hz=0.0)
