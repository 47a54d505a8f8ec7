"""The ROS-free core of ``vborders ros teach``: parameters, and the node's logic around a
TeachingSession (prior map, registry, iterative teaching, undo, save, what to publish when).

``node.py`` wraps this in rospy: it converts messages, looks up tf, owns the publishers and calls
into ``TeachCore`` under one lock. Keeping the logic here lets it be tested without ROS.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core.camera import CameraIntrinsics, CameraMount
from ..core.fusion import virtual_mask
from ..core.geometry import Pose2D
from ..core.grid import OccupancyGrid
from ..errors import ConfigError, RegistryError, TeachingError, VirtualBordersError
from ..io.registry import Registry, load_registry, registry_path_for, same_file
from ..teaching.config import BorderSource, KeepOffMethod, TeachingConfig
from ..teaching.controller import STOP, VelocityCommand
from ..teaching.events import Event, EventKind, Outcome, OutcomeKind, TeachingState
from ..teaching.session import TeachingSession
from .convert import MarkerSpec, border_marker_specs, keepout_mask

if TYPE_CHECKING:
    from ..interfaces.base import HumanRobotInterface

NODE_NAME = "virtual_borders"
ACTIVE = frozenset({TeachingState.START, TeachingState.RECORD, TeachingState.KEEP_OFF})
# While recording, the border being drawn in RViz is refreshed this often (s of ROS time).
_MARKER_REFRESH_S = 0.5

InterfaceFactory = Callable[[CameraIntrinsics, CameraMount], "HumanRobotInterface"]

# A frame older than the last one by more than this is a jump of ROS time, not jitter (s).
TIME_JUMP_BACK_S = 1.0


# ---------------------------------------------------------------------------------------------
# Parameters


@dataclass(frozen=True)
class ParamSpec:
    """One private parameter (``~name``): its default, type and meaning (for the README table)."""

    name: str
    default: Any
    kind: type
    doc: str
    positive: bool = False  # numbers must be > 0
    unit: str = ""


def teach_param_specs() -> tuple[ParamSpec, ...]:
    """Every ``~parameter`` of the teaching node, defaults taken from the project's configs."""
    from ..interfaces.markers import MarkerConfig

    marker = MarkerConfig()
    mount = CameraMount()
    teach = TeachingConfig()
    ctrl = teach.controller
    P = ParamSpec
    return (
        P("map_frame", "map", str, "global frame of the map, the posterior and the robot pose"),
        P("base_frame", "base_link", str, "robot frame; the pose is tf map_frame -> base_frame"),
        P("camera_frame", "", str, "camera optical frame; when set, the camera mount is read from tf "
          "(base_frame -> camera_frame) and the camera_* parameters are ignored"),
        P("camera_x", mount.x, float, "camera position in base_frame, forward", unit="m"),
        P("camera_y", mount.y, float, "camera position in base_frame, left", unit="m"),
        P("camera_z", mount.z, float, "camera height above the floor (the paper's RC)", unit="m"),
        P("camera_pitch", mount.pitch, float, "camera tilt, positive looks down", unit="rad"),
        P("camera_yaw", mount.yaw, float, "camera pan, positive looks left", unit="rad"),
        P("camera_roll", mount.roll, float, "camera roll about its optical axis", unit="rad"),
        # 0.4, not 0.5: the zero Twist must be out within 0.5 s of wall time after the inputs stop,
        # and the watchdog needs a few milliseconds after the deadline.
        P("stale_timeout", 0.4, float, "images or tf older than this (steady clock, and ROS time) stop "
          "the robot: a zero Twist within a few ms after", positive=True, unit="s"),
        P("rate", 20.0, float, "watchdog rate: how often staleness is checked and zero Twists sent",
          positive=True, unit="Hz"),
        P("prior_map_yaml", "", str, "prior map file (map_server YAML); empty: subscribe to the map topic"),
        P("output_yaml", "", str, "where ~save writes the posterior (YAML + image), its registry "
          "<stem>.borders.json, the Nav2 mask <stem>_keepout.yaml and its filter parameters "
          "<stem>_keepout_params.yaml"),
        P("auto_save", False, bool, "save to output_yaml after every taught border"),
        P("resume", False, bool, "start from the borders of output_yaml's registry if it exists"),
        P("marker_dictionary", marker.dictionary, str, "ArUco dictionary of the cube's markers"),
        P("green_id", marker.green_id, int, "marker id meaning guide / cancel"),
        P("blue_id", marker.blue_id, int, "marker id meaning record"),
        P("red_id", marker.red_id, int, "marker id meaning end recording, show keep-off side"),
        P("marker_length", marker.marker_length_m, float, "side of the black marker square",
          positive=True, unit="m"),
        P("cube_size", marker.cube_size_m, float, "edge of the marker cube", positive=True, unit="m"),
        P("debounce_frames", marker.debounce_frames, int, "frames a colour must be seen before it counts",
          positive=True),
        P("keep_off_method", teach.keep_off_method.value, str, "keep-off point: exact (marker pose) "
          "or paper (distance along the heading)"),
        P("border_source", teach.border_source.value, str, "polygon from robot_path (the paper) or "
          "marker_trail"),
        P("done_after_still", teach.done_after_still_s, float, "teaching ends when the robot has "
          "not moved this long in Keep Off", positive=True, unit="s"),
        P("target_lost_timeout", teach.target_lost_timeout_s, float, "keep heading for a lost "
          "marker this long", positive=True, unit="s"),
        P("stop_distance", ctrl.stop_distance_m, float, "no forward motion closer than this to the "
          "marker", unit="m"),
        P("max_linear_speed", ctrl.v_max, float, "follow speed limit", positive=True, unit="m/s"),
        P("max_angular_speed", ctrl.omega_max, float, "turn rate limit", positive=True, unit="rad/s"),
    )


