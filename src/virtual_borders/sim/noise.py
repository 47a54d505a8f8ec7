"""Odometry and localization error models: what the robot believes about its pose.

The chain is the one of a ROS robot running amcl: wheel odometry gives ``odom_from_base``, which
drifts; a localizer publishes ``map_from_odom`` a few times a second; the pose estimate the
teaching session records is ``map_from_odom ∘ odom_from_base``, never the true pose.

Reasoning behind the defaults
-----------------------------
*Odometry* follows the odometry motion model of Thrun, Burgard and Fox (Probabilistic Robotics,
table 5.6), in the form ROS amcl uses: the true motion between two instants is split into a
rotation δrot1, a translation δtrans and a rotation δrot2, and each reported part is off by a zero
mean Gaussian error of variance ``alpha1·δrot² + alpha2·δtrans²`` (rotations) and
``alpha3·δtrans² + alpha4·(δrot1² + δrot2²)`` (translation). The model's variance grows with the
square of the step, so applied naively per physics tick its drift would shrink as the tick rate
grows; the alphas here are therefore defined per odometry interval of ``interval_s`` (0.1 s, a
Kobuki's odometry at 10 Hz is a typical amcl input cadence) and scaled to the tick, which keeps the
drift rate-independent. The defaults (alpha1 0.01, alpha2 0.001 rad²/m², alpha3 0.01,
alpha4 0.001 m²/rad²) give about 2 cm of along-track error and 0.5 deg of heading drift per metre
at 0.3 m/s, and about 1.5 deg per quarter turn on the spot: a Kobuki with its gyro on a smooth
floor.

*Localization* is not simulated as a particle filter. What the teaching sees of amcl is an error
of a few centimetres and 1-2 degrees that changes slowly: amcl integrates a new scan only after the
robot moved ``update_min_d`` or turned ``update_min_a``, and its particle cloud then shifts a
little. So the map-frame error (ex, ey, etheta) is a first-order Gauss-Markov process indexed by
motion, not by time: at each update (``rate_hz``, only if the robot moved at least
``update_min_d_m`` or turned ``update_min_a_deg`` since the last one) it decays by
``rho = exp(-(moved / correlation_length_m + turned / correlation_angle_deg))`` and is refreshed
by ``sqrt(1 - rho²)`` times fresh noise, so its standard deviation stays ``sigma_xy_m`` per axis
and ``sigma_theta_deg``. Defaults: 3 cm per axis (about 4 cm radial rms) and 1.5 deg, decorrelating
over about 1 m of travel or 90 deg of turning, updated at 5 Hz. These are the figures reported for
amcl with a 2-D laser in office-sized rooms, and they are consistent with the paper, whose
97.9 % cell agreement in a 6.1 m x 3.5 m room means border errors of a few centimetres. A still
robot gets no update, as with amcl, so its estimate stops moving: this is what lets the paper's
"the robot has not moved for 10 s" end a teaching. Between updates the estimate follows the
drifting odometry and jumps a little at the next correction, as amcl's map->odom does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core.geometry import Pose2D, wrap_angle
from ..errors import ConfigError


def _check_non_negative(
    section: str, owner: object, positive: tuple[str, ...] = (), skip: tuple[str, ...] = ()
) -> None:
    for name, value in vars(owner).items():
        if name in skip:
            continue
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        ok = ok and (value > 0 if name in positive else value >= 0)
        if not ok:
            bound = "> 0" if name in positive else ">= 0"
            raise ConfigError(f"{section}.{name}: expected a finite number {bound}, got {value!r}")


@dataclass(frozen=True)
class OdometryNoise:
    """The alpha1..alpha4 of the odometry motion model, per odometry interval of ``interval_s``."""

    alpha1: float = 0.01
    alpha2: float = 0.001
    alpha3: float = 0.01
    alpha4: float = 0.001
    interval_s: float = 0.1

    def __post_init__(self) -> None:
        _check_non_negative("noise.odometry", self, positive=("interval_s",))


@dataclass(frozen=True)
class LocalizationJump:
    """A fault injected into localization: at trial time ``t_s`` the published map->odom jumps
    by (``dx_m``, ``dy_m``, ``dtheta_deg``) in the map frame (a relocalization gone wrong, a tf
    glitch); after ``back_after_s`` seconds it jumps back (None: it stays). What a pose-jump
    guard in the teaching has to catch."""

    t_s: float
    dx_m: float = 0.0
    dy_m: float = 0.0
    dtheta_deg: float = 0.0
    back_after_s: float | None = None

    def __post_init__(self) -> None:
        for name in ("t_s", "dx_m", "dy_m", "dtheta_deg"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ConfigError(f"noise.localization.jump.{name}: expected a finite number, got {v!r}")
        if self.t_s < 0:
            raise ConfigError(f"noise.localization.jump.t_s: expected a time >= 0, got {self.t_s!r}")
        b = self.back_after_s
        if b is not None and (isinstance(b, bool) or not (isinstance(b, (int, float)) and math.isfinite(b) and b > 0)):
            raise ConfigError(f"noise.localization.jump.back_after_s: expected a number > 0 or null, got {b!r}")

    def offset(self, t: float) -> Pose2D | None:
        """The map-frame correction applied at trial time ``t`` (s), None when none is."""
        if t < self.t_s or (self.back_after_s is not None and t >= self.t_s + self.back_after_s):
            return None
        return Pose2D(self.dx_m, self.dy_m, math.radians(self.dtheta_deg))


@dataclass(frozen=True)
class LocalizationNoise:
    """The amcl-like map-frame error model (see the module docstring for the reasoning).
    ``jump``: an optional injected fault (``LocalizationJump``), e.g. ``jump: {t_s: 20, dx_m: 2}``."""

    sigma_xy_m: float = 0.03
    sigma_theta_deg: float = 1.5
    correlation_length_m: float = 1.0
    correlation_angle_deg: float = 90.0
    rate_hz: float = 5.0
    update_min_d_m: float = 0.02
    update_min_a_deg: float = 2.0
    jump: LocalizationJump | None = None

    def __post_init__(self) -> None:
        _check_non_negative(
            "noise.localization",
            self,
            positive=("correlation_length_m", "correlation_angle_deg", "rate_hz"),
            skip=("jump",),
        )
        if self.jump is not None and not isinstance(self.jump, LocalizationJump):
            raise ConfigError(f"noise.localization.jump: expected a mapping {{t_s, dx_m, ...}}, got {self.jump!r}")


@dataclass(frozen=True)
class NoiseConfig:
    """Odometry and localization error models."""

    odometry: OdometryNoise = field(default_factory=OdometryNoise)
    localization: LocalizationNoise = field(default_factory=LocalizationNoise)


class Odometry:
    """Wheel odometry ``odom_from_base``: the true motion of every tick with motion-model noise."""

    def __init__(self, config: OdometryNoise, rng: np.random.Generator, dt: float) -> None:
        self.config = config
        self._rng = rng
        # Scales the per-interval variances to one tick (see the module docstring).
        self._scale = config.interval_s / dt
        self.pose = Pose2D()

    def update(self, before: Pose2D, after: Pose2D) -> Pose2D:
        """Add the true motion from ``before`` to ``after`` (map frame) with noise; returns the
        new ``odom_from_base``."""
        dx, dy = after.x - before.x, after.y - before.y
        trans = math.hypot(dx, dy)
        rot1 = 0.0 if trans < 1e-9 else wrap_angle(math.atan2(dy, dx) - before.theta)
        rot2 = wrap_angle(after.theta - before.theta - rot1)
        if trans == 0.0 and rot2 == 0.0:
            return self.pose
        # Driving backwards is a small rot1 plus a negative translation, not a half turn.
        n1 = min(abs(rot1), abs(math.pi - abs(rot1)))
        n2 = min(abs(rot2), abs(math.pi - abs(rot2)))
        a = self.config
        k = self._scale
        e = self._rng.standard_normal(3)
        rot1_hat = rot1 + e[0] * math.sqrt(k * (a.alpha1 * n1 * n1 + a.alpha2 * trans * trans))
        trans_hat = trans + e[1] * math.sqrt(k * (a.alpha3 * trans * trans + a.alpha4 * (n1 * n1 + n2 * n2)))
        rot2_hat = rot2 + e[2] * math.sqrt(k * (a.alpha1 * n2 * n2 + a.alpha2 * trans * trans))
        p = self.pose
        heading = p.theta + rot1_hat
        self.pose = Pose2D(
            p.x + trans_hat * math.cos(heading),
            p.y + trans_hat * math.sin(heading),
            wrap_angle(p.theta + rot1_hat + rot2_hat),
        )
        return self.pose


class Localizer:
    """An amcl stand-in: keeps ``map_from_odom`` such that the estimate carries a slowly varying
    error (see the module docstring). Call ``update`` at ``rate_hz``."""

    def __init__(
        self,
        config: LocalizationNoise,
        rng: np.random.Generator,
        true_pose: Pose2D,
        odom_pose: Pose2D,
    ) -> None:
        self.config = config
        self._rng = rng
        self._sigma = np.array([config.sigma_xy_m, config.sigma_xy_m, math.radians(config.sigma_theta_deg)])
        # Started from the stationary distribution: the initial pose is no better known.
        self.error = self._sigma * rng.standard_normal(3)
        self._last = true_pose
        self.map_from_odom = self._correct(true_pose, odom_pose)
        self.updates = 0

    def _correct(self, true_pose: Pose2D, odom_pose: Pose2D) -> Pose2D:
        est = Pose2D(
            true_pose.x + float(self.error[0]),
            true_pose.y + float(self.error[1]),
            wrap_angle(true_pose.theta + float(self.error[2])),
        )
        return est.compose(odom_pose.inverse())

    def update(self, true_pose: Pose2D, odom_pose: Pose2D) -> bool:
        """One localizer cycle; returns whether it published a new correction."""
        c = self.config
        moved = math.hypot(true_pose.x - self._last.x, true_pose.y - self._last.y)
        turned = abs(wrap_angle(true_pose.theta - self._last.theta))
        if moved < c.update_min_d_m and turned < math.radians(c.update_min_a_deg):
            return False
        rho = math.exp(-(moved / c.correlation_length_m + turned / math.radians(c.correlation_angle_deg)))
        fresh = self._sigma * self._rng.standard_normal(3)
        self.error = rho * self.error + math.sqrt(max(0.0, 1.0 - rho * rho)) * fresh
        self.map_from_odom = self._correct(true_pose, odom_pose)
        self._last = true_pose
        self.updates += 1
        return True

    def estimate(self, odom_pose: Pose2D) -> Pose2D:
        """The pose estimate in the map frame: ``map_from_odom ∘ odom_from_base``."""
        return self.map_from_odom.compose(odom_pose)
