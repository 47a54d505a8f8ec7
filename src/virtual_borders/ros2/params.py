"""The parameters of ``vborders ros2 teach``: the ROS 1 node's (one home: ``app.params``) declared
with ROS 2 descriptors, plus what only the ROS 2 node has.

Every parameter is declared with its type, description and (for numbers) a range; rclpy refuses
a value of the wrong type or out of range when it is declared, and ``app.params.teach_params``
then checks what ranges cannot say (frames, files, enumerations). Both kinds of refusal become
one ``ConfigError`` line naming the parameter. Parameters are read once at start (read-only
descriptors): the teaching session is built from them.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from typing import Any

from ..app.params import ParamSpec, TeachParams, teach_param_specs, teach_params
from ..errors import ConfigError

NODE_NAME = "virtual_borders"

# The ROS 1 node reads the camera mount from tf when camera_frame is set; without tf2 the
# ROS 2 node takes it from the camera_* parameters only. The live web page (web_port) is served
# by the ROS 1 node only: declared here it would be accepted and do nothing.
_NOT_IN_ROS2 = frozenset({"camera_frame", "web_port"})

# Ranges of the numeric parameters (inclusive): wide enough for any robot this teaching suits,
# narrow enough to catch a unit mistake (degrees for radians, mm for m).
RANGES: dict[str, tuple[float, float]] = {
    "camera_x": (-5.0, 5.0),
    "camera_y": (-5.0, 5.0),
    "camera_z": (0.0, 5.0),
    "camera_pitch": (-math.pi, math.pi),
    "camera_yaw": (-math.pi, math.pi),
    "camera_roll": (-math.pi, math.pi),
    "stale_timeout": (0.01, 10.0),
    "rate": (1.0, 1000.0),
    "green_id": (0, 999),
    "blue_id": (0, 999),
    "red_id": (0, 999),
    "marker_length": (0.001, 2.0),
    "cube_size": (0.01, 2.0),
    "debounce_frames": (1, 100),
    "done_after_still": (0.1, 600.0),
    "target_lost_timeout": (0.1, 600.0),
    "stop_distance": (0.0, 5.0),
    "keep_off_range": (0.0, 5.0),
    "obstacle_margin": (0.0, 1.0),
    "detour_search": (0.0, 20.0),
    "max_linear_speed": (0.01, 5.0),
    "max_angular_speed": (0.01, 10.0),
}


# What the ROS 2 node does differently with a shared parameter (no tf: amcl_pose and odom).
_DOCS = {
    "map_frame": "global frame of the map, the posterior and amcl_pose",
    "base_frame": "robot frame (the header of a TwistStamped cmd_vel)",
    "stale_timeout": "camera images or odom not received for this long (wall time) stop the robot "
                     "(zero Twist); also the largest age of odom at a camera frame's stamp",
}


def ros2_param_specs() -> tuple[ParamSpec, ...]:
    """Every parameter of the ROS 2 teaching node (besides rclpy's own ``use_sim_time``)."""
    shared = tuple(
        dataclasses.replace(s, doc=_DOCS.get(s.name, s.doc).replace("~save", "~/save"))
        for s in teach_param_specs()
        if s.name not in _NOT_IN_ROS2
    )
    return (
        *shared,
        ParamSpec("cmd_vel_stamped", False, bool, "publish cmd_vel as geometry_msgs/TwistStamped "
                  "(frame base_frame) instead of Twist"),
    )


@dataclass(frozen=True)
class Ros2Params:
    """The validated parameters: the shared ones and the ROS 2 node's own."""

    teach: TeachParams
    cmd_vel_stamped: bool


def _descriptor(spec: ParamSpec) -> Any:
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType

    types = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
             float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING}
    doc = spec.doc + (f" [{spec.unit}]" if spec.unit else "")
    d = ParameterDescriptor(name=spec.name, type=types[spec.kind], description=doc, read_only=True)
    if spec.name in RANGES:
        lo, hi = RANGES[spec.name]
        if spec.kind is int:
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
    return d


_TYPE_WORDS = {bool: "true or false", int: "an integer", float: "a number with a decimal point (e.g. 1.0)",
               str: "a string"}


def _refusal(spec: ParamSpec, exc: Exception, node: Any) -> ConfigError:
    """One line for rclpy's refusal of a parameter value."""
    from rclpy.exceptions import InvalidParameterTypeException

    given = _override(node, spec.name)
    if isinstance(exc, InvalidParameterTypeException):
        return ConfigError(f"parameter {spec.name}: expected {_TYPE_WORDS[spec.kind]}, got {given!r}")
    if spec.name in RANGES:
        lo, hi = RANGES[spec.name]
        return ConfigError(f"parameter {spec.name}: expected a value in [{lo:g}, {hi:g}], got {given!r}")
    return ConfigError(f"parameter {spec.name}: {str(exc).splitlines()[0]}")


def _override(node: Any, name: str) -> Any:
    # What the user gave (for the message): rclpy keeps the command line's values by name.
    overrides = getattr(node, "_parameter_overrides", {})
    p = overrides.get(name)
    return getattr(p, "value", p)


def _ros1_names(message: str) -> str:
    # app.params' messages name ROS 1 private parameters (~name); ROS 2 has no such prefix.
    return re.sub(r"~(?=[A-Za-z_*])", "", message)


def declare_and_read(node: Any) -> Ros2Params:
    """Declare every parameter on ``node`` and validate them all; ConfigError (one line) for
    the first bad one."""
    from rclpy.exceptions import ParameterException

    values: dict[str, Any] = {}
    for spec in ros2_param_specs():
        try:
            node.declare_parameter(spec.name, spec.default, _descriptor(spec))
        except ParameterException as exc:
            raise _refusal(spec, exc, node) from None
        values[spec.name] = node.get_parameter(spec.name).value
    values["camera_frame"] = ""
    try:
        teach = teach_params(lambda name, default: values.get(name, default))
    except ConfigError as exc:
        raise ConfigError(_ros1_names(str(exc))) from None
    return Ros2Params(teach=teach, cmd_vel_stamped=bool(values["cmd_vel_stamped"]))


def param_table_markdown() -> str:
    """The ROS 2 parameter table of the README, made from ``ros2_param_specs`` and ``RANGES``."""
    rows = ["| parameter | type | default | range | meaning |", "|---|---|---|---|---|"]
    for s in ros2_param_specs():
        if isinstance(s.default, bool):
            default = str(s.default).lower()
        elif isinstance(s.default, float):
            default = f"{s.default:.4g}"
        else:
            default = str(s.default) if s.default != "" else '""'
        lo_hi = RANGES.get(s.name)
        rng = f"[{lo_hi[0]:g}, {lo_hi[1]:g}]" if lo_hi else ""
        unit = f" ({s.unit})" if s.unit else ""
        rows.append(f"| `{s.name}` | {s.kind.__name__} | `{default}` | {rng} | {s.doc}{unit} |")
    return "\n".join(rows)