@dataclass(frozen=True)
class TeachParams:
    """The validated parameters of the teaching node."""

    map_frame: str
    base_frame: str
    camera_frame: str
    mount: CameraMount
    stale_timeout: float
    rate: float
    prior_map_yaml: Path | None
    output_yaml: Path | None
    auto_save: bool
    resume: bool
    marker: Any  # interfaces.markers.MarkerConfig (imported lazily: it pulls in OpenCV)
    teaching: TeachingConfig


def _coerce(spec: ParamSpec, value: Any) -> Any:
    where = f"parameter ~{spec.name}"
    if spec.kind is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.strip().lower() in ("true", "false"):
            return value.strip().lower() == "true"
        if isinstance(value, int) and value in (0, 1):
            return bool(value)
        raise ConfigError(f"{where}: expected true or false, got {value!r}")
    if spec.kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
        if spec.positive and value <= 0:
            raise ConfigError(f"{where}: expected an integer > 0, got {value}")
        return value
    if spec.kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ConfigError(f"{where}: expected a finite number, got {value!r}")
        if spec.positive and value <= 0:
            raise ConfigError(f"{where}: expected a number > 0, got {value}")
        return float(value)
    if not isinstance(value, str):
        raise ConfigError(f"{where}: expected a string, got {value!r}")
    return value.strip()


def _enum(cls: Any, name: str, value: str) -> Any:
    try:
        return cls(value.lower())
    except ValueError:
        known = ", ".join(m.value for m in cls)
        raise ConfigError(f"parameter ~{name}: expected one of {known}, got {value!r}") from None


