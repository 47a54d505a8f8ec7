"""The follow controller: a target in base_link -> a velocity command (v, omega).

Pure and clock-free: the caller passes the time of every command; the controller only remembers
its previous command to honour the acceleration limits.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import ArrayLike

from .config import ControllerConfig


@dataclass(frozen=True)
class VelocityCommand:
    """A base_link twist: forward speed ``v`` (m/s) and turn rate ``omega`` (rad/s, + = left)."""

    v: float = 0.0
    omega: float = 0.0

    @property
    def is_zero(self) -> bool:
        return self.v == 0.0 and self.omega == 0.0


STOP = VelocityCommand(0.0, 0.0)

# A function that caps a command (e.g. to what the obstacle guard allows at the current pose).
Limit = Callable[[VelocityCommand], VelocityCommand]

# The step assumed for the first command after a start or a stall (s): one 10 Hz control period.
_RESTART_DT_S = 0.1


class FollowMode(Enum):
    """STOP: come to rest. FOLLOW: drive towards the target and halt at the stop distance.
    TURN: turn on the spot to face the target (the paper's Keep Off behaviour), backing away
    from one nearer than ``keep_off_range_m``."""

    STOP = "stop"
    FOLLOW = "follow"
    TURN = "turn"


def desired_command(
    target: ArrayLike | None, mode: FollowMode, config: ControllerConfig, stop_distance: float | None = None
) -> VelocityCommand:
    """The unlimited command for a target (2,) in base_link (x forward, y left, metres).

    Inside the stop distance (``stop_distance``, default the config's) the robot only turns to
    face the target, so a person who stepped round it is never lost from view."""
    stop = config.stop_distance_m if stop_distance is None else stop_distance
    if target is None or mode is FollowMode.STOP:
        return STOP
    x, y = (float(c) for c in np.asarray(target, dtype=np.float64).reshape(2))
    rng = math.hypot(x, y)
    bearing = math.atan2(y, x) if rng > 0 else 0.0
    v = 0.0
    # Off-axis targets slow the robot so it turns first instead of sweeping a wide arc.
    alignment = max(0.0, 1.0 - abs(bearing) / config.turn_in_place_bearing_rad)
    if mode is FollowMode.FOLLOW:
        v = min(config.v_max, config.gain_v * max(0.0, rng - stop)) * alignment
    elif mode is FollowMode.TURN and rng < config.keep_off_range_m:
        # Make room: back away from a cube put down close by, facing it.
        v = -min(config.back_off_speed_m_s, config.gain_v * (config.keep_off_range_m - rng)) * alignment
    omega = _clamp(config.gain_omega * bearing, config.omega_max)
    if v == 0.0 and abs(bearing) < config.heading_deadband_rad:
        omega = 0.0
    return VelocityCommand(v, omega)


class FollowController:
    """Turns towards the target, speed rising with the distance beyond the stop distance,
    clamped to velocity and acceleration limits."""

    def __init__(self, config: ControllerConfig | None = None) -> None:
        self.config = config or ControllerConfig()
        self._last: VelocityCommand = STOP
        self._last_t: float | None = None

    def reset(self) -> None:
        """Forget the previous command: the next one ramps up from rest."""
        self._last = STOP
        self._last_t = None

    def command(
        self,
        t: float,
        target: ArrayLike | None,
        mode: FollowMode,
        stop_distance: float | None = None,
        limit: Limit | None = None,
    ) -> VelocityCommand:
        """The command at time ``t`` (s) for ``target`` (2,) in base_link, or None when lost.
        ``limit`` (e.g. the obstacle guard) caps the wanted command and, as a hard brake that may
        exceed the comfortable deceleration, the command sent."""
        return self.drive(t, desired_command(target, mode, self.config, stop_distance), limit)

    def drive(self, t: float, want: VelocityCommand, limit: Limit | None = None) -> VelocityCommand:
        """``want`` at time ``t`` within the acceleration limits (and ``limit``, see ``command``)."""
        cfg = self.config
        if limit is not None:
            want = limit(want)
        if self._last_t is None or not (0.0 <= t - self._last_t <= cfg.stale_after_s):
            # After a stall the base has stopped on its own watchdog; ramp from rest over one
            # nominal step rather than from a command that is no longer true.
            prev, dt = STOP, min(cfg.stale_after_s, _RESTART_DT_S)
        else:
            prev, dt = self._last, t - self._last_t
        v = prev.v + _clamp(want.v - prev.v, cfg.accel_v * dt)
        omega = prev.omega + _clamp(want.omega - prev.omega, cfg.accel_omega * dt)
        out = VelocityCommand(v, omega)
        if limit is not None:
            out = limit(out)
        self._last, self._last_t = out, t
        return out


def _clamp(x: float, limit: float) -> float:
    return max(-limit, min(limit, x))
