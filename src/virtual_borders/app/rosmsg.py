"""Conversions between ROS messages and the project's values, in pure Python (shared by the ROS 1
and ROS 2 nodes, so it sits below both front ends; ``ros.convert`` re-exports it).

Nothing here imports rospy or a message package: the readers take any object with the message's
attributes (a real message or a ``types.SimpleNamespace`` in a test) and the writers fill the
attributes of a message the caller constructed. So every conversion is testable without ROS.

Frames follow REP 103/105: ``map`` -> ``odom`` -> ``base_link``; images are in the camera's
optical frame (z forward, x right, y down).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.camera import CameraIntrinsics, CameraMount
from ..core.geometry import FloatArray, Pose2D, wrap_angle
from ..core.grid import OccupancyGrid
from ..core.kinds.zone import speed_zones
from ..errors import VirtualBordersError
from ..io.nav2 import KEEPOUT_FILTER_TYPE
from ..io.speedmask import SpeedEncoding, speed_mask

# Distortion models whose coefficients OpenCV's functions take as they are.

__all__ = [
    "KEEPOUT_FILTER_TYPE",
    "KEEP_OFF_INSIDE_RGBA",
    "KEEP_OFF_OUTSIDE_RGBA",
    "RECORDING_RGBA",
    "SEED_RGBA",
    "Encoding",
    "FilterInfo",
    "MarkerShape",
    "MarkerSpec",
    "MessageError",
    "SpeedMaskOutput",
    "border_marker_specs",
    "fill_camera_info",
    "fill_filter_info",
    "fill_grid_msg",
    "fill_image_msg",
    "fill_marker_array",
    "fill_pose",
    "fill_transform",
    "fill_transform_matrix",
    "fill_twist",
    "grid_from_msg",
    "image_from_msg",
    "intrinsics_from_camera_info",
    "keepout_filter_info",
    "matrix_from_quaternion",
    "matrix_from_transform",
    "mount_from_base_camera",
    "parse_encoding",
    "pose2d_from_pose",
    "pose2d_from_transform",
    "quaternion_from_matrix",
    "quaternion_from_yaw",
    "speed_filter_info",
    "velocity_from_twist",
    "yaw_from_quaternion",
]

_OPENCV_DISTORTION_MODELS = frozenset({"", "plumb_bob", "rational_polynomial"})


class MessageError(VirtualBordersError):
    """A ROS message cannot be used: wrong encoding, inconsistent sizes, missing calibration."""


# ---------------------------------------------------------------------------------------------
# Rotations


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Heading (rad) of a rotation given as a quaternion, i.e. the Z of its ZYX Euler angles."""
    n = x * x + y * y + z * z + w * w
    if not (math.isfinite(n) and n > 1e-12):
        raise MessageError(f"quaternion: expected a non-zero finite quaternion, got {(x, y, z, w)}")
    # Both arguments scale with |q|², so the quaternion need not be normalised.
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def quaternion_from_yaw(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``yaw`` rad about z."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def matrix_from_quaternion(x: float, y: float, z: float, w: float) -> FloatArray:
    """3x3 rotation matrix of a (not necessarily normalised) quaternion."""
    q = np.array([x, y, z, w], dtype=np.float64)
    n = float(q @ q)
    if not (math.isfinite(n) and n > 1e-12):
        raise MessageError(f"quaternion: expected a non-zero finite quaternion, got {(x, y, z, w)}")
    x, y, z, w = q / math.sqrt(n)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion_from_matrix(r: FloatArray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a 3x3 rotation matrix (Shepperd's method, stable for every rotation)."""
    m = np.asarray(r, dtype=np.float64)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = (
            (m[2, 1] - m[1, 2]) / s,
            (m[0, 2] - m[2, 0]) / s,
            (m[1, 0] - m[0, 1]) / s,
            0.25 * s,
        )
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = (0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s)
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = ((m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = ((m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s)
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


# ---------------------------------------------------------------------------------------------
# Poses and transforms


def pose2d_from_transform(transform: Any) -> Pose2D:
    """The planar part of a geometry_msgs/Transform (``translation``, ``rotation``): x, y and yaw.

    Height, roll and pitch are dropped: on a ground robot map -> base_link is planar."""
    t, q = transform.translation, transform.rotation
    pose = Pose2D(float(t.x), float(t.y), wrap_angle(yaw_from_quaternion(q.x, q.y, q.z, q.w)))
    if not all(math.isfinite(v) for v in pose.as_tuple()):
        raise MessageError(f"transform: expected finite numbers, got {pose}")
    return pose


def pose2d_from_pose(pose: Any) -> Pose2D:
    """The planar part of a geometry_msgs/Pose (``position``, ``orientation``)."""
    p, q = pose.position, pose.orientation
    return Pose2D(float(p.x), float(p.y), wrap_angle(yaw_from_quaternion(q.x, q.y, q.z, q.w)))


def fill_transform(transform: Any, pose: Pose2D, z: float = 0.0) -> Any:
    """Write a planar pose into a geometry_msgs/Transform; returns it."""
    transform.translation.x, transform.translation.y, transform.translation.z = pose.x, pose.y, z
    q = quaternion_from_yaw(pose.theta)
    transform.rotation.x, transform.rotation.y, transform.rotation.z, transform.rotation.w = q
    return transform


def fill_pose(msg_pose: Any, pose: Pose2D, z: float = 0.0) -> Any:
    """Write a planar pose into a geometry_msgs/Pose; returns it."""
    msg_pose.position.x, msg_pose.position.y, msg_pose.position.z = pose.x, pose.y, z
    q = quaternion_from_yaw(pose.theta)
    o = msg_pose.orientation
    o.x, o.y, o.z, o.w = q
    return msg_pose


def matrix_from_transform(transform: Any) -> FloatArray:
    """4x4 homogeneous matrix of a geometry_msgs/Transform."""
    t, q = transform.translation, transform.rotation
    out = np.eye(4)
    out[:3, :3] = matrix_from_quaternion(q.x, q.y, q.z, q.w)
    out[:3, 3] = (float(t.x), float(t.y), float(t.z))
    return out


def fill_transform_matrix(transform: Any, matrix: FloatArray) -> Any:
    """Write a 4x4 homogeneous matrix into a geometry_msgs/Transform; returns it."""
    m = np.asarray(matrix, dtype=np.float64)
    transform.translation.x, transform.translation.y, transform.translation.z = (float(v) for v in m[:3, 3])
    r = transform.rotation
    r.x, r.y, r.z, r.w = quaternion_from_matrix(m[:3, :3])
    return transform


def mount_from_base_camera(base_from_camera: FloatArray) -> CameraMount:
    """The CameraMount whose ``base_from_camera()`` is this 4x4 transform from the camera's optical
    frame to base_link (what tf gives for base_link -> camera_optical_frame).

    The mount's angles are the camera body's ZYX Euler angles (yaw, pitch, roll), where the body
    frame looks along base x; positive pitch looks down."""
    m = np.asarray(base_from_camera, dtype=np.float64)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise MessageError(f"camera transform: expected a finite 4x4 matrix, got shape {m.shape}")
    # A mount with all angles zero has base_from_camera = the fixed body-from-optical rotation.
    body_from_optical = CameraMount(0.0, 0.0, 0.0, 0.0, 0.0, 0.0).base_from_camera()[:3, :3]
    body = m[:3, :3] @ body_from_optical.T
    yaw = math.atan2(body[1, 0], body[0, 0])
    pitch = math.atan2(-body[2, 0], math.hypot(body[0, 0], body[1, 0]))
    roll = math.atan2(body[2, 1], body[2, 2])
    x, y, z = (float(v) for v in m[:3, 3])
    return CameraMount(x=x, y=y, z=z, pitch=pitch, yaw=yaw, roll=roll)


# ---------------------------------------------------------------------------------------------
# Occupancy grids


def grid_from_msg(msg: Any) -> OccupancyGrid:
    """A nav_msgs/OccupancyGrid as an OccupancyGrid (row-major data, row 0 = lowest y, as here).

    The origin's yaw is kept; its z, roll and pitch are ignored."""
    info = msg.info
    w, h = int(info.width), int(info.height)
    res = float(info.resolution)
    if w <= 0 or h <= 0:
        raise MessageError(f"occupancy grid: expected width and height > 0, got {w} x {h}")
    if not (math.isfinite(res) and res > 0):
        raise MessageError(f"occupancy grid resolution: expected a number > 0, got {res}")
    raw = msg.data
    if isinstance(raw, (bytes, bytearray, memoryview)):
        data = np.frombuffer(raw, dtype=np.int8)
    else:
        data = np.asarray(raw, dtype=np.int64)
        if data.size and (data.min() < -128 or data.max() > 127):
            raise MessageError("occupancy grid data: expected int8 values, got values out of range")
        data = data.astype(np.int8)
    if data.size != w * h:
        raise MessageError(f"occupancy grid data: expected {w} x {h} = {w * h} cells, got {data.size}")
    outside = np.flatnonzero((data < -1) | (data > 100))
    if outside.size:
        # nav_msgs/OccupancyGrid means -1 (unknown) or 0..100 (probability); anything else would
        # pass into the posterior and the keepout mask as a cost nobody chose.
        i = int(outside[0])
        raise MessageError(
            f"occupancy grid data: expected values -1..100, got {outside.size} cell(s) outside, "
            f"first {int(data[i])} at row {i // w} column {i % w}"
        )
    origin = pose2d_from_pose(info.origin)
    try:
        return OccupancyGrid(data.reshape(h, w).copy(), _float32_decimal(res), origin)
    except ValueError as exc:
        raise MessageError(f"occupancy grid: {exc}") from None


def _float32_decimal(value: float) -> float:
    """The shortest decimal that a float32 field's value stands for: a map saved at 0.05 m arrives
    as 0.0500000007 and must compare equal to a map loaded from its YAML."""
    return float(str(np.float32(value)))


def fill_grid_msg(msg: Any, grid: OccupancyGrid, frame_id: str, stamp: Any) -> Any:
    """Write a grid into a nav_msgs/OccupancyGrid (header, info, data); returns the message.

    ``stamp`` is whatever the message's time fields take (a rospy.Time); it is used for both
    ``header.stamp`` and ``info.map_load_time``."""
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    info = msg.info
    info.map_load_time = stamp
    info.resolution = float(grid.resolution)
    info.width = grid.width
    info.height = grid.height
    fill_pose(info.origin, grid.origin)
    # genpy packs int8[] from a sequence of ints with struct; a list is its fastest input.
    msg.data = grid.data.ravel().tolist()
    return msg


# ---------------------------------------------------------------------------------------------
# Nav2 costmap filters: the speed mask and the filter info



@dataclass(frozen=True)
class FilterInfo:
    """What a nav2_msgs/CostmapFilterInfo carries, message-free: the filter ``type`` (0 keepout,
    1 speed limit in percent, 2 speed limit in m/s), how a mask value v becomes a limit
    (``base + multiplier * v``) and the resolved topic of the mask it describes."""

    filter_type: int
    base: float
    multiplier: float
    mask_topic: str

    def params(self) -> dict[str, Any]:
        """The same as the parameters of Nav2's ``costmap_filter_info_server`` (its names: ``type``,
        ``base``, ``multiplier``, ``mask_topic``), the layout of the bundle's filter params files."""
        return {"type": self.filter_type, "base": self.base, "multiplier": self.multiplier,
                "mask_topic": self.mask_topic}

    def params_yaml(self) -> str:
        """``params()`` as YAML, one ``key: value`` line each (JSON scalars are valid YAML)."""
        return "".join(f"{key}: {json.dumps(value)}\n" for key, value in self.params().items())


def speed_filter_info(encoding: SpeedEncoding, mask_topic: str) -> FilterInfo:
    """The filter info of a speed mask encoded as ``encoding`` (io/speedmask.py's, the one the
    bundle's ``<stem>_speed_params.yaml`` holds), published on ``mask_topic``."""
    return FilterInfo(encoding.filter_type, encoding.base, encoding.multiplier, mask_topic)


def keepout_filter_info(mask_topic: str) -> FilterInfo:
    """The filter info of the keepout mask published on ``mask_topic``."""
    return FilterInfo(KEEPOUT_FILTER_TYPE, 0.0, 1.0, mask_topic)


def fill_filter_info(msg: Any, info: FilterInfo, frame_id: str, stamp: Any) -> Any:
    """Write ``info`` into a nav2_msgs/CostmapFilterInfo (header, type, filter_mask_topic, base,
    multiplier); returns the message."""
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.type = int(info.filter_type)
    msg.filter_mask_topic = info.mask_topic
    msg.base = float(info.base)
    msg.multiplier = float(info.multiplier)
    return msg


class SpeedMaskOutput:
    """What a node publishes as its speed mask, from the borders and the prior.

    While an enabled speed zone exists: io/speedmask.py's mask (the values the bundle's
    ``<stem>_speed.yaml`` holds) and its encoding. Once the last one is gone (undone, removed,
    disabled): one all-zero mask, i.e. no limit anywhere, so a latched / transient-local
    subscriber (Nav2's SpeedFilter) does not keep a stale limit; then nothing until a zone is back.
    A node that never had a zone publishes nothing. Message-free, shared by both nodes."""

    def __init__(self) -> None:
        self.published = False  # a mask with a limit is the last one out

    def update(self, like: OccupancyGrid, borders: Sequence[Any]) -> tuple[OccupancyGrid, SpeedEncoding | None] | None:
        """The mask to publish now and its encoding (None with the zero mask), or None: nothing
        to publish. Raises BorderError (nothing changes) when the zones cannot share one mask,
        e.g. percent and m/s limits mixed."""
        zones = speed_zones(like, borders)
        if zones:
            mask, encoding = speed_mask(like, zones)
            self.published = True
            return mask, encoding
        if not self.published:
            return None
        self.published = False
        # 0 means "no limit" in every encoding of io/speedmask.py (SpeedEncoding.limit_of(0) is None).
        return like.with_data(np.zeros(like.shape, dtype=np.int8)), None


# ---------------------------------------------------------------------------------------------
# Images


class Encoding(Enum):
    """The sensor_msgs/Image encodings the marker interface reads (8 bits per channel)."""

    MONO8 = "mono8"
    BGR8 = "bgr8"
    RGB8 = "rgb8"

    @property
    def channels(self) -> int:
        return 1 if self is Encoding.MONO8 else 3


def parse_encoding(name: str) -> Encoding:
    """The Encoding of an image message's ``encoding`` field; MessageError for anything else."""
    try:
        return Encoding(str(name).strip().lower())
    except ValueError:
        known = ", ".join(e.value for e in Encoding)
        raise MessageError(f"image encoding: expected one of {known}, got {name!r}") from None


def image_from_msg(msg: Any) -> NDArray[np.uint8]:
    """The pixels of a sensor_msgs/Image: uint8 (H, W) for mono8, (H, W, 3) BGR for bgr8 and rgb8.

    Row padding (``step`` > width x channels) is honoured; rgb8 is reordered to BGR, the order
    OpenCV and the marker interface expect. The result never aliases the message buffer."""
    enc = parse_encoding(msg.encoding)
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    ch = enc.channels
    if h <= 0 or w <= 0:
        raise MessageError(f"image: expected width and height > 0, got {w} x {h}")
    row = w * ch
    if step < row:
        raise MessageError(f"image step: expected >= width x channels = {row} bytes, got {step}")
    raw = msg.data
    buf = raw if isinstance(raw, (bytes, bytearray, memoryview)) else bytes(bytearray(raw))
    if len(buf) < step * (h - 1) + row:
        raise MessageError(f"image data: expected {step} x {h} = {step * h} bytes, got {len(buf)}")
    flat = np.frombuffer(buf, dtype=np.uint8, count=min(len(buf), step * h))
    if flat.size < step * h:
        # The last row may be unpadded; pad it so every row can be viewed with the same stride.
        flat = np.concatenate([flat, np.zeros(step * h - flat.size, dtype=np.uint8)])
    rows = flat.reshape(h, step)[:, :row]
    img = rows.reshape(h, w) if ch == 1 else rows.reshape(h, w, 3)
    if enc is Encoding.RGB8:
        img = img[:, :, ::-1]
    return np.ascontiguousarray(img)


def fill_image_msg(msg: Any, image: NDArray[np.uint8], encoding: Encoding, frame_id: str, stamp: Any) -> Any:
    """Write an image into a sensor_msgs/Image: (H, W) for mono8, (H, W, 3) BGR for bgr8, RGB for
    rgb8 (given BGR, reordered here). Rows are packed (step = width x channels)."""
    img = np.asarray(image)
    if img.dtype != np.uint8:
        raise MessageError(f"image: expected uint8 pixels, got {img.dtype}")
    want = 2 if encoding is Encoding.MONO8 else 3
    if img.ndim != want or (want == 3 and img.shape[2] != 3):
        raise MessageError(f"image for {encoding.value}: expected {want} dimensions, got shape {img.shape}")
    if encoding is Encoding.RGB8:
        img = img[:, :, ::-1]
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.height, msg.width = int(img.shape[0]), int(img.shape[1])
    msg.encoding = encoding.value
    msg.is_bigendian = 0
    msg.step = int(img.shape[1]) * encoding.channels
    msg.data = np.ascontiguousarray(img).tobytes()
    return msg


# ---------------------------------------------------------------------------------------------
# Camera calibration


def intrinsics_from_camera_info(msg: Any) -> CameraIntrinsics:
    """CameraIntrinsics of a sensor_msgs/CameraInfo (ROS 1 field names ``K``, ``D``).

    Accepted distortion models are those OpenCV takes as they are (plumb_bob,
    rational_polynomial); an all-zero K is an uncalibrated camera and is refused."""
    k = [float(v) for v in _field(msg, "K", "k")]
    d = tuple(float(v) for v in _field(msg, "D", "d"))
    w, h = int(msg.width), int(msg.height)
    model = str(getattr(msg, "distortion_model", "") or "")
    if len(k) != 9:
        raise MessageError(f"camera_info K: expected 9 numbers, got {len(k)}")
    if w <= 0 or h <= 0:
        raise MessageError(f"camera_info: expected width and height > 0, got {w} x {h}")
    fx, fy, cx, cy = k[0], k[4], k[2], k[5]
    if not (all(math.isfinite(v) for v in (*k, *d)) and fx > 0 and fy > 0):
        raise MessageError(f"camera_info K: expected a calibrated camera (fx, fy > 0), got fx={fx}, fy={fy}")
    if d and model not in _OPENCV_DISTORTION_MODELS:
        known = ", ".join(sorted(m for m in _OPENCV_DISTORTION_MODELS if m))
        raise MessageError(f"camera_info distortion_model: expected one of {known}, got {model!r}")
    return CameraIntrinsics(w, h, fx, fy, cx, cy, d if d else (0.0, 0.0, 0.0, 0.0, 0.0))


def fill_camera_info(msg: Any, intrinsics: CameraIntrinsics, frame_id: str, stamp: Any) -> Any:
    """Write intrinsics into a sensor_msgs/CameraInfo (plumb_bob, R = I, P = [K | 0])."""
    i = intrinsics
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.width, msg.height = i.width, i.height
    msg.distortion_model = "plumb_bob"
    msg.D = [float(v) for v in i.distortion]
    msg.K = [i.fx, 0.0, i.cx, 0.0, i.fy, i.cy, 0.0, 0.0, 1.0]
    msg.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.P = [i.fx, 0.0, i.cx, 0.0, 0.0, i.fy, i.cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg


def _field(msg: Any, *names: str) -> Sequence[float]:
    for name in names:
        if hasattr(msg, name):
            value: Sequence[float] = getattr(msg, name)
            return value
    raise MessageError(f"camera_info: expected a field {names[0]!r}")


# ---------------------------------------------------------------------------------------------
# Velocity commands


def fill_twist(msg: Any, v: float, omega: float) -> Any:
    """Write a unicycle command (m/s, rad/s) into a geometry_msgs/Twist; other components zero."""
    msg.linear.x, msg.linear.y, msg.linear.z = float(v), 0.0, 0.0
    msg.angular.x, msg.angular.y, msg.angular.z = 0.0, 0.0, float(omega)
    return msg


def velocity_from_twist(msg: Any) -> tuple[float, float]:
    """(v m/s, omega rad/s) of a geometry_msgs/Twist; non-finite components count as 0 (stop)."""
    v, omega = float(msg.linear.x), float(msg.angular.z)
    if not (math.isfinite(v) and math.isfinite(omega)):
        return (0.0, 0.0)
    return (v, omega)


# ---------------------------------------------------------------------------------------------
# Visualization markers


class MarkerShape(Enum):
    """visualization_msgs/Marker types used here (the values are the message's constants)."""

    LINE_STRIP = 4
    SPHERE = 2


@dataclass(frozen=True)
class MarkerSpec:
    """One RViz marker, message-free: ``points`` (N, 2) metres in the map frame, drawn at
    ``z`` metres; ``scale`` the line width or sphere diameter (m); ``rgba`` in [0, 1]."""

    ns: str
    id: int
    shape: MarkerShape
    points: FloatArray
    rgba: tuple[float, float, float, float]
    scale: float
    z: float = 0.02


# Keep-off areas (the seed inside) red, working areas (the seed outside) blue, the border being
# recorded yellow, the keep-off seed magenta: the cube's colours where they have a meaning.
KEEP_OFF_INSIDE_RGBA = (0.9, 0.1, 0.1, 1.0)
KEEP_OFF_OUTSIDE_RGBA = (0.1, 0.3, 0.9, 1.0)
RECORDING_RGBA = (1.0, 0.85, 0.0, 1.0)
SEED_RGBA = (0.9, 0.0, 0.9, 1.0)
SPEED_ZONE_RGBA = (1.0, 0.55, 0.0, 1.0)


def border_marker_specs(
    borders: Sequence[Any],
    recording: FloatArray | None = None,
    seed: FloatArray | None = None,
    line_width: float = 0.03,
) -> list[MarkerSpec]:
    """Markers for the stored borders, every kind through its ``Drawing``: outlines as LINE_STRIPs
    (closed rings closed again), red when a side or a line is kept off, blue when the outside is,
    orange for speed zones, a wall at its width; the path being recorded (an open yellow
    LINE_STRIP) and the keep-off seed (a sphere)."""
    from ..core.kinds import spec_of

    specs: list[MarkerSpec] = []
    for i, b in enumerate(borders):
        d = spec_of(b).drawing(b)
        rgba = {"outside": KEEP_OFF_OUTSIDE_RGBA, "none": SPEED_ZONE_RGBA}.get(d.keep_off, KEEP_OFF_INSIDE_RGBA)
        for j, (line, closed) in enumerate(d.outlines):
            pts = np.vstack([line, line[:1]]) if closed else line
            specs.append(MarkerSpec("borders", i + j * len(borders), MarkerShape.LINE_STRIP, pts, rgba,
                                    max(line_width, d.width)))
        if d.seed is not None:
            specs.append(MarkerSpec("border_seeds", i, MarkerShape.SPHERE, d.seed.reshape(1, 2), rgba, 0.08))
    if recording is not None and len(recording) >= 2:
        pts = np.asarray(recording, dtype=np.float64).reshape(-1, 2)
        specs.append(MarkerSpec("recording", 0, MarkerShape.LINE_STRIP, pts, RECORDING_RGBA, line_width))
    if seed is not None:
        specs.append(MarkerSpec("keep_off_seed", 0, MarkerShape.SPHERE, np.asarray(seed).reshape(1, 2), SEED_RGBA, 0.1))
    return specs


def fill_marker_array(out: Any, marker_cls: Any, point_cls: Any, specs: Sequence[MarkerSpec], frame_id: str,
                      stamp: Any) -> Any:
    """Fill a visualization_msgs/MarkerArray ``out``: DELETEALL first (so removed borders vanish),
    then ``specs``; ``marker_cls`` and ``point_cls`` are the Marker and geometry_msgs/Point classes
    of the ROS generation at hand. Returns ``out``."""
    clear = marker_cls()
    clear.header.frame_id = frame_id
    clear.header.stamp = stamp
    clear.action = marker_cls.DELETEALL
    out.markers.append(clear)
    for s in specs:
        m = marker_cls()
        m.header.frame_id = frame_id
        m.header.stamp = stamp
        m.ns, m.id, m.type, m.action = s.ns, s.id, s.shape.value, marker_cls.ADD
        m.pose.orientation.w = 1.0
        m.color.r, m.color.g, m.color.b, m.color.a = s.rgba
        if s.shape is MarkerShape.SPHERE:
            m.pose.position.x, m.pose.position.y, m.pose.position.z = float(s.points[0, 0]), float(s.points[0, 1]), s.z
            m.scale.x = m.scale.y = m.scale.z = s.scale
        else:
            m.scale.x = s.scale
            m.points = [point_cls(x=float(x), y=float(y), z=s.z) for x, y in s.points]
        out.markers.append(m)
    return out
