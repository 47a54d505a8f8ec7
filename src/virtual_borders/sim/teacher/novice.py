"""NOVICE: an unpractised person who walks the border like WALK, but unevenly (see
``base.NoviceConfig`` for the settings)."""

from __future__ import annotations

import math

import numpy as np

from ...core.geometry import FloatArray, Pose2D
from .base import Corner, TeacherPhase, TeacherStyle
from .walk import WalkTeacher

# How quickly the pace follows a newly chosen one (s): a person speeds up or slows down over
# about a second, not at once.
_PACE_TAU_S = 1.0


class NoviceTeacher(WalkTeacher):
    """WALK with the habits of a person who has never taught a robot:

    * the pace wanders between ``novice.speed_min_m_s`` and ``speed_max_m_s``;
    * the person pauses now and then (the pace drops to zero for a while);
    * the cube is carried: its height wanders between the floor and ``height_max_m``, kept below
      the top of the camera's view at its distance (a person watching the robot's reaction keeps
      the cube where it reacts; put down to show the keep-off side, it lies on the floor);
    * the cube is hidden now and then (legs, furniture) while the person walks on;
    * at a sharp corner the person may walk on past it and come back.

    The person still waits for the robot like WALK (and walks on after ``stall_wait_s`` when the
    robot stands still). All of it is drawn from the teacher's generator, so a seed fixes it."""

    style = TeacherStyle.NOVICE
    walks_while_hidden = True

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        nc = self.config.novice
        rng = self._rng
        self._pace_now = float(rng.uniform(nc.speed_min_m_s, nc.speed_max_m_s))
        self._pace_goal = self._pace_now
        self._next_pace_t = float(rng.exponential(nc.speed_change_s))
        self._pause_until = -math.inf
        self._next_pause_t = float(rng.exponential(nc.pause_every_s))
        self._hide_until = -math.inf
        self._next_hide_t = float(rng.exponential(nc.hide_every_s))
        self._height_state = float(rng.standard_normal())
        self._detour: list[FloatArray] | None = None
        self._detour_pos: FloatArray | None = None
        self._corners_decided: set[int] = set()

    # ------------------------------------------------------------------ habits

    def _update_style(self, t: float, dt: float) -> None:
        nc = self.config.novice
        rng = self._rng
        if t >= self._next_pace_t:
            self._pace_goal = float(rng.uniform(nc.speed_min_m_s, nc.speed_max_m_s))
            self._next_pace_t = t + float(rng.exponential(nc.speed_change_s))
        if dt > 0:
            a = 1.0 - math.exp(-dt / _PACE_TAU_S)
            self._pace_now += a * (self._pace_goal - self._pace_now)
            rho = math.exp(-dt / nc.height_tau_s)
            self._height_state = rho * self._height_state + math.sqrt(1.0 - rho * rho) * float(
                rng.standard_normal()
            )
        if t >= self._next_pause_t:
            self._pause_until = t + float(rng.uniform(nc.pause_min_s, nc.pause_max_s))
            self._next_pause_t = self._pause_until + float(rng.exponential(nc.pause_every_s))
        if t >= self._next_hide_t:
            self._hide_until = t + float(rng.uniform(nc.hide_min_s, nc.hide_max_s))
            self._next_hide_t = self._hide_until + float(rng.exponential(nc.hide_every_s))

    def _pace(self) -> float:
        if self._t is not None and self._t < self._pause_until:
            return 0.0
        return self._pace_now

    def _hidden(self, t: float, dt: float) -> bool:
        # Only while there is something to show: the keep-off cube lies on the floor in view.
        carried = self.phase in (TeacherPhase.LEAD, TeacherPhase.RECORD, TeacherPhase.FINISH)
        return super()._hidden(t, dt) or (carried and t < self._hide_until)

    def _height(self, robot: Pose2D, pos: FloatArray) -> float:
        half = 0.5 * self.cube.size_m
        if self.phase in (TeacherPhase.HOLD, TeacherPhase.CANCELLED):
            return half
        nc = self.config.novice
        # A bounded wander: the state is a unit Gaussian process, squashed into the range.
        frac = 1.0 / (1.0 + math.exp(-1.5 * self._height_state))
        want = half + frac * max(0.0, nc.height_max_m - half)
        rng = float(np.hypot(*(pos - robot.xy)))
        top = self.view.top_height(rng) - half - nc.height_margin_m
        return max(half, min(want, top))

    # ------------------------------------------------------------------ overshooting corners

    def _record(self, t: float, dt: float, robot: Pose2D) -> FloatArray:
        if self._detour is not None:
            return self._walk_detour(t, dt, robot)
        before = self._s_cube
        out = super()._record(t, dt, robot)
        after = self._s_cube
        if before is None or after is None or after <= before:
            return out
        for k, corner in enumerate(self.path.corners):
            if k in self._corners_decided or not corner.sharp or corner.final or not before < corner.s <= after:
                continue
            self._corners_decided.add(k)
            if float(self._rng.random()) < self.config.novice.overshoot_probability:
                return self._begin_detour(corner)
        return out

    def _begin_detour(self, corner: Corner) -> FloatArray:
        nc = self.config.novice
        length = float(self._rng.uniform(nc.overshoot_min_m, nc.overshoot_max_m))
        self._s_cube = corner.s
        self._detour = [corner.point + length * corner.e_in, corner.point.copy()]
        self._detour_pos = corner.point.copy()
        self.log.append((self._t or 0.0, f"overshoots a corner by {length:.2f} m"))
        return self._detour_pos.copy()

    def _walk_detour(self, t: float, dt: float, robot: Pose2D) -> FloatArray:
        assert self._detour is not None and self._detour_pos is not None
        goal = self._detour[0]
        step = goal - self._detour_pos
        dist = float(np.hypot(*step))
        reach = self._pace() * dt
        nxt = goal.copy() if dist <= reach else self._detour_pos + step * (reach / max(dist, 1e-12))
        if self._may_step(t, robot, nxt, float(np.hypot(*(nxt - self._detour_pos)))):
            self._detour_pos = nxt
        if float(np.hypot(*(self._detour_pos - goal))) < 1e-9:
            self._detour.pop(0)
            if not self._detour:
                self._detour = None
        return self._detour_pos.copy()
