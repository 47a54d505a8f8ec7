"""Recording the pose history X_a:b in the map frame, and trails of observed points.

On a robot the map-frame pose is map_from_odom (localization, a few Hz, may jump) composed with
odom_from_base (wheel odometry, smooth, fast), each with its own timestamp. ``PoseRecorder``
accepts that pair, or an already composed pose, and keeps a pose only when it moved more than
``min_step_m`` from the last kept one: a robot standing still for a minute at 30 Hz must not add
1800 identical vertices to the border.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..core.geometry import FloatArray, Pose2D


@dataclass(frozen=True)
class StampedPose:
    """A pose with the time (s) it refers to, e.g. one tf transform."""

    pose: Pose2D
    t: float


def compose_stamped(
    map_from_odom: StampedPose, odom_from_base: StampedPose, max_age_s: float = 1.0
) -> StampedPose | None:
    """map_from_base at odom_from_base's time, or None when the localization is stale.

    map_from_odom changes slowly (it only absorbs odometry drift), so a correction up to
    ``max_age_s`` older than the odometry is still the best estimate, as tf does with a
    slightly future-dated map->odom. An older one means localization has stopped.
    """
    if odom_from_base.t - map_from_odom.t > max_age_s:
        return None
    return StampedPose(map_from_odom.pose.compose(odom_from_base.pose), odom_from_base.t)


class PointTrail:
    """Points (N, 2) with their times, thinned to at least ``min_step_m`` apart in sequence."""

    def __init__(self, min_step_m: float) -> None:
        self.min_step_m = float(min_step_m)
        self._points: list[tuple[float, float]] = []
        self._times: list[float] = []

    def __len__(self) -> int:
        return len(self._points)

    def clear(self) -> None:
        self._points.clear()
        self._times.clear()

    def add(self, t: float, point: ArrayLike, force: bool = False) -> bool:
        """Keep ``point`` (2,) if it is the first, lies ``min_step_m`` beyond the last kept one,
        or ``force``; out-of-order times are dropped. Returns whether it was kept."""
        x, y = (float(c) for c in np.asarray(point, dtype=np.float64).reshape(2))
        if not (math.isfinite(x) and math.isfinite(y)):
            return False
        if self._times and t < self._times[-1]:
            return False
        if self._points and not force:
            lx, ly = self._points[-1]
            if math.hypot(x - lx, y - ly) <= self.min_step_m:
                return False
        if self._points and self._points[-1] == (x, y):
            return False
        self._points.append((x, y))
        self._times.append(float(t))
        return True

    @property
    def points(self) -> FloatArray:
        """The kept points (N, 2), metres."""
        return np.array(self._points, dtype=np.float64).reshape(-1, 2)

    def newest_first(self, length_m: float, spacing_m: float) -> list[tuple[float, float]]:
        """The kept points from the newest back along the last ``length_m`` of the trail, at
        least ``spacing_m`` apart along it (the newest always)."""
        out: list[tuple[float, float]] = []
        run = since = 0.0
        prev: tuple[float, float] | None = None
        for p in reversed(self._points):
            if prev is not None:
                step = math.hypot(p[0] - prev[0], p[1] - prev[1])
                run += step
                since += step
                if run > length_m + 1e-9:
                    break
            if prev is None or since >= spacing_m - 1e-9:
                out.append(p)
                since = 0.0
            prev = p
        return out

    @property
    def times(self) -> FloatArray:
        """Times (N,) of the kept points, seconds."""
        return np.array(self._times, dtype=np.float64)


class PoseRecorder:
    """The robot's map-frame pose history while recording."""

    def __init__(self, min_step_m: float) -> None:
        self._trail = PointTrail(min_step_m)
        self._headings: list[float] = []

    def __len__(self) -> int:
        return len(self._trail)

    @property
    def min_step_m(self) -> float:
        return self._trail.min_step_m

    def clear(self) -> None:
        self._trail.clear()
        self._headings.clear()

    def add(self, t: float, map_from_base: Pose2D, force: bool = False) -> bool:
        """Record an already composed map-frame pose at time ``t``; returns whether it was kept."""
        kept = self._trail.add(t, (map_from_base.x, map_from_base.y), force=force)
        if kept:
            self._headings.append(map_from_base.theta)
        return kept

    def add_transforms(
        self, map_from_odom: StampedPose, odom_from_base: StampedPose, max_age_s: float = 1.0
    ) -> bool:
        """Record map_from_odom ∘ odom_from_base; skipped (False) when localization is stale."""
        stamped = compose_stamped(map_from_odom, odom_from_base, max_age_s)
        if stamped is None:
            return False
        return self.add(stamped.t, stamped.pose)

    @property
    def path(self) -> FloatArray:
        """Recorded positions (N, 2) in the map frame, metres."""
        return self._trail.points

    @property
    def times(self) -> FloatArray:
        return self._trail.times

    @property
    def poses(self) -> list[Pose2D]:
        return [Pose2D(float(x), float(y), th) for (x, y), th in zip(self.path, self._headings)]
