"""A differential-drive base with TurtleBot 2 (Kobuki) limits, integrated at a fixed rate."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..core.geometry import Pose2D, wrap_angle
from ..errors import ConfigError


@dataclass(frozen=True)
class RobotConfig:
    """Base limits and the physics rate.

    Defaults follow the Kobuki: 0.18 m radius, 0.7 m/s and 180 deg/s maximum, and the
    acceleration limits of its velocity smoother (1.0 m/s², 2.0 rad/s²). Commands older than
    ``command_timeout_s`` make the base brake to a stop, as the Kobuki's own watchdog does.
    """

    radius_m: float = 0.18
    max_v_m_s: float = 0.7
    max_omega_rad_s: float = math.pi
    max_accel_m_s2: float = 1.0
    max_alpha_rad_s2: float = 2.0
    physics_hz: float = 60.0
    command_timeout_s: float = 0.6

    def __post_init__(self) -> None:
        for name in (
            "radius_m",
            "max_v_m_s",
            "max_omega_rad_s",
            "max_accel_m_s2",
            "max_alpha_rad_s2",
            "command_timeout_s",
        ):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigError(f"robot.{name}: expected a finite number > 0, got {value!r}")
        if not (isinstance(self.physics_hz, (int, float)) and self.physics_hz >= 50):
            raise ConfigError(f"robot.physics_hz: expected a rate >= 50 Hz, got {self.physics_hz!r}")


class DiffDriveRobot:
    """The true state of the base: pose in the map frame, linear and angular velocity.

    ``step`` moves the velocities towards the command within the acceleration limits and then
    integrates the pose exactly along the resulting arc (constant v and omega over the step).
    """

    def __init__(self, pose: Pose2D, config: RobotConfig) -> None:
        self.config = config
        self.pose = pose
        self.v = 0.0
        self.omega = 0.0

    def step(self, v_cmd: float, omega_cmd: float, dt: float) -> Pose2D:
        """Advance ``dt`` seconds under the command (m/s, rad/s); returns the new true pose."""
        c = self.config
        v_target = min(max(v_cmd, -c.max_v_m_s), c.max_v_m_s)
        w_target = min(max(omega_cmd, -c.max_omega_rad_s), c.max_omega_rad_s)
        dv = c.max_accel_m_s2 * dt
        dw = c.max_alpha_rad_s2 * dt
        self.v += min(max(v_target - self.v, -dv), dv)
        self.omega += min(max(w_target - self.omega, -dw), dw)
        self.pose = integrate_arc(self.pose, self.v, self.omega, dt)
        return self.pose

    def stop(self) -> None:
        self.v = 0.0
        self.omega = 0.0


def integrate_arc(pose: Pose2D, v: float, omega: float, dt: float) -> Pose2D:
    """The pose after driving ``dt`` s at constant ``v`` (m/s) and ``omega`` (rad/s)."""
    th = pose.theta
    dth = omega * dt
    if abs(dth) < 1e-9:
        mid = th + 0.5 * dth
        return Pose2D(pose.x + v * dt * math.cos(mid), pose.y + v * dt * math.sin(mid), wrap_angle(th + dth))
    r = v / omega
    return Pose2D(
        pose.x + r * (math.sin(th + dth) - math.sin(th)),
        pose.y - r * (math.cos(th + dth) - math.cos(th)),
        wrap_angle(th + dth),
    )
