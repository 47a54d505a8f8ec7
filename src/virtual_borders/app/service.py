"""The teaching service: live teaching on a robot, free of any middleware.

Every front end (the ROS 1 node, the ROS 2 node, the web page, the simulator's ``--web`` mode) is a
thin adapter on this class: it converts messages into ``on_frame`` calls and calls ``cancel``,
``undo``, ``remove`` and ``save``; the service owns the session and its iteration, readiness, the
taught map (through the workspace) and change notifications.

Life cycle: the service waits for the prior map, the camera intrinsics and the camera mount (any
order); then each camera frame is one ``TeachingSession.step``. A DONE teaching adds its border to
the workspace, the posterior (prior + all borders) becomes the next teaching's prior and the
session resets. Cancelled and failed teachings leave the map as it was.

Not thread-safe: a front end calls it under one lock. Subscribers are called synchronously, under
that lock, so they must only queue what they get.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Protocol

import numpy as np

from ..core.camera import CameraIntrinsics, CameraMount
from ..core.geometry import FloatArray, Pose2D
from ..core.grid import OccupancyGrid
from ..core.kinds import TaughtBorder
from ..errors import ConfigError, RegistryError, TeachingError, VirtualBordersError
from ..io.workspace import Workspace
from ..teaching.config import TeachingConfig
from ..teaching.controller import STOP, VelocityCommand
from ..teaching.events import ACTIVE_STATES, Event, EventKind, Outcome, OutcomeKind, TeachingState
from ..teaching.session import TeachingSession

# The states in which a teaching is under way (the robot may move; undo must wait).
ACTIVE = ACTIVE_STATES
# While recording, subscribers get the path being drawn this often (s of the frames' time).
PATH_REFRESH_S = 0.2
# A frame older than the last one by more than this is a jump of the clock, not jitter (s).
TIME_JUMP_BACK_S = 1.0

InterfaceFactory = Callable[[CameraIntrinsics, CameraMount], Any]


@dataclass(frozen=True)
class ServiceConfig:
    """What the service needs besides its inputs.

    ``mount`` None: the camera mount comes later (e.g. from tf). ``output``: where ``save``
    writes the bundle (None: borders stay in memory). ``auto_save``: save after every change.
    ``resume``: continue the borders already in ``output``'s registry."""

    teaching: TeachingConfig = field(default_factory=TeachingConfig)
    mount: CameraMount | None = field(default_factory=CameraMount)
    output: Path | None = None
    auto_save: bool = False
    resume: bool = False
    frame_id: str = "map"
    output_arg: str = "output"  # how messages name the output (a parameter, an argument)


@dataclass(frozen=True)
class Notification:
    """A change subscribers hear about. ``kind``: "state", "events", "path", "outcome",
    "borders" (the registry changed: taught, undone, removed, toggled, reloaded) or "saved".
    ``data``: plain values (JSON-friendly) describing it."""

    kind: str
    data: dict[str, Any]


Subscriber = Callable[[Notification], None]


@dataclass(frozen=True)
class FrameResult:
    """What one processed frame asks the front end to do.

    ``command``: the twist to send, or None to send nothing (idle and already stopped, so a
    navigation stack sharing cmd_vel is not overridden). ``outcome``: a teaching that ended in
    this frame. ``map_changed``: publish the posterior and the mask again."""

    command: VelocityCommand | None
    state: TeachingState
    events: tuple[Event, ...] = ()
    outcome: Outcome | None = None
    map_changed: bool = False
    markers_changed: bool = False
    state_changed: bool = False
    saved: tuple[Path, ...] = ()
    save_error: str = ""


@dataclass(frozen=True)
class ServiceResult:
    """The answer to a request (cancel, undo, remove, save) and what the front end must republish."""

    success: bool
    message: str
    command: VelocityCommand | None = None
    map_changed: bool = False
    markers_changed: bool = False
    state_changed: bool = False
    outcome: Outcome | None = None


