"""What differs between ROS 1 and ROS 2 messages, around the shared ``app.rosmsg`` functions.

ROS 2's generated Python classes keep ``uint8[]``/``int8[]`` fields as ``array.array`` and check
every element of a list or ``bytes`` they are given (about a second for a million cells), but
take an ``array.array`` of the right type code as it is; ``sensor_msgs/CameraInfo`` names its
matrices in lower case (``k``, ``d``, ``r``, ``p``); stamps are ``builtin_interfaces/Time``. The
``app.rosmsg`` functions fill the header and metadata here through a plain stand-in for the
message, so their rules have one home; the bulk data is then set as an array.
"""

from __future__ import annotations

import array
from types import SimpleNamespace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..app.rosmsg import Encoding, fill_camera_info, fill_grid_msg, fill_image_msg
from ..core.camera import CameraIntrinsics
from ..core.grid import OccupancyGrid

NS_PER_S = 1_000_000_000


def seconds(stamp: Any) -> float:
    """A builtin_interfaces/Time as seconds."""
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def is_zero(stamp: Any) -> bool:
    return int(stamp.sec) == 0 and int(stamp.nanosec) == 0


def time_msg(t: float) -> Any:
    """Seconds as a builtin_interfaces/Time (rounded to the nanosecond)."""
    from builtin_interfaces.msg import Time

    ns = round(t * NS_PER_S)
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def fill_grid_msg2(msg: Any, grid: OccupancyGrid, frame_id: str, stamp: Any) -> Any:
    """``app.rosmsg.fill_grid_msg`` for a ROS 2 nav_msgs/OccupancyGrid; returns the message."""
    # The stand-in shares the message's header and info; its list of cells is dropped (a few ms
    # on a large map, against a second for the message's own element checks).
    fill_grid_msg(SimpleNamespace(header=msg.header, info=msg.info), grid, frame_id, stamp)
    msg.data = array.array("b", np.ascontiguousarray(grid.data, dtype=np.int8).tobytes())
    return msg


def fill_image_msg2(msg: Any, image: NDArray[np.uint8], encoding: Encoding, frame_id: str, stamp: Any) -> Any:
    """``app.rosmsg.fill_image_msg`` for a ROS 2 sensor_msgs/Image; returns the message."""
    sink = SimpleNamespace(header=msg.header)
    fill_image_msg(sink, image, encoding, frame_id, stamp)
    msg.height, msg.width, msg.encoding = sink.height, sink.width, sink.encoding
    msg.is_bigendian, msg.step = sink.is_bigendian, sink.step
    msg.data = array.array("B", sink.data)
    return msg


def fill_camera_info2(msg: Any, intrinsics: CameraIntrinsics, frame_id: str, stamp: Any) -> Any:
    """``app.rosmsg.fill_camera_info`` for a ROS 2 sensor_msgs/CameraInfo; returns the message."""
    sink = SimpleNamespace(header=msg.header)
    fill_camera_info(sink, intrinsics, frame_id, stamp)
    msg.width, msg.height, msg.distortion_model = sink.width, sink.height, sink.distortion_model
    msg.d, msg.k, msg.r, msg.p = sink.D, sink.K, sink.R, sink.P
    return msg
