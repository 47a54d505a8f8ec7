"""The ROS 1 node's speed mask on a real rosmaster: resumed from a registry with two overlapping
m/s zones and a keep-off square, it publishes ``~speed_mask`` (the values of the bundle's speed
mask file) and sets ``~speed_filter_info``; removing the zones leaves an all-zero mask.

The master is shared (``conftest.py``); the node is ``vborders ros teach``, this test one more node.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from ros_harness import SHORT_S, STARTUP_S, spawn, stop, wait_until
from test_ros_hardening import VBORDERS, Topics, _camera_info, log_of, master
from test_ros_integration import call

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def test_speed_mask_and_its_filter_info_then_the_zero_mask(ros_env: dict[str, str], tmp_path: Path) -> None:
    import rospy
    from nav_msgs.msg import OccupancyGrid as GridMsg
    from sensor_msgs.msg import CameraInfo
    from std_msgs.msg import String

    from virtual_borders.core.border import Border
    from virtual_borders.core.geometry import Pose2D
    from virtual_borders.core.grid import OccupancyGrid
    from virtual_borders.core.kinds.zone import SpeedLimit, Zone
    from virtual_borders.io.mapfile import load_map, save_map
    from virtual_borders.io.registry import Registry, registry_path_for, save_registry
    from virtual_borders.ros.convert import grid_from_msg

    prior = OccupancyGrid.filled(60, 40, 0.05, origin=Pose2D(0.0, 0.0, 0.0))
    prior_yaml = save_map(prior, tmp_path / "prior.yaml")
    out_yaml = tmp_path / "out" / "taught.yaml"
    out_yaml.parent.mkdir()
    square = np.array([[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]])
    slow, slower = Zone(square, SpeedLimit.parse("0.5m/s")), Zone(square + 0.4, SpeedLimit.parse("0.2m/s"))
    registry = Registry(prior=prior_yaml).add(Border(square + np.array([1.4, 0.0]), np.array([2.4, 1.0])))
    registry = registry.add(slow).add(slower)
    assert registry.ids() == ["b1", "b2", "b3"]
    save_registry(registry, registry_path_for(out_yaml))

    lock = threading.Lock()
    masks: list[Any] = []

    def on_mask(msg: Any) -> None:
        with lock:
            masks.append(grid_from_msg(msg))

    topics = Topics()
    teach = spawn("teach", [*VBORDERS, "ros", "teach", f"_prior_map_yaml:={prior_yaml}", f"_output_yaml:={out_yaml}",
                            "_resume:=true"], ros_env, tmp_path)
    procs = {"teach": teach}
    info_pub = rospy.Publisher("/camera/camera_info", CameraInfo, queue_size=1, latch=True)
    remove_pub = rospy.Publisher("/virtual_borders/remove", String, queue_size=5)
    mask_sub = rospy.Subscriber("/virtual_borders/speed_mask", GridMsg, on_mask, queue_size=10)
    m = master(ros_env)
    try:
        info_pub.publish(_camera_info())
        wait_until("the node to be ready", lambda: topics.state() == "idle", STARTUP_S, procs)
        wait_until("the speed mask", lambda: bool(masks), SHORT_S, procs)
        mask = masks[-1]
        a, b = slow.cells(prior), slower.cells(prior)
        assert (a & ~b).any() and (a & b).any()
        # 0.5 m/s -> 50 and 0.2 m/s -> 20 in steps of 0.01 m/s; the overlap keeps the lower limit.
        assert np.all(mask.data[a & ~b] == 50) and np.all(mask.data[b] == 20)
        assert np.all(mask.data[~(a | b)] == 0)  # the keep-off square limits nothing
        assert m.getParam("/virtual_borders/speed_filter_info") == {
            "type": 2, "base": 0.0, "multiplier": 0.01, "mask_topic": "/virtual_borders/speed_mask"}
        # The bundle's mask file holds the same values.
        saved = call("/virtual_borders/save")
        assert saved.success, saved.message
        assert np.array_equal(load_map(out_yaml.with_name("taught_speed.yaml")).data, mask.data)

        wait_until("the node to subscribe ~remove", lambda: remove_pub.get_num_connections() > 0, SHORT_S, procs)
        remove_pub.publish(String(data="b3"))
        wait_until("the mask without b3", lambda: len(masks) >= 2, SHORT_S, procs)
        assert np.array_equal(masks[-1].data, np.where(a, 50, 0).astype(np.int8))
        undone = call("/virtual_borders/undo")  # b2, the last zone
        assert undone.success, undone.message
        wait_until("the zero mask", lambda: len(masks) >= 3, SHORT_S, procs)
        assert masks[-1].shape == prior.shape and not masks[-1].data.any(), log_of(teach)
        # A late subscriber gets the zero mask too (latched), not a stale limit.
        late: list[Any] = []
        late_sub = rospy.Subscriber("/virtual_borders/speed_mask", GridMsg, late.append, queue_size=1)
        wait_until("the latched zero mask", lambda: bool(late), SHORT_S, procs)
        late_sub.unregister()
        assert not grid_from_msg(late[-1]).data.any()
        undone = call("/virtual_borders/undo")  # b1, no zone left: no further speed mask
        assert undone.success, undone.message
        wait_until("the outcome of the last undo", lambda: len(topics.outcomes) >= 3, SHORT_S, procs)
        time.sleep(0.5)  # room for a mask that should not come
        assert len(masks) == 3
    finally:
        for pub in (info_pub, remove_pub):
            pub.unregister()
        mask_sub.unregister()
        topics.close()
        stop(teach)
    assert not m.hasParam("/virtual_borders/speed_filter_info")  # removed on exit