# The severities a front end logs at: one vocabulary for the ROS 1 and ROS 2 nodes and the
# simulated robots' bridges.
LogLevel = Literal["debug", "info", "warn", "error"]


class FrontEnd(Protocol):
    """What a middleware front end (the ROS 1 and the ROS 2 node) does on the service's word.

    ``TeachingService.deliver`` and ``request`` decide what is sent, logged and published, in
    which order and with which text, so the two nodes cannot drift apart; a front end only knows
    its messages and publishers."""

    def send(self, command: VelocityCommand) -> None:
        """Publish a velocity command."""

    def log(self, level: LogLevel, message: str) -> None:
        """One log line."""

    def publish_outcome(self, text: str) -> None:
        """The latched outcome topic."""

    def publish_maps(self) -> None:
        """The posterior, the masks and the markers."""

    def publish_markers(self) -> None:
        """The border markers."""

    def publish_state(self) -> None:
        """The latched state topic."""


def marker_interface_factory(marker: Any = None) -> InterfaceFactory:
    """The ArUco cube interface (imports OpenCV only when the first interface is made)."""

    def make(intrinsics: CameraIntrinsics, mount: CameraMount) -> Any:
        from ..interfaces.markers import MarkerConfig, MarkerInterface

        return MarkerInterface(intrinsics, mount, marker if marker is not None else MarkerConfig())

    return make


