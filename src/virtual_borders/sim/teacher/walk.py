"""WALK: the person walks along the border line with the cube on it (see ``base``)."""

from __future__ import annotations

import math

import numpy as np

from ...core.geometry import FloatArray, Pose2D
from .base import Teacher, TeacherPhase, TeacherStyle, _Manoeuvre

# How much farther than ``lead_m`` the person walks on from a robot that stands still (m).
_STALL_EXTRA_M = 0.5
# How far beyond the camera's nearest visible floor a point still counts as at the robot (m).
_NEAR_EXTRA_M = 0.05


class WalkTeacher(Teacher):
    """Walks the border line at walking pace, waiting while the robot lags (more than
    ``lead_m`` from the cube's next position, or that position out of the robot's view); when
    the robot has stood still for ``stall_wait_s`` (it waits at an obstacle or cannot turn into
    an acute corner, or the next stretch lies inside its stop distance) the person walks on 0.5 m
    along the border, which may free it, waits again, and so on, never more than 0.5 m beyond the
    lead distance from the robot. To close the loop the person
    walks on past the start until the robot stands on it."""

    style = TeacherStyle.WALK
    holds_on_free_floor = True
    swings_at_pace = True

    _stall_walked = 0.0
    _stall_since = -1.0

    def _may_step(self, t: float, robot: Pose2D, p: FloatArray, step_m: float) -> bool:
        """Whether the person steps on to ``p`` (2,) now. The person waits on the robot by how
        far away it is, not by its progress along the border: a follower that cuts a corner is
        never "level" with the person on the line."""
        gap = float(np.hypot(*(p - robot.xy)))
        if gap <= self.config.lead_m and self._in_view(robot, p):
            return True
        if gap < self.view.min_range_m + _NEAR_EXTRA_M:
            # The next point of the line lies at the robot's bumper, nearer than the camera sees
            # the floor (the robot has caught up, or stands on a corner the person overshot and
            # came back to): a person walks on rather than hold the cube there. Held there, the
            # cube is only ever seen at the edge of the view, the robot turns after it and the
            # two circle each other for good.
            return True
        if not self._robot_stalled(t):
            return False
        # A robot that stands still (it waits at an obstacle, or cannot turn into an acute
        # corner) gets the cube a little farther on, held where it sees it (``_advance`` clamps
        # it into the view), which turns it or frees it; then the person waits again.
        # Another 0.5 m for every further ``stall_wait_s`` the robot stays put: whatever holds it
        # (a target inside its stop distance at a small border's corner), the person moves on.
        epoch = self._still_since + self.config.stall_wait_s * math.floor(
            (t - self._still_since) / self.config.stall_wait_s
        )
        if self._stall_since != epoch:
            self._stall_since, self._stall_walked = epoch, 0.0
        if self._stall_walked + step_m > _STALL_EXTRA_M or gap > self.config.lead_m + _STALL_EXTRA_M:
            return False
        self._stall_walked += step_m
        return True

    def _record(self, t: float, dt: float, robot: Pose2D) -> FloatArray:
        """Blue, WALK: along the border line at walking pace, waiting while the robot lags; once
        round, on past the start until the robot (stopping short of the cube) stands on it."""
        cfg = self.config
        path = self.path
        assert self._pos is not None
        s_r, _ = path.project(robot.xy, self._s_robot - 0.2, self._s_robot + cfg.lead_m + 0.5)
        self._s_robot = max(self._s_robot, s_r)
        if self._s_cube is None:
            # The lead left the cube on the first edge a little ahead of the robot.
            self._s_cube, _ = path.project(self._pos, 0.0, min(path.length, 2.0 * cfg.lead_m + 1.0))
        if self._manoeuvre is _Manoeuvre.WAIT:
            return self._pos
        end = path.length + self.hold_m
        if self._s_cube < end:
            nxt = min(end, self._s_cube + self._pace() * dt)
            if self._may_step(t, robot, path.at(nxt), nxt - self._s_cube):
                self._s_cube = nxt
        else:
            gap = float(np.hypot(*(self._pos - robot.xy)))
            if self._robot_still(t) or gap <= self._robot_stop_m + 0.03:
                self._begin_wait(t, TeacherPhase.FINISH)
        return path.at(self._s_cube)

