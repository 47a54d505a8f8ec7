"""One teaching session: interface events + robot pose in, velocity command out, border at the end.

``TeachingSession.step`` is a function of its inputs and the session's state only: it reads no
clock, does no I/O, and the same inputs give the same outputs, on a robot or in the simulator.

Per step: the interface turns the observation into events and a target; the events (injected
ones first) go through the state machine's table; the target is remembered in the map frame
(so the robot can keep heading for it briefly when it is lost, and so the keep-off point is
known); in RECORD the pose is recorded; the controller makes the command, capped by the obstacle
guard of the prior; in KEEP_OFF a robot that stood still for ``done_after_still_s`` ends the
keep-off indication: the border is made, its side checked (a doubtful side ends FAILED, map
unchanged), and in BACK_OFF the robot leaves the border before it is merged (DONE).

A pose that jumps faster than a TurtleBot can move pauses the teaching (nothing recorded, the
robot stands) and ends it FAILED unless it comes back within ``jump_grace_s``. See
docs/teaching.md.

After an outcome the session is IDLE and keeps ``outcome``, ``border`` and ``posterior`` until the
next teaching begins (green or blue). That next teaching starts from the last posterior when the
last one was DONE, so borders taught one after the other accumulate; ``reset(prior)`` sets the
prior explicitly.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core.border import Border, KeepOffSide
from ..core.camera import CameraMount
from ..core.fusion import apply_border, virtual_mask
from ..core.geometry import FloatArray, Pose2D, perimeter, point_in_polygon, point_segment_distances, wrap_angle
from ..core.grid import OccupancyGrid
from ..core.kinds import TaughtBorder
from ..errors import BorderError, TeachingError
from .config import BorderSource, KeepOffMethod, TeachingConfig
from .controller import STOP, FollowController, FollowMode, VelocityCommand
from .curves import is_open_curve, line_border, line_from_path
from .events import ACTIVE_STATES, IGNORED_PREFIX, Event, EventKind, Outcome, OutcomeKind, TeachingState
from .extraction import extract_polygon, trim_closing_overshoot
from .fusion import fuse_border_path
from .keepoff import KeepOffObservation, keep_off_point
from .leave import KeptOffField
from .machine import Action, TeachingMachine, Transition
from .recorder import PointTrail, PoseRecorder
from .safety import ObstacleGuard

if TYPE_CHECKING:
    from .hri import HumanRobotInterface, Target

__all__ = ["LogEntry", "StepResult", "TeachingSession", "VelocityCommand"]

# Nearer to the border line than this (m), the way off it is the nearest edge's normal: the
# direction from the nearest point is undefined on the line.
_ON_LINE_M = 1e-3
# Trail points tried as a way round an obstacle lie at least this far apart along the trail (m).
_DETOUR_SPACING_M = 0.05

_MODE = {
    TeachingState.IDLE: FollowMode.STOP,
    TeachingState.START: FollowMode.FOLLOW,
    TeachingState.RECORD: FollowMode.FOLLOW,
    TeachingState.KEEP_OFF: FollowMode.TURN,
    TeachingState.BACK_OFF: FollowMode.STOP,  # driven by the back-off rule, not the target
}

_SOURCE_NAMES = {
    BorderSource.ROBOT_PATH: "recorded robot path",
    BorderSource.MARKER_TRAIL: "marker trail",
    BorderSource.FUSED: "fused border path",
}


@dataclass(frozen=True)
class StepResult:
    """The command to send now, the events handled this step (refused ones carry an
    ``ignored: …`` detail; ticks are not listed) and the state after the step.

    ``stalled``: following, but the robot has made no progress for ``stall_after_s`` (it waits
    for the person or the person for it); a state to show, never an end of the recording.
    ``paused``: the pose jumped implausibly; nothing is recorded and the robot stands until the
    pose comes back (or the teaching fails after ``jump_grace_s``)."""

    command: VelocityCommand
    events: tuple[Event, ...]
    state: TeachingState
    stalled: bool = False
    paused: bool = False


@dataclass(frozen=True)
class LogEntry:
    """One handled event: when, in which state, what happened (``accepted`` False = ignored)."""

    t: float
    event: Event
    before: TeachingState
    after: TeachingState
    action: Action
    note: str

    @property
    def accepted(self) -> bool:
        return self.action is not Action.IGNORE


class TeachingSession:
    """Runs the teaching framework for one robot: see the module docstring.

    ``mount``: the camera on the robot (the paper's keep-off geometry needs its height).
    ``prior``: the map borders are merged into (None: make the border only). ``resolution``:
    the map cell size (m) used for the recorder step and the simplification tolerance when there
    is no prior; with a prior, the prior's resolution is used.
    """

    outcome: Outcome | None
    border: TaughtBorder | None
    posterior: OccupancyGrid | None
    record_started_t: float | None
    finished_t: float | None
    _polygon: FloatArray | None
    _line: FloatArray | None
    _keepoff_obs: KeepOffObservation | None
    _final_pose: Pose2D | None
    _red_at: FloatArray | None  # where red was first shown (map frame), at the end of recording
    _still_anchor: Pose2D | None
    _still_since: float | None
    _target_map: FloatArray | None
    _target_t: float | None

    def __init__(
        self,
        interface: HumanRobotInterface,
        mount: CameraMount,
        config: TeachingConfig | None = None,
        prior: OccupancyGrid | None = None,
        resolution: float = 0.025,
        obstacles: OccupancyGrid | None = None,
    ) -> None:
        """``obstacles``: the physical map the obstacle guard keeps the robot off (default: the
        first prior). Virtual borders are not obstacles: a second border is often taught along
        the edge of a first one, which the robot must be able to follow."""
        if not (math.isfinite(resolution) and resolution > 0):
            raise TeachingError(f"session resolution: expected a number > 0 (m), got {resolution}")
        self.interface = interface
        self.mount = mount
        self.config = config or TeachingConfig()
        self._default_resolution = float(resolution)
        self.log: list[LogEntry] = []
        self._machine = TeachingMachine()
        self._controller = FollowController(self.config.controller)
        self._queue: list[Event] = []
        self._last_t: float | None = None
        self._guard: ObstacleGuard | None = None
        self._guard_for: OccupancyGrid | None = None
        self._obstacles = obstacles if obstacles is not None else prior
        self._setup(prior)

    # ----------------------------------------------------------------- public state

    @property
    def state(self) -> TeachingState:
        return self._machine.state

    @property
    def prior(self) -> OccupancyGrid | None:
        """The map the next DONE merges its border into."""
        return self._prior

    @property
    def resolution(self) -> float:
        return self._prior.resolution if self._prior is not None else self._default_resolution

    @property
    def recorded_path(self) -> FloatArray:
        """Robot positions (N, 2) recorded in the map frame during RECORD, metres."""
        return self._recorder.path

    @property
    def recorded_times(self) -> FloatArray:
        return self._recorder.times

    @property
    def marker_trail(self) -> FloatArray:
        """Target positions (M, 2) seen in the map frame during RECORD, metres."""
        return self._trail.points

    @property
    def keep_off_observation(self) -> KeepOffObservation | None:
        """The last sighting of the target in KEEP_OFF (the paper's "last marker position")."""
        return self._keepoff_obs

    # ----------------------------------------------------------------- control

    def inject(self, event: Event) -> None:
        """Queue an external event (e.g. a ROS cancel service); handled first in the next step."""
        self._queue.append(event)

    def reset(self, prior: OccupancyGrid | None, obstacles: OccupancyGrid | None = None) -> None:
        """Start afresh from ``prior`` (e.g. the last posterior): IDLE, nothing recorded.
        ``obstacles``: a new physical map for the guard (default: keep the one in use, unless it
        no longer fits ``prior``)."""
        if obstacles is not None:
            self._obstacles = obstacles
        elif prior is None or self._obstacles is None or not self._obstacles.same_geometry(prior):
            self._obstacles = prior
        self._machine = TeachingMachine()
        self._controller.reset()
        self._queue.clear()
        self._last_t = None
        # The interface's carried-over state (a debounced colour) belongs to the old teaching.
        self.interface.reset()
        self._setup(prior)

    def step(self, t: float, pose_in_map: Pose2D | None, observation: object) -> StepResult:
        """Advance to time ``t`` (s). ``pose_in_map``: map_from_base now, or None when there is
        no localization (the command is then zero). ``observation``: passed to the interface."""
        if not math.isfinite(t):
            raise TeachingError(f"session step: expected a finite time, got {t}")
        if self._last_t is not None and t < self._last_t:
            raise TeachingError(f"session step: expected t >= {self._last_t} (the previous step), got {t}")
        self._last_t = t
        pose = self._plausible(t, pose_in_map)
        paused = self._jump_since is not None
        output = self.interface.observe(t, observation)
        queued, self._queue = self._queue, []
        reported = [self._dispatch(ev, t, pose) for ev in (*queued, *output.events)]

        visibility = self._note_target(t, pose, output.target)
        if visibility is not None:
            reported.append(self._dispatch(visibility, t, pose))

        if self.state is TeachingState.RECORD and pose is not None:
            self._recorder.add(t, pose)
            self._track.append((t, pose.x, pose.y, pose.theta))
        if self.state is TeachingState.KEEP_OFF and pose is not None:
            self._final_pose = pose
        stalled = self._note_progress(t, pose)

        command = self._back_off(t, pose) if self.state is TeachingState.BACK_OFF else self._command(t, pose)
        if self.state is TeachingState.KEEP_OFF:
            tr = self._machine.handle(Event(EventKind.TICK, t))
            if tr.action is Action.CHECK_DONE and self._still_long_enough(t, pose, command):
                self._end_keep_off(t)
                if self.state is TeachingState.BACK_OFF:
                    command = self._back_off(t, pose)
        if self.state is TeachingState.IDLE and not command.is_zero:
            command = STOP
            self._controller.reset()
        self._last_command = command
        return StepResult(command, tuple(reported), self.state, stalled and self.state in ACTIVE_STATES, paused)

    @property
    def stalled(self) -> bool:
        """Whether the robot is following but has made no progress for ``stall_after_s``."""
        return self._stalled

    @property
    def track(self) -> FloatArray:
        """Every pose (N, 4: t, x, y, theta) the session was given while recording (unthinned)."""
        return np.asarray(self._track, dtype=np.float64).reshape(-1, 4)

    def border_variants(self) -> dict[tuple[BorderSource, KeepOffMethod], TaughtBorder | str]:
        """Every (border source, keep-off method) combination built from this recording; a str is
        the reason that combination gives no border. Lets an evaluation compare the methods on
        one and the same trial."""
        out: dict[tuple[BorderSource, KeepOffMethod], TaughtBorder | str] = {}
        if self._line is not None:
            for source in BorderSource:
                line = self._line_or_reason(source)
                for method in KeepOffMethod:
                    out[(source, method)] = line if isinstance(line, str) else self._make_line(line, method, t=0.0)
            return out
        for source in BorderSource:
            polygon = self._polygon_or_reason(source)
            for method in KeepOffMethod:
                if isinstance(polygon, str):
                    out[(source, method)] = polygon
                    continue
                out[(source, method)] = self._make_border(polygon, source, method, self._last_t or 0.0)
        return out

    # ----------------------------------------------------------------- internals

    def _setup(self, prior: OccupancyGrid | None) -> None:
        self._prior = prior
        step = self.config.record_min_step_cells * self.resolution
        self._recorder = PoseRecorder(step)
        self._trail = PointTrail(step)
        self.outcome = None
        self.border = None
        self.posterior = None
        self.record_started_t = None
        self.finished_t = None
        self._polygon = None
        self._line = None
        self._keepoff_obs = None
        self._final_pose = None
        self._red_at = None
        self._still_anchor = None
        self._still_since = None
        self._target_map = None
        self._target_t = None
        self._target_visible = False
        self._track: list[tuple[float, float, float, float]] = []
        self._fused: tuple[tuple[int, int], FloatArray] | None = None
        self._good: tuple[float, Pose2D] | None = None
        self._jump_since: float | None = None
        self._jump_note = ""
        self._coast = (0.0, 0.0)
        self._last_command = STOP
        self._progress_anchor: tuple[float, Pose2D] | None = None
        self._target_anchor: tuple[float, FloatArray] | None = None
        # The trail point the robot drives to round an obstacle (``_detour``), map frame.
        self._crumb: tuple[float, float] | None = None
        self._stalled = False
        self._close_in = False
        self._pending: TaughtBorder | None = None
        self._field: KeptOffField | None = None
        self._back_off_since: float | None = None
        self._blocked_since: float | None = None
        obstacles = self._obstacles
        if obstacles is not None and obstacles is not self._guard_for:
            c = self.config.controller
            self._guard = ObstacleGuard(obstacles, c.robot_radius_m, c.obstacle_margin_m)
            self._guard_for = obstacles
        elif obstacles is None:
            self._guard = self._guard_for = None

    def _dispatch(self, event: Event, t: float, pose: Pose2D | None) -> Event:
        before = self.state
        tr = self._machine.handle(event)
        self._apply(tr, t, pose)
        self.log.append(LogEntry(t, event, before, tr.target, tr.action, tr.note))
        if not tr.accepted:
            note = f"{event.kind.name} in {before.name}: {tr.note}"
            return dataclasses.replace(event, detail=IGNORED_PREFIX + note)
        return event

    def _apply(self, tr: Transition, t: float, pose: Pose2D | None) -> None:
        a = tr.action
        if a is Action.BEGIN_FOLLOW:
            self._begin_teaching()
        elif a is Action.BEGIN_RECORD:
            self._begin_teaching()
            self._recorder.clear()
            self._trail.clear()
            self._track.clear()
            self._fused = None
            self._target_anchor = None
            self.record_started_t, self.finished_t = t, None
            if pose is not None:
                self._recorder.add(t, pose)
                self._track.append((t, pose.x, pose.y, pose.theta))
        elif a is Action.END_RECORD:
            if pose is not None:
                self._recorder.add(t, pose, force=True)
            self.finished_t = t
            self._keepoff_obs = None
            self._final_pose = pose
            self._red_at = None if self._target_map is None else self._target_map.copy()
            self._still_anchor, self._still_since = None, t
            if self._is_open_recording():
                line = self._line_or_reason(self.config.border_source)
                if isinstance(line, str):
                    self._fail(t, line)
                else:
                    self._line = line
                return
            polygon = self._polygon_or_reason(self.config.border_source)
            if isinstance(polygon, str):
                self._fail(t, polygon)
            else:
                self._polygon = polygon
        elif a in (Action.CANCEL, Action.CANCEL_AND_FOLLOW):
            self._recorder.clear()
            self._trail.clear()
            self._track.clear()
            self._fused = None
            self._pending = None
            self._polygon = None
            self._line = None
            self._keepoff_obs = None
            self.border = self.posterior = None
            self.outcome = Outcome(OutcomeKind.CANCELLED, None, tr.note, t)

    def _begin_teaching(self) -> None:
        if self.outcome is not None and self.outcome.kind is OutcomeKind.DONE and self.posterior is not None:
            # The next border merges into this one's posterior; the guard keeps the physical map.
            self._prior = self.posterior
        self.outcome = None
        self.border = self.posterior = None
        self._polygon = None
        self._line = None
        self._keepoff_obs = None

    def _note_target(self, t: float, pose: Pose2D | None, target: Target | None) -> Event | None:
        """Remember the target in the map frame, feed the trail and the keep-off sighting, and
        return a TARGET event when the target appeared or has been lost beyond the timeout."""
        if target is not None and pose is not None:
            point = pose.transform_points(target.position_robot.reshape(1, 2))[0]
            self._target_map, self._target_t = point, t
            if self.state is TeachingState.RECORD:
                self._trail.add(t, point)
                anchor = self._target_anchor
                if anchor is None or math.hypot(*(point - anchor[1])) > self.config.still_distance_m:
                    self._target_anchor = (t, point)
            elif self.state is TeachingState.KEEP_OFF:
                self._keepoff_obs = KeepOffObservation(t, pose, target.position_robot, target.distance)
        visible = self._target_t is not None and t - self._target_t <= self.config.target_lost_timeout_s
        if visible == self._target_visible:
            return None
        self._target_visible = visible
        return Event(EventKind.TARGET, t, "seen" if visible else "lost")

    def _command(self, t: float, pose: Pose2D | None) -> VelocityCommand:
        if pose is None:
            self._controller.reset()
            return STOP
        target = None
        if self._target_visible and self._target_map is not None:
            target = pose.inverse().transform_points(self._target_map.reshape(1, 2))[0]
        stop = None
        cfg = self.config.controller
        if self.state is TeachingState.RECORD and target is not None:
            rng = math.hypot(float(target[0]), float(target[1]))
            anchor = self._target_anchor
            held = anchor is not None and t - anchor[0] >= self.config.stall_after_s
            if rng > cfg.stop_distance_m or not held:
                # The person moved on, or carries the cube round the robot (an overshot corner
                # walked back round it): no deadlock, and creeping would spoil the turn on the spot.
                self._close_in = False
            elif self._stalled:
                self._close_in = True  # both waiting at a corner: come closer
            if self._close_in:
                stop = cfg.min_stop_distance_m
            crumb = self._detour(pose, target)
            if crumb is not None:
                # Stopping short by half the reach: the point counts as reached before the
                # controller's approach to its stop distance has slowed to nothing.
                target, stop = crumb, 0.5 * self.config.detour_reach_m
        elif self._crumb is not None:
            self._crumb = None
        return self._controller.command(t, target, _MODE[self.state], stop, self._limit(pose))

    def _detour(self, pose: Pose2D, target: FloatArray) -> FloatArray | None:
        """The point of the cube's trail to drive to instead of the cube (``target``, base_link),
        in base_link, or None: where the obstacle guard leaves no straight way to the cube, the
        newest trail point (within ``detour_search_m`` of trail) that the robot can reach
        straight. The person walked round the obstacle there; the robot drives from point to
        point after them until the cube is in straight reach again."""
        cfg = self.config
        guard = self._guard
        stop = cfg.controller.stop_distance_m
        rng = math.hypot(float(target[0]), float(target[1]))
        if guard is None or not guard.has_obstacles or cfg.detour_search_m <= 0 or rng <= stop:
            self._crumb = None
            return None
        here = (pose.x, pose.y)
        cube = self._target_map  # ``target`` is this map point seen from ``pose``
        assert cube is not None
        if self._straight(here, (float(cube[0]), float(cube[1])), rng - stop):
            self._crumb = None
            return None
        crumb = self._crumb
        if crumb is not None and (
            math.hypot(crumb[0] - here[0], crumb[1] - here[1]) <= cfg.detour_reach_m
            or not self._straight(here, crumb)
        ):
            crumb = None
        if crumb is None:
            nearest = cfg.detour_reach_m + _DETOUR_SPACING_M
            for p in self._trail.newest_first(cfg.detour_search_m, _DETOUR_SPACING_M):
                if math.hypot(p[0] - here[0], p[1] - here[1]) > nearest and self._straight(here, p):
                    crumb = p
                    break
        self._crumb = crumb
        if crumb is None:
            return None
        out: FloatArray = pose.inverse().transform_points(np.array([crumb], dtype=np.float64))[0]
        return out

    def _straight(self, a: tuple[float, float], b: tuple[float, float], length: float | None = None) -> bool:
        """Whether the guard lets the disc drive straight from ``a`` towards ``b`` (map frame) for
        ``length`` metres (default: all the way)."""
        guard = self._guard
        assert guard is not None
        dx, dy = b[0] - a[0], b[1] - a[1]
        need = math.hypot(dx, dy) if length is None else length
        if need <= 1e-9:
            return True
        free = guard.free_distance(Pose2D(a[0], a[1], math.atan2(dy, dx)), 1.0, 0.0, need)
        return free >= need - 1e-6

    def _limit(self, pose: Pose2D) -> Callable[[VelocityCommand], VelocityCommand] | None:
        """The obstacle guard at ``pose``: no speed from which the robot could not brake short of
        a mapped obstacle (None without a prior)."""
        guard = self._guard
        if guard is None or not guard.has_obstacles:
            return None
        cfg = self.config.controller
        horizon = cfg.v_max**2 / (2.0 * cfg.accel_v) + 0.1

        traced: dict[float, float] = {}

        def limit(cmd: VelocityCommand) -> VelocityCommand:
            return guard.limit(pose, cmd, cfg.accel_v, horizon, traced)

        return limit

    # ----------------------------------------------------------------- pose plausibility

    def _plausible(self, t: float, pose: Pose2D | None) -> Pose2D | None:
        """``pose`` if it is a plausible step from the last good pose; None (treated as no
        localization: stand, record nothing) while it has jumped. Ends the teaching FAILED when
        the pose has not come back within ``jump_grace_s``."""
        if pose is None:
            return None
        if self.state not in ACTIVE_STATES or self._good is None:
            self._good, self._jump_since = (t, pose), None
            return pose
        cfg = self.config
        t0, good = self._good
        dt = t - t0
        d = math.hypot(pose.x - good.x, pose.y - good.y)
        da = abs(wrap_angle(pose.theta - good.theta))
        if self._jump_since is None:
            v, w = cfg.max_speed_m_s, cfg.max_turn_rate_rad_s
        else:
            # Told to stand since the jump: it can only have coasted from its last command.
            v, w = self._coast
        if d <= v * dt + cfg.jump_slack_m and da <= w * dt + cfg.jump_slack_rad:
            self._good, self._jump_since = (t, pose), None
            return pose
        if self._jump_since is None:
            self._jump_since = t
            self._coast = (abs(self._last_command.v), abs(self._last_command.omega))
            self._jump_note = f"{d:.2f} m and {math.degrees(da):.0f}° in {dt:.2f} s"
        if t - self._jump_since > cfg.jump_grace_s:
            self._jump_since = None
            self._fail(
                t,
                f"localization jumped ({self._jump_note}) and did not come back within "
                f"{cfg.jump_grace_s:g} s; check the localization (re-localize the robot), then teach again",
            )
            self._good = (t, pose)
        return None

    # ----------------------------------------------------------------- stall

    def _note_progress(self, t: float, pose: Pose2D | None) -> bool:
        """Whether the robot has been following without progress for ``stall_after_s``."""
        cfg = self.config
        if self.state not in (TeachingState.START, TeachingState.RECORD) or pose is None:
            self._progress_anchor, self._stalled = None, False
            return False
        anchor = self._progress_anchor
        if anchor is None or math.hypot(pose.x - anchor[1].x, pose.y - anchor[1].y) > cfg.still_distance_m:
            self._progress_anchor = (t, pose)
            self._stalled = False
        else:
            self._stalled = t - anchor[0] >= cfg.stall_after_s
        return self._stalled

    # ----------------------------------------------------------------- the side and leaving

    def _end_keep_off(self, t: float) -> None:
        """The robot has stood still long enough: decide on the cube in view. A robot that lost
        the cube stands still because it has nothing to follow, not because the person shows it
        where to keep off, and the last sighting may be of the cube on its way there (red shown
        past the border's start, then carried out of view to the side to keep off). So with the
        cube out of view the decision waits for it, and fails once it has been gone as long as
        the still time; never seen at all, ``_decide`` says so."""
        obs = self._keepoff_obs
        if obs is None or self._target_visible:
            self._decide(t)
        elif t - obs.t >= self.config.done_after_still_s:
            self._fail(
                t,
                f"the cube has been out of the robot's view for {t - obs.t:.0f} s while the side was shown, "
                "so where it was put down is not known; teach the border again and put the cube down "
                "where the robot sees it",
            )

    def _decide(self, t: float) -> None:
        """KEEP_OFF has ended: make the border, check that its side is certain, then back off."""
        if self._line is not None:
            self._decide_line(t, self._line)
            return
        if self._polygon is None:  # END_RECORD failed already; cannot happen in KEEP_OFF
            self._fail(t, "no border polygon")
            return
        made = self._make_border(self._polygon, self.config.border_source, self.config.keep_off_method, t)
        if isinstance(made, str):
            self._fail(t, made)
            return
        doubt = self._side_doubt(made)
        if doubt is not None:
            self._fail(t, doubt)
            return
        if not self.config.back_off:
            self._merge(t, made, None)
            return
        self._pending = made
        self._back_off_since, self._blocked_since = t, None
        self._machine.back_off()

    def _decide_line(self, t: float, line: FloatArray) -> None:
        """An open curve: a wall or a split from where red was shown (``teaching.curves``, whose
        side rules replace the polygon's). The robot stands at the line's end, perhaps on the
        cells just kept off: it backs off them like off a polygon (``leave.KeptOffField``)
        before the line is merged."""
        made = self._make_line(line, self.config.keep_off_method, t)
        if isinstance(made, str):
            self._fail(t, made)
            return
        pose = self._final_pose
        if not self.config.back_off or pose is None or self._prior is None:
            self._merge(t, made, None)
            return
        self._field = KeptOffField.around(self._prior, virtual_mask(self._prior, [made]), pose.x, pose.y)
        self._pending = made
        self._back_off_since, self._blocked_since = t, None
        self._machine.back_off()

    def _make_line(self, line: FloatArray, method: KeepOffMethod, t: float) -> TaughtBorder | str:
        obs = self._keepoff_obs
        if obs is None:
            return "no keep-off indication: the target was not seen after the recording ended"
        final = self._final_pose or obs.robot
        seed = keep_off_point(method, obs, final, self.mount)
        others = [(m.value, keep_off_point(m, obs, final, self.mount)) for m in KeepOffMethod if m is not method]
        meta: dict[str, Any] = {
            "border_source": self.config.border_source.value,
            "keep_off_method": method.value,
            "keep_off_point": [float(v) for v in seed],
            "record_started_t": self.record_started_t,
            "finished_t": self.finished_t,
            "recorded_poses": len(self._recorder),
            "marker_trail_points": len(self._trail),
        }
        made = line_border(line, seed, self._prior, self.config.lines, others=others, method=method.value,
                           value=self.config.border_value, created=t, source="teaching", meta=meta)
        return made

    def _is_open_recording(self) -> bool:
        """Whether the recording is an open curve: its end (after cutting a closing overshoot)
        ``lines.open_distance_m`` or more from its start, or a shorter, nearly straight line
        (``LineRules.short_open_m``); with a trail too short to have gone round any area, also
        when the robot's own path is such a line or ``_two_point_line`` gives one."""
        if not self.config.lines.enabled:
            return False  # an open recording then fails as a polygon that does not close
        rules = self.config.lines
        path = self._path_for(self.config.border_source)
        path = trim_closing_overshoot(path, self.config.close_loop_distance_m)
        if is_open_curve(path, rules):
            return True
        # A short line (a doorway) may leave almost no trail: the cube was already held at the far
        # jamb, ahead of the robot, and the trail is cut where the robot stopped short of it. Then
        # the robot's own path tells, while the trail is too short to have gone round any area.
        return perimeter(path, closed=False) < rules.open_distance_m and (
            is_open_curve(self._recorder.path, rules) or self._two_point_line() is not None
        )

    def _two_point_line(self) -> FloatArray | None:
        """A line too short for the robot to record (a doorway): led to its first point, the
        robot hardly moves while the person carries the cube to the far jamb, and the trail is
        cut where it stopped. Then the line runs from where the robot stood when blue was shown
        to where red was first shown, if that is at least ``lines.short_open_m`` away."""
        robot = self._recorder.path
        red = self._red_at
        if red is None or len(robot) == 0 or float(np.hypot(*(red - robot[0]))) < self.config.lines.short_open_m:
            return None
        return np.vstack([robot[0], red])

    def _line_or_reason(self, source: BorderSource) -> FloatArray | str:
        path = self._path_for(source)
        robot = self._recorder.path
        if len(robot) and len(path) >= 2:
            # The line begins where the robot stood when blue was shown (the cube was already
            # ahead of it, so the trail begins a lead's length into the line).
            start = robot[0]
            k = int(np.argmin(np.hypot(*(path - start).T)))
            reach = self.config.controller.stop_distance_m + 0.5
            if k < len(path) - 1 and float(np.hypot(*(path[k] - start))) <= reach:
                path = np.vstack([start.reshape(1, 2), path[k:]])
            # And it ends where the robot stopped: the person held the cube on past the end to
            # bring it there, and that stretch of the trail is not part of the line. (In this
            # order a short line, whose trail lies wholly ahead of where the robot stopped, runs
            # from the robot's start to its stop.)
            end = robot[-1]
            k = int(np.argmin(np.hypot(*(path - end).T)))
            if float(np.hypot(*(path[k] - end))) <= self.config.controller.stop_distance_m + 0.1:
                path = np.vstack([path[: k + 1], end.reshape(1, 2)])
        two = self._two_point_line()
        if two is not None and not is_open_curve(path, self.config.lines):
            path = two
        try:
            return line_from_path(path, self.config.lines.simplify_m, _SOURCE_NAMES[source])
        except BorderError as exc:
            return str(exc)

    def _side_doubt(self, border: Border) -> str | None:
        """Why the keep-off side is not certain, or None: the keep-off point too near the border,
        or another estimate of the side (the other keep-off method, another border source)
        confidently on the other side."""
        cfg = self.config
        margin = cfg.side_margin_m
        seed = np.asarray(border.seed, dtype=np.float64)
        inside = point_in_polygon(seed, border.polygon)
        gap = float(point_segment_distances(seed.reshape(1, 2), border.polygon)[0])
        redo = "teach the border again and put the cube down"
        if gap < margin:
            return (
                f"the keep-off point is {gap:.2f} m from the border, closer than {margin:g} m, so the "
                f"side is uncertain; {redo} at least {margin:g} m into the side to keep off"
            )
        obs = self._keepoff_obs
        assert obs is not None  # _make_border made a border
        final = self._final_pose or obs.robot
        for method in KeepOffMethod:
            if method is cfg.keep_off_method:
                continue
            other = keep_off_point(method, obs, final, self.mount)
            far = float(point_segment_distances(other.reshape(1, 2), border.polygon)[0]) >= margin
            if far and point_in_polygon(other, border.polygon) != inside:
                return (
                    f"the keep-off indications disagree (the {cfg.keep_off_method.value} and {method.value} "
                    f"keep-off points lie on different sides of the border); {redo} in clear view, "
                    "on the floor, well inside the side to keep off"
                )
        # Another border source confidently on the other side, and none confidently on this one:
        # the robot's path of a person who walked the line is a shrunk copy that may miss the
        # point, so one dissent alone (with the trail agreeing) is not doubt.
        support, dissent = 0, None
        for source in BorderSource:
            if source is cfg.border_source:
                continue
            poly = self._polygon_or_reason(source)
            if isinstance(poly, str):
                continue
            if float(point_segment_distances(seed.reshape(1, 2), poly)[0]) < margin:
                continue
            if point_in_polygon(seed, poly) == inside:
                support += 1
            elif dissent is None:
                dissent = source
        if dissent is not None and support == 0:
            return (
                f"the side is ambiguous: the keep-off point lies on one side of the "
                f"{_SOURCE_NAMES[cfg.border_source]} and on the other of the {_SOURCE_NAMES[dissent]}; "
                f"{redo} farther from the border"
            )
        return None

    def _back_off(self, t: float, pose: Pose2D | None) -> VelocityCommand:
        """Leave the new border towards its free side until the disc is clear by the margin, then
        merge it (DONE). Gives up, still DONE but saying why, on an obstacle or the timeout."""
        border = self._pending
        assert border is not None and self._back_off_since is not None
        cfg = self.config
        need = cfg.controller.robot_radius_m + cfg.back_off_margin_m
        if pose is None:
            self._controller.reset()
            if t - self._back_off_since > cfg.back_off_timeout_s:
                self._merge(t, border, "the robot could not back off the border: no localization")
            return STOP
        heading: float | None
        if isinstance(border, Border):
            here, heading = _way_out(border, pose.x, pose.y)
        else:
            assert self._field is not None
            here = self._field.clearance(pose.x, pose.y)
            heading = self._field.way_out(pose.x, pose.y)
        if here >= need or heading is None:
            self._merge(t, border, None)
            return STOP
        # The way out: straight away from the nearest border point (towards it when on the
        # kept-off side), driving whichever end of the robot faces it, turning first if needed.
        err = wrap_angle(heading - pose.theta)
        direction = 1.0
        if abs(err) > math.pi / 2:
            direction, err = -1.0, wrap_angle(err - math.pi)
        ctl = cfg.controller
        omega = max(-ctl.omega_max, min(ctl.omega_max, ctl.gain_omega * err))
        v = direction * cfg.back_off_speed_m_s if abs(err) < math.radians(20.0) else 0.0
        want = VelocityCommand(v, omega)
        limit = self._limit(pose)
        allowed = want if limit is None else limit(want)
        if want.v != 0.0 and abs(allowed.v) < 1e-3:
            self._blocked_since = t if self._blocked_since is None else self._blocked_since
        else:
            self._blocked_since = None
        why = None
        if self._blocked_since is not None and t - self._blocked_since >= 2.0:
            reached = (
                f"{abs(here):.2f} m clear of the border, of the {need:.2f} m needed"
                if here >= 0.0
                else f"still {-here:.2f} m inside the side kept off, {need:.2f} m out needed"
            )
            why = f"a mapped obstacle is in the way ({reached})"
        elif t - self._back_off_since > cfg.back_off_timeout_s:
            why = f"it did not get clear within {cfg.back_off_timeout_s:g} s"
        if why is not None:
            self._merge(t, border, f"the robot could not back off the border: {why}; move it off before navigating")
            return STOP
        return self._controller.drive(t, want, limit)

    def _merge(self, t: float, border: TaughtBorder, note: str | None) -> None:
        self._pending = None
        self.border = border
        if self._prior is not None:
            self.posterior = apply_border(self._prior, border)
        self._machine.end(OutcomeKind.DONE)
        reason = "border taught" if note is None else f"border taught; {note}"
        self.outcome = Outcome(OutcomeKind.DONE, border, reason, t)

    def _still_long_enough(self, t: float, pose: Pose2D | None, command: VelocityCommand) -> bool:
        if pose is None or self._still_since is None:
            return False
        cfg = self.config
        anchor = self._still_anchor
        # A command to back away from a cube put down close by does not count as moving: a robot
        # blocked behind (or a base that does not answer) stays put, and the keep-off ends.
        moving = (
            anchor is None
            or command.v > cfg.still_speed_eps
            or abs(command.omega) > cfg.still_omega_eps
            or math.hypot(pose.x - anchor.x, pose.y - anchor.y) > cfg.still_distance_m
            or abs(wrap_angle(pose.theta - anchor.theta)) > cfg.still_angle_rad
        )
        if moving:
            self._still_anchor, self._still_since = pose, t
            return False
        return t - self._still_since >= cfg.done_after_still_s

    def _fail(self, t: float, reason: str) -> None:
        self._pending = None
        self._machine.end(OutcomeKind.FAILED)
        self.border = self.posterior = None
        self.outcome = Outcome(OutcomeKind.FAILED, None, reason, t)

    def _path_for(self, source: BorderSource) -> FloatArray:
        """The recorded path of ``source`` (the fused one needs the trail; without one, the
        robot's path)."""
        if source is BorderSource.ROBOT_PATH:
            return self._recorder.path
        if source is BorderSource.MARKER_TRAIL:
            return self._trail.points
        if len(self._trail) < 3:
            # No target positions (an interface that shows none, or the cube never seen while
            # recording): the robot's path is all there is.
            return self._recorder.path
        # Fused once per recording: the open-curve test, the border and every variant use it.
        key = (len(self._trail), len(self._track))
        if self._fused is None or self._fused[0] != key:
            self._fused = (key, fuse_border_path(self._trail.points, self._trail.times, self.track, self.config.fusion))
        return self._fused[1]

    def _polygon_or_reason(self, source: BorderSource) -> FloatArray | str:
        if self.finished_t is None:
            return "recording not finished"
        path = self._path_for(source)
        what = _SOURCE_NAMES[source]
        cfg = self.config
        ends = trim_closing_overshoot(path, cfg.close_loop_distance_m)
        if is_open_curve(ends, cfg.lines):
            # Closing the gap with a straight line would make up a border nobody walked (and may
            # put the keep-off point on the wrong side of it): an area must be walked round.
            gap = float(np.hypot(*(ends[-1] - ends[0])))
            off = "" if cfg.lines.enabled else ", and teaching lines is off"
            return (
                f"{what}: the recording ended {gap:.2f} m from where it began, not back at the "
                f"start (at least {cfg.lines.open_distance_m:g} m, or {cfg.lines.short_open_m:g} m in a nearly "
                f"straight line, is an open line{off}); walk on "
                "round the area to the start before showing red"
            )
        try:
            return extract_polygon(
                path,
                tolerance_m=cfg.simplify_tolerance_cells * self.resolution,
                min_area_m2=cfg.min_area_m2,
                close_distance_m=cfg.close_loop_distance_m,
                what=what,
                max_loop_m2=cfg.max_crossing_loop_m2,
                retrace_width_m=cfg.retrace_width_m,
                max_retrace_leg_m=cfg.max_retrace_leg_m,
            )
        except TeachingError as exc:
            return str(exc)

    def _make_border(
        self, polygon: FloatArray, source: BorderSource, method: KeepOffMethod, t: float
    ) -> Border | str:
        obs = self._keepoff_obs
        if obs is None:
            return "no keep-off indication: the target was not seen after the recording ended"
        final = self._final_pose or obs.robot
        seed = keep_off_point(method, obs, final, self.mount)
        meta: dict[str, Any] = {
            "border_source": source.value,
            "keep_off_method": method.value,
            "record_started_t": self.record_started_t,
            "finished_t": self.finished_t,
            "recorded_poses": len(self._recorder),
            "marker_trail_points": len(self._trail),
            "keep_off_distance_m": obs.distance,
        }
        try:
            return Border(
                polygon=np.asarray(polygon),
                seed=seed,
                value=self.config.border_value,
                created=t,
                source="teaching",
                meta=meta,
            )
        except BorderError as exc:
            return str(exc)


def _way_out(border: Border, x: float, y: float) -> tuple[float, float]:
    """How far (m) (x, y) is from the border, negative on the side kept off, and the direction
    (rad) that leads away from the kept-off side: straight away from the nearest border point on
    the free side, straight at it on the kept-off side (so across the line), and on the line
    itself the nearest edge's normal towards the free side.

    Off the line this is the direction in which the distance to the border grows fastest, on a
    recorded border's short zigzag edges too. The nearest edge's normal, oriented by a probe 1 cm
    along it, was wrong in about 1 in 20 places within 0.25 m of a square (clean or jagged): near
    a vertex the probe lands on or beyond the neighbouring edge. The robot was sent back the way
    it came and oscillated there until the back-off timed out."""
    a = np.asarray(border.polygon, dtype=np.float64)
    b = np.roll(a, -1, axis=0)
    ab = b - a
    p = np.array([x, y])
    den = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
    f = np.clip(np.einsum("ij,ij->i", p - a, ab) / den, 0.0, 1.0)
    near = a + f[:, None] * ab
    dist = np.hypot(*(near - p).T)
    k = int(np.argmin(dist))
    d = float(dist[k])
    free_inside = border.side is not KeepOffSide.INSIDE
    kept_off = point_in_polygon(p, border.polygon) != free_inside
    clearance = -d if kept_off else d
    if d > _ON_LINE_M:
        away = (p - near[k]) / d
        if kept_off:
            away = -away
        return clearance, math.atan2(float(away[1]), float(away[0]))
    edge = ab[k] / math.sqrt(float(den[k]))
    normal = np.array([-edge[1], edge[0]])
    probe = near[k] + 0.01 * normal
    if point_in_polygon(probe, border.polygon) != free_inside:
        normal = -normal
    return clearance, math.atan2(float(normal[1]), float(normal[0]))