def teach_params(get: Callable[[str, Any], Any]) -> TeachParams:
    """Read and validate the parameters; ``get(name, default)`` returns ``~name`` (e.g. a wrapper
    of rospy.get_param, or ``dict.get`` in a test). Raises ConfigError naming the parameter."""
    from ..interfaces.markers import MarkerConfig

    v = {s.name: _coerce(s, get(s.name, s.default)) for s in teach_param_specs()}
    for frame in ("map_frame", "base_frame"):
        if not v[frame] or v[frame].startswith("/"):
            raise ConfigError(f"parameter ~{frame}: expected a frame id without a leading '/', got {v[frame]!r}")
    v["camera_frame"] = v["camera_frame"].lstrip("/")
    mount = CameraMount(
        x=v["camera_x"], y=v["camera_y"], z=v["camera_z"],
        pitch=v["camera_pitch"], yaw=v["camera_yaw"], roll=v["camera_roll"],
    )
    try:
        marker = dataclasses.replace(
            MarkerConfig(),
            dictionary=v["marker_dictionary"],
            green_id=v["green_id"],
            blue_id=v["blue_id"],
            red_id=v["red_id"],
            marker_length_m=v["marker_length"],
            cube_size_m=v["cube_size"],
            debounce_frames=v["debounce_frames"],
        )
    except (ConfigError, ValueError, TypeError) as exc:
        raise ConfigError(f"marker parameters (~marker_dictionary, ~*_id, ~marker_length, ~cube_size): {exc}") from None
    try:
        defaults = TeachingConfig()
        controller = dataclasses.replace(
            defaults.controller,
            stop_distance_m=v["stop_distance"],
            v_max=v["max_linear_speed"],
            omega_max=v["max_angular_speed"],
        )
        teaching = dataclasses.replace(
            defaults,
            keep_off_method=_enum(KeepOffMethod, "keep_off_method", v["keep_off_method"]),
            border_source=_enum(BorderSource, "border_source", v["border_source"]),
            done_after_still_s=v["done_after_still"],
            target_lost_timeout_s=v["target_lost_timeout"],
            controller=controller,
        )
    except (ValueError, TypeError) as exc:  # a config's own validation that is not a ConfigError
        raise ConfigError(f"teaching parameters: {exc}") from None
    prior = Path(v["prior_map_yaml"]).expanduser() if v["prior_map_yaml"] else None
    out = Path(v["output_yaml"]).expanduser() if v["output_yaml"] else None
    if out is not None and out.suffix.lower() not in (".yaml", ".yml"):
        raise ConfigError(f"parameter ~output_yaml: expected a .yaml path, got {str(out)!r}")
    if out is not None and prior is not None and same_file(out, prior):
        raise ConfigError(f"parameter ~output_yaml: must not be the prior map {str(prior)!r} (it is never overwritten)")
    if out is not None and prior is not None and prior.exists():
        from ..io.outputs import check_outputs

        # ~save writes the posterior and its mask beside ~output_yaml: none of them may land on
        # the prior's YAML or image.
        check_outputs(
            prior,
            {
                "parameter ~output_yaml": out,
                "parameter ~output_yaml (its keepout mask)": out.with_name(out.stem + "_keepout.yaml"),
                "parameter ~output_yaml (its mask params)": out.with_name(out.stem + "_keepout_params.yaml"),
            },
        )
    if (v["auto_save"] or v["resume"]) and out is None:
        raise ConfigError("parameters ~auto_save and ~resume: expected ~output_yaml to be set")
    return TeachParams(
        map_frame=v["map_frame"],
        base_frame=v["base_frame"],
        camera_frame=v["camera_frame"],
        mount=mount,
        stale_timeout=v["stale_timeout"],
        rate=v["rate"],
        prior_map_yaml=prior,
        output_yaml=out,
        auto_save=v["auto_save"],
        resume=v["resume"],
        marker=marker,
        teaching=teaching,
    )


def param_table_markdown() -> str:
    """The parameter table of the README, made from ``teach_param_specs``."""
    rows = ["| parameter | default | unit | meaning |", "|---|---|---|---|"]
    for s in teach_param_specs():
        default = f"{s.default:.4g}" if isinstance(s.default, float) else str(s.default)
        if isinstance(s.default, bool):
            default = str(s.default).lower()
        if s.default == "":
            default = '""'
        rows.append(f"| `~{s.name}` | `{default}` | {s.unit} | {s.doc} |")
    return "\n".join(rows)


# ---------------------------------------------------------------------------------------------
# The node's logic


