"""Parameters of the ROS 2 node, declared on a real rclpy node: descriptors, ranges, one-line errors."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from virtual_borders.errors import ConfigError
from virtual_borders.ros2.params import RANGES, declare_and_read, param_table_markdown, ros2_param_specs


def make_node(ctx: Any, *params: str) -> Any:
    from rclpy.node import Node

    args = ["--ros-args"] + [a for p in params for a in ("-p", p)]
    return Node("virtual_borders", context=ctx, cli_args=args if params else None)


def test_defaults_are_valid_and_declared_with_descriptors(rclpy_context: Any) -> None:
    from rcl_interfaces.msg import ParameterType

    node = make_node(rclpy_context)
    try:
        params = declare_and_read(node)
        assert params.cmd_vel_stamped is False
        assert params.teach.prior_map_yaml is None
        d = node.describe_parameter("stale_timeout")
        assert d.type == ParameterType.PARAMETER_DOUBLE and d.read_only and d.description
        assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == RANGES["stale_timeout"]
        assert node.describe_parameter("green_id").integer_range[0].to_value == RANGES["green_id"][1]
        assert not node.has_parameter("camera_frame")  # no tf: the mount comes from camera_*
        assert not node.has_parameter("web_port")  # the ROS 2 node serves no web page
        assert params.teach.web_port == 0
    finally:
        node.destroy_node()


def test_values_are_read(rclpy_context: Any, tmp_path: Path) -> None:
    node = make_node(rclpy_context, "cmd_vel_stamped:=true", "camera_z:=0.31", "stale_timeout:=0.3",
                     f"output_yaml:={tmp_path / 'out.yaml'}", "keep_off_method:=paper",
                     "keep_off_range:=0.0", "obstacle_margin:=0.1")
    try:
        params = declare_and_read(node)
        assert params.cmd_vel_stamped is True
        assert params.teach.mount.z == pytest.approx(0.31)
        assert params.teach.stale_timeout == pytest.approx(0.3)
        assert params.teach.output_yaml == tmp_path / "out.yaml"
        assert params.teach.teaching.keep_off_method.value == "paper"
        assert params.teach.teaching.controller.keep_off_range_m == 0.0  # backing off in Keep Off: off
        assert params.teach.teaching.controller.obstacle_margin_m == pytest.approx(0.1)
    finally:
        node.destroy_node()


@pytest.mark.parametrize(
    ("given", "message"),
    [
        ("rate:=20", "parameter rate: expected a number with a decimal point (e.g. 1.0), got 20"),
        ("stale_timeout:=-1.0", "parameter stale_timeout: expected a value in [0.01, 10], got -1.0"),
        ("green_id:=1000", "parameter green_id: expected a value in [0, 999], got 1000"),
        ("auto_save:=maybe", "parameter auto_save: expected true or false, got 'maybe'"),
        ("keep_off_method:=sideways", "parameter keep_off_method: expected one of"),
        ("map_frame:=/map", "parameter map_frame: expected a frame id without a leading '/'"),
        ("resume:=true", "parameters auto_save and resume: expected output_yaml to be set"),
        ("output_yaml:=out.txt", "parameter output_yaml: expected a .yaml path"),
    ],
)
def test_bad_values_are_one_line_errors(rclpy_context: Any, given: str, message: str) -> None:
    node = make_node(rclpy_context, given)
    try:
        with pytest.raises(ConfigError) as err:
            declare_and_read(node)
        text = str(err.value)
        assert text.startswith(message), text
        assert "\n" not in text and "~" not in text
    finally:
        node.destroy_node()


def test_every_parameter_is_in_the_table() -> None:
    table = param_table_markdown()
    for spec in ros2_param_specs():
        assert f"| `{spec.name}` |" in table
    assert all(name in {s.name for s in ros2_param_specs()} for name in RANGES)
