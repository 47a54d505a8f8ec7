"""The ROS 2 message adapters around app.rosmsg, on real ROS 2 message classes."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from virtual_borders.app.rosmsg import Encoding, grid_from_msg, image_from_msg, intrinsics_from_camera_info
from virtual_borders.core.camera import CameraIntrinsics
from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.ros2.messages import fill_camera_info2, fill_grid_msg2, fill_image_msg2, seconds, time_msg


@pytest.fixture(autouse=True)
def _rclpy(ros2_env: dict[str, str]) -> None:
    pass


def test_grid_round_trip() -> None:
    from nav_msgs.msg import OccupancyGrid as GridMsg

    rng = np.random.default_rng(1)
    data = rng.choice(np.array([-1, 0, 100], dtype=np.int8), size=(30, 41))
    grid = OccupancyGrid(data, 0.05, Pose2D(-1.25, 2.0, 0.3))
    msg = fill_grid_msg2(GridMsg(), grid, "map", time_msg(12.5))
    assert msg.header.frame_id == "map" and seconds(msg.header.stamp) == 12.5
    assert (msg.info.width, msg.info.height) == (41, 30)
    back = grid_from_msg(msg)
    assert np.array_equal(back.data, grid.data)
    assert back.resolution == 0.05
    assert back.origin.x == pytest.approx(-1.25) and back.origin.theta == pytest.approx(0.3)


@pytest.mark.parametrize("encoding", [Encoding.MONO8, Encoding.BGR8, Encoding.RGB8])
def test_image_round_trip(encoding: Encoding) -> None:
    from sensor_msgs.msg import Image

    rng = np.random.default_rng(2)
    shape = (6, 9) if encoding is Encoding.MONO8 else (6, 9, 3)
    image = rng.integers(0, 256, size=shape, dtype=np.uint8)
    msg = fill_image_msg2(Image(), image, encoding, "cam", time_msg(1.0))
    assert msg.encoding == encoding.value and msg.step == 9 * encoding.channels
    assert np.array_equal(image_from_msg(msg), image)


def test_camera_info_round_trip() -> None:
    from sensor_msgs.msg import CameraInfo

    intr = CameraIntrinsics(640, 480, 525.0, 520.0, 319.5, 239.5, (0.1, -0.2, 0.001, 0.002, 0.0))
    msg: Any = fill_camera_info2(CameraInfo(), intr, "cam", time_msg(0.0))
    assert msg.k[0] == 525.0 and msg.distortion_model == "plumb_bob"
    assert intrinsics_from_camera_info(msg) == intr


def test_time_msg_rounds_to_the_nanosecond() -> None:
    t = time_msg(3.999_999_999_6)
    assert (t.sec, t.nanosec) == (4, 0)
    assert seconds(time_msg(1.25)) == 1.25
