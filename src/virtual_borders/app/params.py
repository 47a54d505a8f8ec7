"""The parameters of the teaching nodes (``vborders ros teach``; ``vborders ros2 teach`` declares
the same) and ``TeachCore``, the teaching service configured from them. Shared by both ROS front
ends, so it sits below them; ``ros.teach`` re-exports it.

``node.py`` wraps this in rospy: it converts messages, looks up tf, owns the publishers and calls
into ``TeachCore`` under one lock. All teaching logic (session, registry, undo, save) is in
``app/service.py``; this module only maps ROS parameters onto it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..core.camera import CameraMount
from ..errors import ConfigError
from ..io.registry import Registry, same_file
from ..teaching.config import BorderSource, KeepOffMethod, TeachingConfig
from .rosmsg import MarkerSpec, border_marker_specs
from .service import (
    ACTIVE,
    FrameResult,
    InterfaceFactory,
    ServiceConfig,
    ServiceResult,
    TeachingService,
    marker_interface_factory,
)

__all__ = [
    "ACTIVE",
    "NODE_NAME",
    "FrameResult",
    "ParamSpec",
    "ServiceResult",
    "TeachCore",
    "TeachParams",
    "param_table_markdown",
    "teach_param_specs",
    "teach_params",
]

NODE_NAME = "virtual_borders"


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
    nonnegative: bool = False  # numbers must be >= 0 (0 switches a behaviour off, say)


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
          "<stem>_keepout_params.yaml, and while a speed zone exists the speed mask <stem>_speed.yaml "
          "and <stem>_speed_params.yaml"),
        P("auto_save", False, bool, "save to output_yaml after every taught border"),
        P("web_port", 0, int, "serve the live web page on 127.0.0.1 at this port (0: off); the URL "
          "with its token is logged"),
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
        P("border_source", teach.border_source.value, str, "the border from fused (trail and "
          "path combined, the default), robot_path (the paper) or marker_trail"),
        P("done_after_still", teach.done_after_still_s, float, "teaching ends when the robot has "
          "not moved this long in Keep Off", positive=True, unit="s"),
        P("target_lost_timeout", teach.target_lost_timeout_s, float, "keep heading for a lost "
          "marker this long", positive=True, unit="s"),
        P("stop_distance", ctrl.stop_distance_m, float, "no forward motion closer than this to the "
          "marker", unit="m", nonnegative=True),
        P("max_linear_speed", ctrl.v_max, float, "follow speed limit", positive=True, unit="m/s"),
        P("max_angular_speed", ctrl.omega_max, float, "turn rate limit", positive=True, unit="rad/s"),
        P("robot_radius", ctrl.robot_radius_m, float, "robot disc radius: following never drives it "
          "into a mapped obstacle", positive=True, unit="m"),
        P("obstacle_margin", ctrl.obstacle_margin_m, float, "clearance kept between the robot disc "
          "and mapped obstacles, in the estimated pose: raise it when localization is worse than a "
          "few centimetres", unit="m", nonnegative=True),
        P("keep_off_range", ctrl.keep_off_range_m, float, "in Keep Off the robot backs away slowly from a "
          "marker put down nearer than this, so that its camera sees the side shown (0: off)",
          unit="m", nonnegative=True),
        P("detour_search", teach.detour_search_m, float, "where a mapped obstacle leaves the robot no "
          "straight way to the marker while recording, it follows the marker's own trail round it, "
          "looking back this far along the trail (0: off, the robot waits)", unit="m", nonnegative=True),
        P("side_margin", teach.side_margin_m, float, "a keep-off point closer than this to the border "
          "fails the teaching (the side would be uncertain)", positive=True, unit="m"),
        P("max_pose_speed", teach.max_speed_m_s, float, "a pose that moves faster than this is a "
          "localization jump: recording pauses, and the teaching fails unless it comes back",
          positive=True, unit="m/s"),
        P("max_pose_turn_rate", teach.max_turn_rate_rad_s, float, "the same for turning",
          positive=True, unit="rad/s"),
        P("back_off", teach.back_off, bool, "after a teaching, back off the new border to its free side "
          "before it is merged"),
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
    web_port: int = 0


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
        if spec.nonnegative and value < 0:
            raise ConfigError(f"{where}: expected a number >= 0, got {value}")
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
            robot_radius_m=v["robot_radius"],
            obstacle_margin_m=v["obstacle_margin"],
            keep_off_range_m=v["keep_off_range"],
        )
        teaching = dataclasses.replace(
            defaults,
            keep_off_method=_enum(KeepOffMethod, "keep_off_method", v["keep_off_method"]),
            border_source=_enum(BorderSource, "border_source", v["border_source"]),
            done_after_still_s=v["done_after_still"],
            target_lost_timeout_s=v["target_lost_timeout"],
            controller=controller,
            side_margin_m=v["side_margin"],
            detour_search_m=v["detour_search"],
            max_speed_m_s=v["max_pose_speed"],
            max_turn_rate_rad_s=v["max_pose_turn_rate"],
            back_off=v["back_off"],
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
    if not 0 <= v["web_port"] <= 65535:
        raise ConfigError(f"parameter ~web_port: expected 0 (off) or a port in 1..65535, got {v['web_port']}")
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
        web_port=v["web_port"],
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
# The node's logic lives in the teaching service; this adds only what is ROS-specific.


class TeachCore(TeachingService):
    """The teaching service configured from the node's parameters, plus the RViz markers."""

    def __init__(self, params: TeachParams, interface_factory: InterfaceFactory | None = None) -> None:
        self.params = params
        config = ServiceConfig(
            teaching=params.teaching,
            mount=None if params.camera_frame else params.mount,
            output=params.output_yaml,
            auto_save=params.auto_save,
            resume=params.resume,
            frame_id=params.map_frame,
            output_arg="parameter ~output_yaml",
        )
        super().__init__(config, interface_factory or marker_interface_factory(params.marker))

    @property
    def registry(self) -> Registry | None:
        return self.workspace.registry if self.workspace is not None else None

    def waiting_for(self, mount_source: str = "") -> list[str]:
        return super().waiting_for(f"tf {self.params.base_frame} -> {self.params.camera_frame}")

    def marker_specs(self) -> list[MarkerSpec]:
        """RViz markers: stored borders, the path being recorded and the keep-off point."""
        return border_marker_specs(self.borders, self.recording(), self.keep_off_point())
