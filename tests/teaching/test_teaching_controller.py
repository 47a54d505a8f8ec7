"""The follow controller: direction, speed profile, limits, deadband, stalls."""

from __future__ import annotations

import math

import numpy as np
import pytest

from virtual_borders.errors import ConfigError
from virtual_borders.teaching.config import ControllerConfig, TeachingConfig
from virtual_borders.teaching.controller import FollowController, FollowMode, desired_command

CFG = ControllerConfig()


def test_straight_ahead_speed_rises_with_distance_beyond_stop() -> None:
    speeds = [desired_command([r, 0.0], FollowMode.FOLLOW, CFG).v for r in (0.3, 0.5, 0.6, 0.7, 2.0, 5.0)]
    assert speeds[0] == 0.0 and speeds[1] == 0.0
    assert speeds[2] == pytest.approx(CFG.gain_v * 0.1)
    assert speeds[2] < speeds[3] < speeds[4]
    assert speeds[4] == speeds[5] == CFG.v_max
    assert desired_command([2.0, 0.0], FollowMode.FOLLOW, CFG).omega == 0.0


def test_turns_towards_target_and_slows_off_axis() -> None:
    left = desired_command([1.5, 1.0], FollowMode.FOLLOW, CFG)
    right = desired_command([1.5, -1.0], FollowMode.FOLLOW, CFG)
    ahead = desired_command([math.hypot(1.5, 1.0), 0.0], FollowMode.FOLLOW, CFG)
    assert left.omega > 0 > right.omega
    assert left.v == pytest.approx(right.v) and 0 < left.v < ahead.v
    behind = desired_command([-1.0, 0.1], FollowMode.FOLLOW, CFG)
    assert behind.v == 0.0 and abs(behind.omega) == CFG.omega_max


def test_turn_mode_turns_on_the_spot_with_deadband() -> None:
    c = desired_command([1.0, 1.0], FollowMode.TURN, CFG)
    assert c.v == 0.0 and c.omega == pytest.approx(min(CFG.omega_max, CFG.gain_omega * math.pi / 4))
    tiny = desired_command([1.0, math.tan(CFG.heading_deadband_rad / 2)], FollowMode.TURN, CFG)
    assert tiny.omega == 0.0 and tiny.v == 0.0


def test_keep_off_backs_away_from_a_cube_put_down_close_by_and_never_otherwise() -> None:
    near = CFG.keep_off_range_m - 0.1
    c = desired_command([near, 0.0], FollowMode.TURN, CFG)
    assert c.v == pytest.approx(-min(CFG.back_off_speed_m_s, CFG.gain_v * 0.1)) and c.omega == 0.0
    # Facing it first: a cube off to the side is turned to before the robot backs.
    assert desired_command([0.0, near], FollowMode.TURN, CFG).v == 0.0
    assert desired_command([CFG.keep_off_range_m + 0.05, 0.0], FollowMode.TURN, CFG).v == 0.0
    # Following never backs; switched off (0), keep-off only turns.
    assert desired_command([0.2, 0.0], FollowMode.FOLLOW, CFG).v == 0.0
    off = ControllerConfig(keep_off_range_m=0.0)
    assert desired_command([near, 0.0], FollowMode.TURN, off).v == 0.0


def test_stop_mode_and_lost_target_give_zero() -> None:
    assert desired_command([2.0, 0.0], FollowMode.STOP, CFG).is_zero
    assert desired_command(None, FollowMode.FOLLOW, CFG).is_zero


def test_acceleration_limits_and_ramp_down() -> None:
    ctl = FollowController(CFG)
    dt = 0.05
    vs, ws = [], []
    for k in range(60):
        c = ctl.command(k * dt, [3.0, 3.0], FollowMode.FOLLOW)
        vs.append(c.v)
        ws.append(c.omega)
    dv = np.diff([0.0, *vs])
    dw = np.diff([0.0, *ws])
    assert np.all(np.abs(dv[1:]) <= CFG.accel_v * dt + 1e-12)
    assert np.all(np.abs(dw[1:]) <= CFG.accel_omega * dt + 1e-12)
    assert max(vs) <= CFG.v_max and max(ws) <= CFG.omega_max
    # Target lost: decelerate within the limits to a stop.
    t = 60 * dt
    prev = vs[-1]
    for k in range(100):
        c = ctl.command(t + k * dt, None, FollowMode.FOLLOW)
        assert prev - c.v <= CFG.accel_v * dt + 1e-12
        prev = c.v
    assert c.is_zero


def test_stall_restarts_from_rest() -> None:
    ctl = FollowController(CFG)
    for k in range(40):
        c = ctl.command(0.1 * k, [3.0, 0.0], FollowMode.FOLLOW)
    assert c.v == pytest.approx(CFG.v_max)
    after = ctl.command(0.1 * 39 + 5.0, [3.0, 0.0], FollowMode.FOLLOW)
    assert after.v <= CFG.accel_v * 0.1 + 1e-12


def test_config_validation_names_the_field() -> None:
    with pytest.raises(ConfigError, match=r"ControllerConfig.v_max: expected a finite number > 0, got -1"):
        ControllerConfig(v_max=-1)
    with pytest.raises(ConfigError, match="done_after_still_s"):
        TeachingConfig(done_after_still_s=float("nan"))
    with pytest.raises(ConfigError, match="keep_off_method"):
        TeachingConfig(keep_off_method="exact")  # type: ignore[arg-type]
    assert ControllerConfig(stop_distance_m=0.0).stop_distance_m == 0.0
