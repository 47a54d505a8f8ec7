"""One teaching session: interface events + robot pose in, velocity command out, border at the end.

``TeachingSession.step`` is a function of its inputs and the session's state only: it reads no
clock, does no I/O, and the same inputs give the same outputs, on a robot or in the simulator.

Per step: the interface turns the observation into events and a target; the events (injected
ones first) go through the state machine's table; the target is remembered in the map frame
(so the robot can keep heading for it briefly when it is lost, and so the keep-off point is
known); in RECORD the pose is recorded; the controller makes the command; in KEEP_OFF a robot
that stood still for ``done_after_still_s`` finishes the teaching.

After an outcome the session is IDLE and keeps ``outcome``, ``border`` and ``posterior`` until the
next teaching begins (green or blue). That next teaching starts from the last posterior when the
last one was DONE, so borders taught one after the other accumulate; ``reset(prior)`` sets the
prior explicitly.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core.border import Border
from ..core.camera import CameraMount
from ..core.fusion import apply_border
from ..core.geometry import FloatArray, Pose2D, wrap_angle
from ..core.grid import OccupancyGrid
from ..errors import BorderError, TeachingError
from .config import BorderSource, KeepOffMethod, TeachingConfig
from .controller import STOP, FollowController, FollowMode, VelocityCommand
from .events import IGNORED_PREFIX, Event, EventKind, Outcome, OutcomeKind, TeachingState
from .extraction import extract_polygon
from .keepoff import KeepOffObservation, keep_off_point
from .machine import Action, TeachingMachine, Transition
from .recorder import PointTrail, PoseRecorder

if TYPE_CHECKING:
    from .hri import HumanRobotInterface, Target

__all__ = ["LogEntry", "StepResult", "TeachingSession", "VelocityCommand"]

_MODE = {
    TeachingState.IDLE: FollowMode.STOP,
    TeachingState.START: FollowMode.FOLLOW,
    TeachingState.RECORD: FollowMode.FOLLOW,
    TeachingState.KEEP_OFF: FollowMode.TURN,
}


@dataclass(frozen=True)
class StepResult:
    """The command to send now, the events handled this step (refused ones carry an
    ``ignored: …`` detail; ticks are not listed) and the state after the step."""

    command: VelocityCommand
    events: tuple[Event, ...]
    state: TeachingState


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
    border: Border | None
    posterior: OccupancyGrid | None
    record_started_t: float | None
    finished_t: float | None
    _polygon: FloatArray | None
    _keepoff_obs: KeepOffObservation | None
    _final_pose: Pose2D | None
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
    ) -> None:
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

    def reset(self, prior: OccupancyGrid | None) -> None:
        """Start afresh from ``prior`` (e.g. the last posterior): IDLE, nothing recorded."""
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
        pose = pose_in_map
        output = self.interface.observe(t, observation)
        queued, self._queue = self._queue, []
        reported = [self._dispatch(ev, t, pose) for ev in (*queued, *output.events)]

        visibility = self._note_target(t, pose, output.target)
        if visibility is not None:
            reported.append(self._dispatch(visibility, t, pose))

        if self.state is TeachingState.RECORD and pose is not None:
            self._recorder.add(t, pose)
        if self.state is TeachingState.KEEP_OFF and pose is not None:
            self._final_pose = pose

        command = self._command(t, pose)
        if self.state is TeachingState.KEEP_OFF:
            tr = self._machine.handle(Event(EventKind.TICK, t))
            if tr.action is Action.CHECK_DONE and self._still_long_enough(t, pose, command):
                self._finish(t)
        if self.state is TeachingState.IDLE and not command.is_zero:
            command = STOP
            self._controller.reset()
        return StepResult(command, tuple(reported), self.state)

    def border_variants(self) -> dict[tuple[BorderSource, KeepOffMethod], Border | str]:
        """Every (border source, keep-off method) combination built from this recording; a str is
        the reason that combination gives no border. Lets an evaluation compare the methods on
        one and the same trial."""
        out: dict[tuple[BorderSource, KeepOffMethod], Border | str] = {}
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
        self._keepoff_obs = None
        self._final_pose = None
        self._still_anchor = None
        self._still_since = None
        self._target_map = None
        self._target_t = None
        self._target_visible = False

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
            self.record_started_t, self.finished_t = t, None
            if pose is not None:
                self._recorder.add(t, pose)
        elif a is Action.END_RECORD:
            if pose is not None:
                self._recorder.add(t, pose, force=True)
            self.finished_t = t
            self._keepoff_obs = None
            self._final_pose = pose
            self._still_anchor, self._still_since = None, t
            polygon = self._polygon_or_reason(self.config.border_source)
            if isinstance(polygon, str):
                self._fail(t, polygon)
            else:
                self._polygon = polygon
        elif a in (Action.CANCEL, Action.CANCEL_AND_FOLLOW):
            self._recorder.clear()
            self._trail.clear()
            self._polygon = None
            self._keepoff_obs = None
            self.border = self.posterior = None
            self.outcome = Outcome(OutcomeKind.CANCELLED, None, tr.note, t)

    def _begin_teaching(self) -> None:
        if self.outcome is not None and self.outcome.kind is OutcomeKind.DONE and self.posterior is not None:
            self._prior = self.posterior
        self.outcome = None
        self.border = self.posterior = None
        self._polygon = None
        self._keepoff_obs = None

    def _note_target(self, t: float, pose: Pose2D | None, target: Target | None) -> Event | None:
        """Remember the target in the map frame, feed the trail and the keep-off sighting, and
        return a TARGET event when the target appeared or has been lost beyond the timeout."""
        if target is not None and pose is not None:
            point = pose.transform_points(target.position_robot.reshape(1, 2))[0]
            self._target_map, self._target_t = point, t
            if self.state is TeachingState.RECORD:
                self._trail.add(t, point)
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
        return self._controller.command(t, target, _MODE[self.state])

    def _still_long_enough(self, t: float, pose: Pose2D | None, command: VelocityCommand) -> bool:
        if pose is None or self._still_since is None:
            return False
        cfg = self.config
        anchor = self._still_anchor
        moving = (
            anchor is None
            or abs(command.v) > cfg.still_speed_eps
            or abs(command.omega) > cfg.still_omega_eps
            or math.hypot(pose.x - anchor.x, pose.y - anchor.y) > cfg.still_distance_m
            or abs(wrap_angle(pose.theta - anchor.theta)) > cfg.still_angle_rad
        )
        if moving:
            self._still_anchor, self._still_since = pose, t
            return False
        return t - self._still_since >= cfg.done_after_still_s

    def _finish(self, t: float) -> None:
        if self._polygon is None:  # END_RECORD failed already; cannot happen in KEEP_OFF
            self._fail(t, "no border polygon")
            return
        made = self._make_border(self._polygon, self.config.border_source, self.config.keep_off_method, t)
        if isinstance(made, str):
            self._fail(t, made)
            return
        self.border = made
        if self._prior is not None:
            self.posterior = apply_border(self._prior, made)
        self._machine.end(OutcomeKind.DONE)
        self.outcome = Outcome(OutcomeKind.DONE, made, "border taught", t)

    def _fail(self, t: float, reason: str) -> None:
        self._machine.end(OutcomeKind.FAILED)
        self.border = self.posterior = None
        self.outcome = Outcome(OutcomeKind.FAILED, None, reason, t)

    def _polygon_or_reason(self, source: BorderSource) -> FloatArray | str:
        if self.finished_t is None:
            return "recording not finished"
        path = self._recorder.path if source is BorderSource.ROBOT_PATH else self._trail.points
        what = "recorded robot path" if source is BorderSource.ROBOT_PATH else "marker trail"
        cfg = self.config
        try:
            return extract_polygon(
                path,
                tolerance_m=cfg.simplify_tolerance_cells * self.resolution,
                min_area_m2=cfg.min_area_m2,
                close_distance_m=cfg.close_loop_distance_m,
                what=what,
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
