"""GUIDE: the person leads the robot round every corner (see ``base``)."""

from __future__ import annotations

from ...core.geometry import FloatArray, Pose2D
from .base import _TANGENT_ANCHOR_M, Teacher, TeacherPhase, TeacherStyle, _Manoeuvre


class GuideTeacher(Teacher):
    """Keeps the cube ``lead_m`` ahead of the robot along the border, holds it past each corner
    until the robot stands on the corner and swings it round onto the next edge."""

    style = TeacherStyle.GUIDE
    # A hold past a corner inside a wall or a cupboard is pulled back onto the floor (base):
    # the robot then stops short of that corner and, once it has stood still for
    # ``stall_wait_s``, the person swings the cube round from there (``_reached``).
    swings_at_pace = False

    def _record(self, t: float, dt: float, robot: Pose2D) -> FloatArray:
        """Blue: ahead of the robot along the border, holding and swinging at corners."""
        cfg = self.config
        path = self.path
        here = robot.xy
        s, _ = path.project(here, self._s_robot - 0.2, self._s_robot + cfg.lead_m + 0.5)
        self._s_robot = max(self._s_robot, s)
        if self._manoeuvre is _Manoeuvre.WAIT:
            return self._pos if self._pos is not None else here
        if self._manoeuvre is _Manoeuvre.SWING:
            return self._swing_step(dt, robot, on_done=self._next_corner)
        corner = path.corners[self._corner]
        s_goal = self._s_robot + cfg.lead_m
        if s_goal <= corner.s or not corner.sharp:
            # Out on the tangent of a point a little ahead, not on the border itself: a follower
            # chasing a point on a curve cuts inside it by about lead²/2R, one chasing along the
            # tangent keeps to the curve.
            a = min(_TANGENT_ANCHOR_M, cfg.lead_m)
            desired = path.at(self._s_robot + a) + (cfg.lead_m - a) * path.tangent_at(self._s_robot + a)
        else:
            desired = corner.point + min(s_goal - corner.s, self.hold_m) * corner.e_in
        # Progress guards against taking the end of the loop (the first vertex) for reached at
        # the start, or a corner for reached from across a narrow part of the polygon.
        # A robot that stopped short of a hold pulled back against a wall, and stays there, is
        # as near as it gets: up to its stop distance short of the cube, which is at the corner.
        near = self._s_robot >= corner.s - 3.5 * cfg.corner_reach_m or (
            self._robot_stalled(t) and self._s_robot >= corner.s - self._robot_stop_m - 0.1
        )
        if not corner.sharp:
            # The loop closes on a smooth stretch: red once the robot is round, without a stop.
            if self._s_robot >= corner.s - cfg.corner_reach_m:
                self._begin_wait(t, TeacherPhase.FINISH)
        elif near and (not corner.final or self._s_robot > 0.5 * path.length) and self._reached(t, robot, corner.point):
            if corner.final:
                self._begin_wait(t, TeacherPhase.FINISH)
            else:
                self._start_swing(robot, corner.e_in, corner.e_out, on_straight=self._next_corner)
        return desired

