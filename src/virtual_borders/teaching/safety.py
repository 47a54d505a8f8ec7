"""Obstacle-aware following: the largest speed at which the robot disc can still stop short of the
prior's mapped obstacles.

``ObstacleGuard`` is built once per prior (a Euclidean distance transform of its occupied cells)
and then answers per command in microseconds: march along the arc the command would drive,
stepping by the clearance that is left (sphere tracing), find the free distance D before the disc
plus margin touches an occupied cell, and allow at most v = sqrt(2 a D), the speed from which the
base can brake to rest within D. Turning on the spot never moves the disc, so it is always
allowed: a robot stopped by the guard can still turn to face the person.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.geometry import Pose2D
from ..core.grid import OccupancyGrid
from .controller import VelocityCommand

# Cells at or above this value are obstacles (nav2's default lethal threshold; the simulator's
# collision rule and the metrics use the same number).
OBSTACLE_VALUE = 65


class ObstacleGuard:
    """Limits commands so the disc (``radius`` + ``margin``) never enters an occupied cell of
    ``grid``. Off the map counts as free (nothing is known there), as in the simulator."""

    def __init__(self, grid: OccupancyGrid, radius: float, margin: float) -> None:
        import cv2  # lazily: only a session with a prior needs it

        self.grid = grid
        self.keep = float(radius) + float(margin)
        occupied = np.asarray(grid.data >= OBSTACLE_VALUE)
        self.has_obstacles = bool(occupied.any())
        free = np.where(occupied, 0, 255).astype(np.uint8)
        dist = cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        # Distance from any point of a cell to the nearest point of an occupied cell is at least
        # the centre distance less one cell diagonal: a lower bound, in metres.
        self._clear = np.maximum(0.0, (dist - math.sqrt(2.0)) * grid.resolution).astype(np.float64)
        self._c = math.cos(grid.origin.theta)
        self._s = math.sin(grid.origin.theta)

    def clearance(self, x: float, y: float) -> float:
        """A lower bound of the distance (m) from (x, y) to the nearest occupied cell."""
        g = self.grid
        dx, dy = x - g.origin.x, y - g.origin.y
        u = (self._c * dx + self._s * dy) / g.resolution
        v = (-self._s * dx + self._c * dy) / g.resolution
        ix, iy = math.floor(u), math.floor(v)
        if not (0 <= ix < g.width and 0 <= iy < g.height):
            return math.inf
        # Bilinear between cell centres, so the clearance changes within a cell too (a robot
        # too close must be able to tell a move away from a move closer).
        fu, fv = u - 0.5, v - 0.5
        x0, y0 = math.floor(fu), math.floor(fv)
        ax, ay = fu - x0, fv - y0
        x0c, x1c = min(max(x0, 0), g.width - 1), min(max(x0 + 1, 0), g.width - 1)
        y0c, y1c = min(max(y0, 0), g.height - 1), min(max(y0 + 1, 0), g.height - 1)
        c = self._clear
        top = (1 - ax) * c[y0c, x0c] + ax * c[y0c, x1c]
        bottom = (1 - ax) * c[y1c, x0c] + ax * c[y1c, x1c]
        return float((1 - ay) * top + ay * bottom)

    def free_distance(self, pose: Pose2D, direction: float, curvature: float, horizon: float) -> float:
        """How far (m, up to ``horizon``) the disc can travel along the arc of ``curvature`` (1/m)
        from ``pose``, forwards (``direction`` +1) or backwards (-1), before its clearance falls
        below ``keep``. A disc already too close may move only where the clearance grows."""
        if not self.has_obstacles:
            return horizon
        prev = self.clearance(pose.x, pose.y)
        inside = prev < self.keep  # already too close: only ways out are allowed
        step_min = 0.5 * self.grid.resolution
        s = 0.0
        for _ in range(200):
            if s >= horizon:
                break
            # 0.8 of the clearance left: the field is a cell-wise lower bound, not exactly
            # 1-Lipschitz, so a full step could land just past the boundary.
            step = step_min if inside else max(step_min, 0.8 * (prev - self.keep))
            s_next = min(horizon, s + step)
            x, y = _along(pose, direction * s_next, curvature)
            c = self.clearance(x, y)
            if (inside and c < prev - 1e-9) or (not inside and c < self.keep):
                return s
            if inside and c >= self.keep:
                inside = False
            s, prev = s_next, c
        return min(s, horizon)

    def limit(
        self,
        pose: Pose2D,
        command: VelocityCommand,
        decel: float,
        horizon: float,
        cache: dict[float, float] | None = None,
    ) -> VelocityCommand:
        """``command`` with its forward speed capped so the robot can brake at ``decel`` (m/s²)
        before the disc reaches an obstacle; the turn rate is kept. ``cache`` (direction -> free
        distance) lets the wanted and the sent command of one step share one trace."""
        v = command.v
        if v == 0.0 or not self.has_obstacles:
            return command
        direction = 1.0 if v > 0 else -1.0
        d = cache.get(direction) if cache is not None else None
        if d is None:
            d = self.free_distance(pose, direction, command.omega / v, horizon)
            if cache is not None:
                cache[direction] = d
        v_safe = math.sqrt(2.0 * decel * d)
        if abs(v) <= v_safe:
            return command
        return VelocityCommand(math.copysign(v_safe, v) if v_safe > 1e-3 else 0.0, command.omega)


def _along(pose: Pose2D, s: float, curvature: float) -> tuple[float, float]:
    """The position after driving signed arc length ``s`` with ``curvature`` from ``pose``."""
    th = pose.theta
    if abs(curvature) < 1e-6:
        return pose.x + s * math.cos(th), pose.y + s * math.sin(th)
    dth = s * curvature
    r = 1.0 / curvature
    return pose.x + r * (math.sin(th + dth) - math.sin(th)), pose.y - r * (math.cos(th + dth) - math.cos(th))
