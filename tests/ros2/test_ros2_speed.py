"""The ROS 2 node's speed mask over Fast DDS: resumed from a registry with a percent zone and a
keep-off square, it publishes ``~/speed_mask`` (the values of the bundle's speed mask file) and
its filter info, transient local; removing the zone leaves an all-zero mask.

nav2_msgs has no PyPI wheel, so the ROS 2 venv has no CostmapFilterInfo: the info is checked on
``~/speed_filter_params``; ``~/speed_filter_info`` is filled by the same ``fill_filter_info``
that tests/ros/test_ros_convert.py checks.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from ros2_helpers import vborders_argv
from test_ros2_integration import SHORT_S, STARTUP_S, Client, _string, logs, spawn, stop, wait_until

pytestmark = [pytest.mark.slow]


@pytest.fixture
def client(rclpy_context: Any, tmp_path: Path) -> Iterator[Client]:
    (tmp_path / "logs").mkdir()
    c = Client(rclpy_context, tmp_path / "logs")
    try:
        yield c
    finally:
        c.close()


def _latest_string(client: Client, topic: str) -> str:
    from std_msgs.msg import String

    from virtual_borders.ros2.node import latched_qos

    got: list[Any] = []
    sub = client.node.create_subscription(String, topic, got.append, latched_qos())
    try:
        wait_until(f"a message on {topic}", lambda: bool(got), SHORT_S, {}, client.log_dir)
    finally:
        client.node.destroy_subscription(sub)
    return str(got[-1].data)


def test_speed_mask_and_its_filter_info_then_the_zero_mask(
    tmp_path: Path, ros2_env: dict[str, str], client: Client
) -> None:
    from sensor_msgs.msg import CameraInfo

    from virtual_borders.app.rosmsg import grid_from_msg
    from virtual_borders.core.border import Border
    from virtual_borders.core.camera import CameraIntrinsics
    from virtual_borders.core.geometry import Pose2D
    from virtual_borders.core.grid import OccupancyGrid
    from virtual_borders.core.kinds.zone import SpeedLimit, Zone
    from virtual_borders.io.mapfile import load_map, save_map
    from virtual_borders.io.registry import Registry, registry_path_for, save_registry
    from virtual_borders.ros2.messages import fill_camera_info2, time_msg

    log_dir = client.log_dir
    prior = OccupancyGrid.filled(60, 40, 0.05, origin=Pose2D(0.0, 0.0, 0.0))
    prior_yaml = save_map(prior, tmp_path / "prior.yaml")
    out_yaml = tmp_path / "out" / "taught.yaml"
    out_yaml.parent.mkdir()
    square = np.array([[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]])
    zone = Zone(square, SpeedLimit.parse("30%"))
    registry = Registry(prior=prior_yaml).add(Border(square + np.array([1.4, 0.0]), np.array([2.4, 1.0]))).add(zone)
    save_registry(registry, registry_path_for(out_yaml))
    procs = {
        "teach": spawn("teach", [*vborders_argv(), "ros2", "teach", "--ros-args", "-p", f"prior_map_yaml:={prior_yaml}",
                                 "-p", f"output_yaml:={out_yaml}", "-p", "resume:=true"], ros2_env, log_dir),
    }
    info_pub = client.node.create_publisher(CameraInfo, "/camera/camera_info", 5)
    try:
        wait_until("the node", lambda: client.state() == "waiting", STARTUP_S, procs, log_dir)
        mask = grid_from_msg(client.latest_grid("/virtual_borders/speed_mask"))
        cells = zone.cells(prior)
        assert cells.any()
        # 30 % -> 30 (type 1, base 0, multiplier 1); the keep-off square limits nothing.
        assert np.array_equal(mask.data, np.where(cells, 30, 0).astype(np.int8))
        params = yaml.safe_load(_latest_string(client, "/virtual_borders/speed_filter_params"))
        assert params == {"type": 1, "base": 0.0, "multiplier": 1.0, "mask_topic": "/virtual_borders/speed_mask"}
        has_nav2 = importlib.util.find_spec("nav2_msgs") is not None
        assert ("nav2_msgs is not importable" in (log_dir / "teach.log").read_text()) is not has_nav2

        # The bundle's mask file holds the same values.
        intrinsics = CameraIntrinsics()

        def ready() -> bool:
            info_pub.publish(fill_camera_info2(CameraInfo(), intrinsics, "camera", time_msg(0.0)))
            return client.state() == "idle"

        wait_until("the node to be ready", ready, SHORT_S, procs, log_dir)
        saved = client.call("save")
        assert saved.success, saved.message
        assert np.array_equal(load_map(out_yaml.with_name("taught_speed.yaml")).data, mask.data)

        # The zone removed: an all-zero mask (no limit), also for a subscriber that comes later.
        client.remove_pub.publish(_string("b2"))
        wait_until("the removal of b2", lambda: bool(client.removed), SHORT_S, procs, log_dir)
        assert client.removed[-1].startswith("ok: removed border b2"), client.removed
        zero = grid_from_msg(client.latest_grid("/virtual_borders/speed_mask"))
        assert zero.shape == prior.shape and not zero.data.any(), logs(log_dir)
    finally:
        client.node.destroy_publisher(info_pub)
        for proc in procs.values():
            stop(proc)