@dataclass(frozen=True)
class FrameResult:
    """What one processed frame asks the node to publish.

    ``command``: the Twist to send, or None to send nothing (idle and already stopped, so a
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
    """A std_srvs/Trigger answer and what the node must republish."""

    success: bool
    message: str
    command: VelocityCommand | None = None
    map_changed: bool = False
    markers_changed: bool = False
    state_changed: bool = False
    outcome: Outcome | None = None


class TeachCore:
    """The teaching node without ROS. Not thread-safe: the node calls it under one lock.

    Life cycle: it waits for the prior map, the camera intrinsics and the camera mount (any
    order); then each camera frame is one ``TeachingSession.step``. A DONE teaching adds its
    border to the registry, the posterior (prior + all borders) becomes the next teaching's prior
    and the session resets. Cancelled and failed teachings leave the map as it was.
    """

    def __init__(self, params: TeachParams, interface_factory: InterfaceFactory | None = None) -> None:
        self.params = params
        self._factory = interface_factory or self._marker_interface
        self.intrinsics: CameraIntrinsics | None = None
        self.mount: CameraMount | None = None if params.camera_frame else params.mount
        self.base_prior: OccupancyGrid | None = None
        self._prior_path: Path | None = None
        self.registry: Registry | None = None
        self.posterior: OccupancyGrid | None = None
        self.session: TeachingSession | None = None
        self._handled: Outcome | None = None
        self._last_t: float | None = None
        self._last_pose: Pose2D | None = None
        self._moving = False  # the last command sent was not zero
        self._state_sent: TeachingState | None = None
        self._markers_t: float | None = None
        self._resumed = False

    # ------------------------------------------------------------- inputs

    def _marker_interface(self, intrinsics: CameraIntrinsics, mount: CameraMount) -> HumanRobotInterface:
        from ..interfaces.markers import MarkerInterface

        return MarkerInterface(intrinsics, mount, self.params.marker)

    def set_prior(self, grid: OccupancyGrid, path: Path | None = None) -> bool:
        """A new prior map (from the map topic or the file). Returns True: the map changed.

        Taught borders stay (they are in the map frame) and are merged into the new prior."""
        old_path, self._prior_path = self._prior_path, path
        if self.registry is None:
            registry = Registry(prior=self._registry_prior_path())
            if self.params.resume and not self._resumed:
                try:
                    registry = self._resume(registry)
                except VirtualBordersError:
                    # Never fall back to an empty registry: a later save would erase the borders.
                    self._prior_path = old_path
                    raise
                self._resumed = True
            self.registry = registry
        self.base_prior = grid
        self.posterior = self.registry.posterior(grid)
        if self.session is not None and self.session.state not in ACTIVE:
            self.session.reset(self.posterior)
        self._maybe_start()
        return True

    def _resume(self, empty: Registry) -> Registry:
        out = self.params.output_yaml
        assert out is not None  # teach_params checks: resume needs output_yaml
        path = registry_path_for(out)
        if not path.exists():
            return empty
        loaded = load_registry(path)
        return dataclasses.replace(empty, borders=loaded.borders, next_id=loaded.next_id)

    def set_intrinsics(self, intrinsics: CameraIntrinsics) -> bool:
        """The first camera_info's intrinsics; later ones are ignored (returns False)."""
        if self.intrinsics is not None:
            return False
        self.intrinsics = intrinsics
        self._maybe_start()
        return True

    def set_mount(self, mount: CameraMount) -> None:
        """The camera mount read from tf (only used with ~camera_frame)."""
        if self.mount is None:
            self.mount = mount
            self._maybe_start()

    def waiting_for(self) -> list[str]:
        """What the node still needs before it can teach (empty when ready)."""
        missing = []
        if self.base_prior is None:
            missing.append("the prior map")
        if self.intrinsics is None:
            missing.append("camera_info")
        if self.mount is None:
            missing.append(f"tf {self.params.base_frame} -> {self.params.camera_frame}")
        return missing

    @property
    def ready(self) -> bool:
        return self.session is not None

    @property
    def state(self) -> TeachingState | None:
        return self.session.state if self.session is not None else None

    def _maybe_start(self) -> None:
        if self.session is not None or self.waiting_for():
            return
        assert self.intrinsics is not None and self.mount is not None and self.posterior is not None
        iface = self._factory(self.intrinsics, self.mount)
        self.session = TeachingSession(iface, self.mount, self.params.teaching, prior=self.posterior)

    def check_frame_size(self, width: int, height: int) -> str:
        """Why a frame of this size cannot be used ("" when it can)."""
        i = self.intrinsics
        if i is not None and (width, height) != (i.width, i.height):
            return f"image size: expected {i.width} x {i.height} (camera_info), got {width} x {height}"
        return ""

    # ------------------------------------------------------------- per frame

    def on_frame(self, t: float, image: Any, pose: Pose2D | None) -> FrameResult:
        """Step the session with one camera frame taken at ``t`` (s, ROS time) and the robot
        pose at that time (None when tf is missing or stale: the session then stops the robot)."""
        session = self.session
        if session is None:
            return FrameResult(None, TeachingState.IDLE)
        if self._last_t is not None and t < self._last_t - TIME_JUMP_BACK_S:
            # ROS time jumped back (a simulator reset, a looping bag): clamping would freeze the
            # session's clock, so its timeouts would never fire; start the teaching afresh.
            session.reset(self.posterior)
            self._last_t = None
        # Frames may arrive slightly out of order; the session needs a monotonic time.
        t = t if self._last_t is None else max(t, self._last_t)
        self._last_t = t
        if pose is not None:
            self._last_pose = pose
        result = session.step(t, pose, image)
        return self._after_step(t, result.command, result.events)

    def stop_for_stale(self) -> VelocityCommand | None:
        """Inputs went stale: a zero Twist to send (None when the robot is idle and stopped)."""
        if self.session is None:
            return None
        if self.session.state in ACTIVE or self._moving:
            self._moving = False
            return STOP
        return None

    def shutdown_command(self) -> VelocityCommand | None:
        """The zero Twist to send on shutdown when a teaching was under way or the robot moved."""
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
            if new_outcome.kind is OutcomeKind.DONE and new_outcome.border is not None:
                self._add_border(new_outcome)
                map_changed = True
                if self.params.auto_save:
                    try:
                        saved = self.save()
                    except VirtualBordersError as exc:
                        save_error = str(exc)
        state = session.state
        send = self._command_to_send(command, state)
        state_changed = state is not self._state_sent
        self._state_sent = state
        markers = map_changed or state_changed or (
            state in (TeachingState.RECORD, TeachingState.KEEP_OFF)
            and (self._markers_t is None or t - self._markers_t >= _MARKER_REFRESH_S)
        )
        if markers:
            self._markers_t = t
        return FrameResult(
            send, state, events, new_outcome, map_changed, markers, state_changed, saved, save_error
        )

    def _command_to_send(self, command: VelocityCommand, state: TeachingState) -> VelocityCommand | None:
        if state in ACTIVE or self._moving or not command.is_zero:
            self._moving = not command.is_zero
            return command
        return None

    def _add_border(self, outcome: Outcome) -> None:
        assert self.registry is not None and self.base_prior is not None and outcome.border is not None
        self.registry = self.registry.add(outcome.border)
        self.posterior = self.registry.posterior(self.base_prior)
        assert self.session is not None
        self.session.reset(self.posterior)

    # ------------------------------------------------------------- services

    def cancel(self) -> ServiceResult:
        """Abandon the teaching under way; the map stays as it was."""
        session = self.session
        if session is None:
            return ServiceResult(False, "not ready: waiting for " + ", ".join(self.waiting_for()))
        if session.state not in ACTIVE:
            return ServiceResult(False, f"no teaching to cancel (state {session.state.value})")
        t = self._last_t if self._last_t is not None else 0.0
        session.inject(Event(EventKind.CANCEL, t, "service ~cancel"))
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

    def undo(self) -> ServiceResult:
        """Remove the most recently taught border and rebuild the posterior."""
        if self.session is None or self.registry is None or self.base_prior is None:
            return ServiceResult(False, "not ready: waiting for " + ", ".join(self.waiting_for()))
        if self.session.state in ACTIVE:
            return ServiceResult(False, f"a teaching is under way (state {self.session.state.value}): cancel it first")
        try:
            last = self.registry.borders[-1].id if self.registry.borders else ""
            self.registry = self.registry.undo()
        except RegistryError as exc:
            return ServiceResult(False, str(exc))
        self.posterior = self.registry.posterior(self.base_prior)
        self.session.reset(self.posterior)
        self._handled = None
        n = len(self.registry.borders)
        msg = f"removed border {last}; {n} border{'s' if n != 1 else ''} left"
        if self.params.auto_save:
            try:
                self.save()
                msg += "; saved"
            except VirtualBordersError as exc:
                msg += f"; not saved: {exc}"
        return ServiceResult(True, msg, None, True, True, False)

    def remove(self, border_id: str) -> ServiceResult:
        """Remove the border ``border_id`` (the node's ``~remove`` topic) and rebuild the
        posterior; refused while a teaching is under way, as ``undo`` is."""
        if self.session is None or self.registry is None or self.base_prior is None:
            return ServiceResult(False, "not ready: waiting for " + ", ".join(self.waiting_for()))
        if self.session.state in ACTIVE:
            return ServiceResult(False, f"a teaching is under way (state {self.session.state.value}): cancel it first")
        try:
            self.registry = self.registry.remove(border_id)
        except RegistryError as exc:
            return ServiceResult(False, str(exc))
        self.posterior = self.registry.posterior(self.base_prior)
        self.session.reset(self.posterior)
        self._handled = None
        n = len(self.registry.borders)
        msg = f"removed border {border_id}; {n} border{'s' if n != 1 else ''} left"
        if self.params.auto_save:
            try:
                self.save()
                msg += "; saved"
            except VirtualBordersError as exc:
                msg += f"; not saved: {exc}"
        return ServiceResult(True, msg, None, True, True, False)

    def save(self) -> tuple[Path, ...]:
        """Write the posterior, its registry, the Nav2 keepout mask with its filter parameters and
        (when the prior came from the map topic) the prior beside ``~output_yaml``. Returns the
        files written."""
        from ..io.mapfile import save_map
        from ..io.nav2 import export_keepout_mask, write_keepout_filter_params
        from ..io.registry import save_registry

        out = self.params.output_yaml
        if out is None:
            raise ConfigError("~save: expected the parameter ~output_yaml to be set")
        if self.registry is None or self.base_prior is None or self.posterior is None:
            raise TeachingError("~save: nothing to save yet (no prior map)")
        written: list[Path] = []
        prior_path = self._registry_prior_path()
        if self._prior_path is None:
            # The prior came over the topic: keep a copy, so the registry can always be rebuilt.
            written.append(save_map(self.base_prior, prior_path))
        registry = dataclasses.replace(self.registry, prior=prior_path)
        written.append(save_map(self.posterior, out))
        written.append(save_registry(registry, registry_path_for(out)))
        mask_path = out.with_name(out.stem + "_keepout.yaml")
        written.append(export_keepout_mask(self.base_prior, registry.borders, mask_path))
        params_path = out.with_name(out.stem + "_keepout_params.yaml")
        written.append(write_keepout_filter_params(params_path, mask_path, frame_id=self.params.map_frame))
        return tuple(written)

    def _registry_prior_path(self) -> Path:
        if self._prior_path is not None:
            return self._prior_path
        out = self.params.output_yaml or Path("virtual_borders.yaml")
        return out.with_name(out.stem + "_prior.yaml")

    # ------------------------------------------------------------- what to publish

    def keepout(self) -> OccupancyGrid | None:
        """The Nav2 keepout mask of the taught borders (100 kept off, 0 elsewhere)."""
        if self.base_prior is None or self.registry is None:
            return None
        return keepout_mask(self.base_prior, virtual_mask(self.base_prior, self.registry.borders))

    def marker_specs(self) -> list[MarkerSpec]:
        """RViz markers: stored borders, the path being recorded and the keep-off point."""
        borders = self.registry.borders if self.registry is not None else ()
        session = self.session
        recording = None
        seed = None
        if session is not None and session.state in (TeachingState.RECORD, TeachingState.KEEP_OFF):
            recording = session.recorded_path
        if session is not None and session.state is TeachingState.KEEP_OFF:
            obs = session.keep_off_observation
            if obs is not None:
                seed = obs.robot.transform_points(np.asarray(obs.target_robot).reshape(1, 2))[0]
        return border_marker_specs(borders, recording, seed)

    def state_text(self) -> str:
        """The state topic's text: a TeachingState value, or ``waiting`` before the node is ready."""
        if self.session is None:
            return "waiting"
        return self.session.state.value