class TeachingService:
    """Live teaching: see the module docstring."""

    def __init__(
        self,
        config: ServiceConfig,
        interface_factory: InterfaceFactory | None = None,
        wall_clock: Callable[[], float] = time.time,
    ) -> None:
        """``wall_clock``: seconds since the epoch, for the registry's ``created`` stamps (the
        frames' own time may be simulated or ROS time, which says nothing about the date)."""
        self.config = config
        self._wall_clock = wall_clock
        self._factory = interface_factory or marker_interface_factory()
        self.intrinsics: CameraIntrinsics | None = None
        self.mount: CameraMount | None = config.mount
        self.workspace: Workspace | None = None
        self.session: TeachingSession | None = None
        self._prior_path: Path | None = None
        self._handled: Outcome | None = None
        self._last_t: float | None = None
        self._last_pose: Pose2D | None = None
        self._moving = False  # the last command sent was not zero
        self._state_sent: TeachingState | None = None
        self._markers_t: float | None = None
        self._subscribers: list[Subscriber] = []
        # Borders removed that no front end has announced yet (``announce_removals``), each with
        # who removed it ("": the request being answered).
        self._gone: list[tuple[str, str]] = []
        self.last_outcome: Outcome | None = None
        self.last_events: tuple[Event, ...] = ()

    # ------------------------------------------------------------------ notifications

    def subscribe(self, callback: Subscriber) -> Callable[[], None]:
        """Call ``callback`` on every change; returns the function that unsubscribes it."""
        self._subscribers.append(callback)

        def unsubscribe() -> None:
            if callback in self._subscribers:
                self._subscribers.remove(callback)

        return unsubscribe

    def _notify(self, kind: str, **data: Any) -> None:
        note = Notification(kind, data)
        for callback in list(self._subscribers):
            callback(note)

    # ------------------------------------------------------------------ inputs

    def set_prior(self, grid: OccupancyGrid, path: Path | None = None) -> bool:
        """A new prior map (from a map topic or a file). Returns True: the map changed.

        Taught borders stay (they are in the map frame) and are merged into the new prior."""
        cfg = self.config
        if self.workspace is None:
            # Never fall back to an empty registry when resuming fails: a later save would erase
            # the borders. The error propagates and nothing is kept.
            self.workspace = Workspace.in_memory(
                grid,
                cfg.output,
                prior_path=path,
                frame_id=cfg.frame_id,
                # The service saves itself after each change (auto_save), so that a failed save
                # keeps the border in memory for the next one instead of dropping it.
                autosave=False,
                resume=cfg.resume,
                arg=cfg.output_arg,
            )
            self._prior_path = path
        else:
            self.workspace.set_prior(grid)
        if self.session is not None and self.session.state not in ACTIVE:
            self.session.reset(self.workspace.posterior, obstacles=self.workspace.prior)
        self._maybe_start()
        self._notify("borders", borders=self.border_rows(), reason="prior")
        return True

    def set_intrinsics(self, intrinsics: CameraIntrinsics) -> bool:
        """The first camera_info's intrinsics; later ones are ignored (returns False)."""
        if self.intrinsics is not None:
            return False
        self.intrinsics = intrinsics
        self._maybe_start()
        return True

    def set_mount(self, mount: CameraMount) -> None:
        """The camera mount, when it was not known at start (e.g. read from tf)."""
        if self.mount is None:
            self.mount = mount
            self._maybe_start()

    def waiting_for(self, mount_source: str = "the camera mount") -> list[str]:
        """What the service still needs before it can teach (empty when ready)."""
        missing = []
        if self.workspace is None:
            missing.append("the prior map")
        if self.intrinsics is None:
            missing.append("camera_info")
        if self.mount is None:
            missing.append(mount_source)
        return missing

    @property
    def ready(self) -> bool:
        return self.session is not None

    @property
    def state(self) -> TeachingState | None:
        return self.session.state if self.session is not None else None

    @property
    def base_prior(self) -> OccupancyGrid | None:
        return self.workspace.prior if self.workspace is not None else None

    @property
    def posterior(self) -> OccupancyGrid | None:
        return self.workspace.posterior if self.workspace is not None else None

    @property
    def borders(self) -> tuple[TaughtBorder, ...]:
        return self.workspace.borders if self.workspace is not None else ()

    def _maybe_start(self) -> None:
        if self.session is not None or self.waiting_for():
            return
        assert self.intrinsics is not None and self.mount is not None and self.workspace is not None
        iface = self._factory(self.intrinsics, self.mount)
        # The guard keeps the robot off the physical map only: taught borders are not obstacles.
        self.session = TeachingSession(
            iface, self.mount, self.config.teaching, prior=self.workspace.posterior, obstacles=self.workspace.prior
        )
        self._notify("state", state=self.state_text())

    def check_frame_size(self, width: int, height: int) -> str:
        """Why a frame of this size cannot be used ("" when it can)."""
        i = self.intrinsics
        if i is not None and (width, height) != (i.width, i.height):
            return f"image size: expected {i.width} x {i.height} (camera_info), got {width} x {height}"
        return ""

    # ------------------------------------------------------------------ per frame

    def on_frame(self, t: float, observation: Any, pose: Pose2D | None) -> FrameResult:
        """Step the session with one observation (e.g. a camera frame) taken at ``t`` (s) and the
        robot pose at that time (None when localization is missing or stale: the session then
        stops the robot)."""
        session = self.session
        if session is None:
            return FrameResult(None, TeachingState.IDLE)
        if self._last_t is not None and t < self._last_t - TIME_JUMP_BACK_S:
            # The clock jumped back (a simulator reset, a looping bag): clamping would freeze the
            # session's clock, so its timeouts would never fire; start the teaching afresh.
            session.reset(self._posterior_for_session())
            self._last_t = None
        # Frames may arrive slightly out of order; the session needs a monotonic time.
        t = t if self._last_t is None else max(t, self._last_t)
        self._last_t = t
        if pose is not None:
            self._last_pose = pose
        result = session.step(t, pose, observation)
        return self._after_step(t, result.command, result.events)

    def stop_for_stale(self) -> VelocityCommand | None:
        """Inputs went stale: a zero twist to send (None when the robot is idle and stopped)."""
        if self.session is None:
            return None
        if self.session.state in ACTIVE or self._moving:
            self._moving = False
            return STOP
        return None

    def shutdown_command(self) -> VelocityCommand | None:
        """The zero twist to send on shutdown when a teaching was under way or the robot moved."""
        return self.stop_for_stale()

    def _after_step(self, t: float, command: VelocityCommand, events: tuple[Event, ...]) -> FrameResult:
        session = self.session
        assert session is not None
        outcome = session.outcome
        new_outcome = outcome if outcome is not None and outcome is not self._handled else None
        map_changed = False
        saved: tuple[Path, ...] = ()
        save_error = ""
        if new_outcome is not None:
            self._handled = new_outcome
            self.last_outcome = new_outcome
            if new_outcome.kind is OutcomeKind.DONE and new_outcome.border is not None:
                try:
                    saved = self._add_border(new_outcome.border)
                except VirtualBordersError as exc:
                    save_error = str(exc)
                map_changed = True
        state = session.state
        send = self._command_to_send(command, state)
        state_changed = state is not self._state_sent
        self._state_sent = state
        recording = state in (TeachingState.RECORD, TeachingState.KEEP_OFF)
        markers = map_changed or state_changed or (
            recording and (self._markers_t is None or t - self._markers_t >= PATH_REFRESH_S)
        )
        if markers:
            self._markers_t = t
        if events:
            self.last_events = events
            self._notify("events", t=t, events=[{"kind": e.kind.value, "detail": e.detail} for e in events])
        if state_changed:
            self._notify("state", state=state.value, t=t)
        if markers and recording:
            self._notify("path", t=t, path=_points(session.recorded_path), seed=_point(self.keep_off_point()))
        if new_outcome is not None:
            self._notify("outcome", outcome=self.outcome_text(new_outcome), result=new_outcome.kind.value)
        if map_changed:
            self._notify("borders", borders=self.border_rows(), reason="taught")
        return FrameResult(send, state, events, new_outcome, map_changed, markers, state_changed, saved, save_error)

    def _command_to_send(self, command: VelocityCommand, state: TeachingState) -> VelocityCommand | None:
        if state in ACTIVE or self._moving or not command.is_zero:
            self._moving = not command.is_zero
            return command
        return None

    def _add_border(self, border: TaughtBorder) -> tuple[Path, ...]:
        """Merge a taught border; with auto-save it is saved at once (returns the files)."""
        ws = self.workspace
        assert ws is not None and self.session is not None
        try:
            ws.add(border.replace(created=float(self._wall_clock())))
        finally:
            self.session.reset(self._posterior_for_session())
        return self._auto_save()

    def _auto_save(self) -> tuple[Path, ...]:
        if self.config.auto_save and self.config.output is not None:
            return self.save()
        return ()

    def _posterior_for_session(self) -> OccupancyGrid | None:
        return self.workspace.posterior if self.workspace is not None else None

    # ------------------------------------------------------------------ requests

    def _not_ready(self) -> ServiceResult | None:
        if self.session is None or self.workspace is None:
            return ServiceResult(False, "not ready: waiting for " + ", ".join(self.waiting_for()))
        return None

    def cancel(self) -> ServiceResult:
        """Abandon the teaching under way; the map stays as it was."""
        refused = self._not_ready()
        if refused is not None:
            return refused
        session = self.session
        assert session is not None
        if session.state not in ACTIVE:
            return ServiceResult(False, f"no teaching to cancel (state {session.state.value})")
        t = self._last_t if self._last_t is not None else 0.0
        session.inject(Event(EventKind.CANCEL, t, "cancel requested"))
        # Apply it now (no new observation), so the answer says what happened.
        step = session.step(t, self._last_pose, None)
        result = self._after_step(t, step.command, step.events)
        cancelled = result.outcome is not None and result.outcome.kind is OutcomeKind.CANCELLED
        if not cancelled:
            return ServiceResult(False, f"cancel refused in state {session.state.value}", result.command,
                                 result.map_changed, result.markers_changed, result.state_changed)
        # Whatever the controller said, a cancelled teaching stops the robot.
        command = STOP if (result.command is not None or self._moving) else None
        self._moving = False
        return ServiceResult(True, "teaching cancelled; the map is unchanged", command,
                             False, True, result.state_changed, result.outcome)

    def _edit(self, what: Callable[[Workspace], str]) -> ServiceResult:
        """Run a registry edit when no teaching is under way; rebuild the session's prior."""
        refused = self._not_ready()
        if refused is not None:
            return refused
        session, ws = self.session, self.workspace
        assert session is not None and ws is not None
        if session.state in ACTIVE:
            return ServiceResult(False, f"a teaching is under way (state {session.state.value}): cancel it first")
        before = [b.id for b in ws.borders]
        try:
            msg = what(ws)
        except VirtualBordersError as exc:
            return ServiceResult(False, str(exc))
        self._note_gone(before)
        session.reset(ws.posterior)
        self._handled = None
        n = len(ws.borders)
        msg += f"; {n} border{'s' if n != 1 else ''} left"
        self._notify("borders", borders=self.border_rows(), reason="edited")
        try:
            if self._auto_save():
                msg += "; saved"
        except VirtualBordersError as exc:
            msg += f"; not saved: {exc}"
        return ServiceResult(True, msg, None, True, True, False)

    def undo(self) -> ServiceResult:
        """Remove the most recently taught border and rebuild the posterior."""
        return self._edit(lambda ws: f"removed border {ws.undo().id}")

    def remove(self, border_id: str) -> ServiceResult:
        """Remove a border by id and rebuild the posterior."""
        return self._edit(lambda ws: f"removed border {ws.remove(border_id.strip()).id}")

    def set_enabled(self, border_id: str, enabled: bool) -> ServiceResult:
        word = "enabled" if enabled else "disabled"
        return self._edit(lambda ws: f"{word} border {ws.set_enabled(border_id, enabled).id}")

    def update(self, border_id: str, **changes: Any) -> ServiceResult:
        """Change fields of one border (e.g. a wall's width, a zone's speed limit)."""
        return self._edit(lambda ws: f"changed border {ws.update(border_id.strip(), **changes).id}")

    def add_border(self, border: TaughtBorder) -> ServiceResult:
        """Add a border made elsewhere (e.g. drawn on the web page)."""
        return self._edit(lambda ws: f"added border {ws.add(border).id}")

    def save(self) -> tuple[Path, ...]:
        """Write the whole bundle through the workspace. Returns the files written."""
        ws = self.workspace
        if self.config.output is None:
            raise ConfigError(f"save: expected {self.config.output_arg} to be set")
        if ws is None:
            raise TeachingError("save: nothing to save yet (no prior map)")
        try:
            files = ws.save()
        except RegistryError:
            self._notify("borders", borders=self.border_rows(), reason="reloaded")
            raise
        self._notify("saved", files=[str(f) for f in files])
        return files

    def refresh(self) -> bool:
        """Pick up edits another writer saved (the CLI, the web page); True when there were some."""
        ws = self.workspace
        before = [b.id for b in self.borders]
        if ws is None or not ws.refresh():
            return False
        self._note_gone(before, "another writer's save")
        if self.session is not None and self.session.state not in ACTIVE:
            self.session.reset(ws.posterior)
        self._notify("borders", borders=self.border_rows(), reason="reloaded")
        return True

    # ------------------------------------------------------------------ views

    def keepout(self) -> OccupancyGrid | None:
        """The Nav2 keepout mask of the taught borders (100 kept off, 0 elsewhere)."""
        return self.workspace.keepout() if self.workspace is not None else None

    def recording(self) -> FloatArray | None:
        """The path being recorded (N, 2), map frame, or None when no recording is under way."""
        s = self.session
        if s is not None and s.state in (TeachingState.RECORD, TeachingState.KEEP_OFF):
            return s.recorded_path
        return None

    def keep_off_point(self) -> FloatArray | None:
        """Where the person showed the side to keep off (KEEP_OFF only), map frame."""
        s = self.session
        if s is None or s.state is not TeachingState.KEEP_OFF:
            return None
        obs = s.keep_off_observation
        if obs is None:
            return None
        return obs.robot.transform_points(np.asarray(obs.target_robot).reshape(1, 2))[0]

    def state_text(self) -> str:
        """A TeachingState value, or ``waiting`` before the service is ready."""
        return "waiting" if self.session is None else self.session.state.value

    def outcome_text(self, outcome: Outcome) -> str:
        """``done b3: border taught``, ``failed: <reason>`` or ``cancelled: <reason>``. A done
        teaching keeps its reason: it may say the robot could not back off the new border."""
        text = outcome.kind.value
        if outcome.kind is OutcomeKind.DONE and self.borders:
            text += f" {self.borders[-1].id}"
        return f"{text}: {outcome.reason}" if outcome.reason else text

    def announce(self, outcome: Outcome, front: FrontEnd) -> None:
        """An ended teaching on the outcome topic and in the log."""
        text = self.outcome_text(outcome)
        front.log("info" if outcome.kind is OutcomeKind.DONE else "warn", f"teaching {text}")
        front.publish_outcome(text)

    def deliver(self, result: FrameResult, front: FrontEnd) -> None:
        """Hand one frame's result to ``front``: the command first (the base waits on it), then
        the events, the outcome and the save in the log, and what is to be republished."""
        if result.command is not None:
            front.send(result.command)
        for ev in result.events:
            front.log("debug" if ev.ignored else "info", f"event {ev.kind.name}: {ev.detail}")
        if result.outcome is not None:
            self.announce(result.outcome, front)
        if result.save_error:
            front.log("error", f"auto_save failed: {result.save_error}")
        elif result.saved:
            front.log("info", "saved " + ", ".join(str(p) for p in result.saved))
        _republish(front, result.map_changed, result.markers_changed, result.state_changed)

    def request(self, call: Callable[[], ServiceResult], by: str, front: FrontEnd) -> ServiceResult:
        """Run one request (cancel, undo, remove, save; ``by`` names how it was asked, e.g.
        ``~undo``) and hand its result to ``front`` (see ``announce_removals``)."""
        result = call()
        if result.command is not None:
            front.send(result.command)
        _republish(front, result.map_changed, result.markers_changed, result.state_changed)
        if result.outcome is not None:
            self.announce(result.outcome, front)
        if result.success:
            self.announce_removals(by, front)
        front.log("info" if result.success else "warn", f"{by}: {result.message}")
        return result

    def _note_gone(self, before: list[str], by: str = "") -> None:
        now = {b.id for b in self.borders}
        noted = {b for b, _ in self._gone}
        self._gone += [(b, by) for b in before if b not in now and b not in noted]

    def edited(self, by: str, front: FrontEnd) -> None:
        """After an edit made elsewhere (the web page, ``by``): republish, announce removals."""
        front.publish_maps()
        self.announce_removals(by, front)

    def announce_removals(self, by: str, front: FrontEnd) -> None:
        """Borders removed since ``front`` last heard, on the outcome topic: that topic is
        latched, and left at ``done b1`` it would go on announcing a border that is gone."""
        gone, self._gone = self._gone, []
        n = len(self.borders)
        for who in dict.fromkeys(w or by for _, w in gone):
            ids = [b for b, w in gone if (w or by) == who]
            text = f"removed {', '.join(ids)}: by {who}, {n} border{'s' if n != 1 else ''} left"
            front.log("info", f"teaching {text}")
            front.publish_outcome(text)

    def border_rows(self) -> list[dict[str, Any]]:
        from ..io.registry import borders_summary

        return borders_summary(self.borders)


def _republish(front: FrontEnd, maps: bool, markers: bool, state: bool) -> None:
    if maps:
        front.publish_maps()  # the markers with them
    elif markers:
        front.publish_markers()
    if state:
        front.publish_state()


def _points(p: FloatArray | None) -> list[list[float]]:
    if p is None:
        return []
    return [[round(float(x), 4), round(float(y), 4)] for x, y in np.asarray(p).reshape(-1, 2)]


def _point(p: FloatArray | None) -> list[float] | None:
    return None if p is None else [round(float(p[0]), 4), round(float(p[1]), 4)]

