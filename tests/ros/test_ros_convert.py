"""ROS message conversions, on duck-typed messages (no ROS needed) and, where rospy is installed,
through real genpy serialization."""

from __future__ import annotations

import math
import os
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from virtual_borders.core.border import Border, KeepOffSide
from virtual_borders.core.camera import CameraIntrinsics, CameraMount
from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.ros.convert import (
    KEEP_OFF_INSIDE_RGBA,
    KEEP_OFF_OUTSIDE_RGBA,
    Encoding,
    FilterInfo,
    MarkerShape,
    MessageError,
    SpeedMaskOutput,
    border_marker_specs,
    fill_camera_info,
    fill_filter_info,
    fill_grid_msg,
    fill_image_msg,
    fill_transform,
    fill_transform_matrix,
    fill_twist,
    grid_from_msg,
    image_from_msg,
    intrinsics_from_camera_info,
    keepout_filter_info,
    matrix_from_quaternion,
    matrix_from_transform,
    mount_from_base_camera,
    pose2d_from_transform,
    quaternion_from_matrix,
    quaternion_from_yaw,
    speed_filter_info,
    velocity_from_twist,
    yaw_from_quaternion,
)


def vec3() -> SimpleNamespace:
    return SimpleNamespace(x=0.0, y=0.0, z=0.0)


def quat() -> SimpleNamespace:
    return SimpleNamespace(x=0.0, y=0.0, z=0.0, w=1.0)


def fake_grid_msg() -> SimpleNamespace:
    origin = SimpleNamespace(position=vec3(), orientation=quat())
    info = SimpleNamespace(map_load_time=None, resolution=0.0, width=0, height=0, origin=origin)
    return SimpleNamespace(header=SimpleNamespace(frame_id="", stamp=None), info=info, data=[])


def fake_image_msg(h: int, w: int, encoding: str, step: int, data: bytes) -> SimpleNamespace:
    return SimpleNamespace(
        header=SimpleNamespace(frame_id="cam", stamp=None),
        height=h, width=w, encoding=encoding, is_bigendian=0, step=step, data=data,
    )


def ros_or_skip() -> None:
    """Skip without rospy, except in CI (CI=true), where ROS must be installed."""
    try:
        import rospy  # noqa: F401
    except ImportError:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail("CI=true but rospy is not importable: install the Debian ROS packages (.ci/run)")
        pytest.skip("rospy is not installed (Debian: python3-rospy, see the README's ROS 1 section)")


# --- rotations -------------------------------------------------------------------------------


@given(st.floats(-math.pi, math.pi - 1e-9))
def test_yaw_quaternion_round_trip(yaw: float) -> None:
    q = quaternion_from_yaw(yaw)
    assert yaw_from_quaternion(*q) == pytest.approx(yaw, abs=1e-9)
    # Scaling the quaternion does not change the heading.
    assert yaw_from_quaternion(*(3.0 * v for v in q)) == pytest.approx(yaw, abs=1e-9)


def test_zero_quaternion_is_refused() -> None:
    with pytest.raises(MessageError, match="quaternion"):
        yaw_from_quaternion(0.0, 0.0, 0.0, 0.0)


@settings(max_examples=60)
@given(st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(lambda q: sum(v * v for v in q) > 0.01))
def test_matrix_quaternion_round_trip(q: list[float]) -> None:
    r = matrix_from_quaternion(*q)
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-9)
    assert np.allclose(matrix_from_quaternion(*quaternion_from_matrix(r)), r, atol=1e-9)


# --- poses and transforms ----------------------------------------------------------------------


def test_transform_round_trip_drops_height() -> None:
    tf = SimpleNamespace(translation=vec3(), rotation=quat())
    fill_transform(tf, Pose2D(1.5, -2.0, 2.5), z=0.3)
    assert tf.translation.z == 0.3
    pose = pose2d_from_transform(tf)
    assert pose.as_tuple() == pytest.approx((1.5, -2.0, 2.5))


@settings(max_examples=40)
@given(
    st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(0.05, 1.5),
    st.floats(-1.2, 1.2), st.floats(-math.pi + 0.01, math.pi - 0.01), st.floats(-0.5, 0.5),
)
def test_mount_from_tf_inverts_base_from_camera(
    x: float, y: float, z: float, pitch: float, yaw: float, roll: float
) -> None:
    mount = CameraMount(x=x, y=y, z=z, pitch=pitch, yaw=yaw, roll=roll)
    # Through a Transform message as tf would deliver it (quaternion, not matrix).
    tf = fill_transform_matrix(SimpleNamespace(translation=vec3(), rotation=quat()), mount.base_from_camera())
    back = mount_from_base_camera(matrix_from_transform(tf))
    assert np.allclose(back.base_from_camera(), mount.base_from_camera(), atol=1e-9)
    assert (back.x, back.y, back.z, back.pitch, back.yaw, back.roll) == pytest.approx(
        (x, y, z, pitch, yaw, roll), abs=1e-7
    )


def test_mount_from_bad_matrix() -> None:
    with pytest.raises(MessageError, match="4x4"):
        mount_from_base_camera(np.eye(3))


# --- occupancy grids ----------------------------------------------------------------------------


def sample_grid() -> OccupancyGrid:
    data = np.zeros((3, 5), dtype=np.int8)
    data[0, 0] = 100  # lowest y, lowest x
    data[2, 4] = -1
    data[1, 2] = 42
    return OccupancyGrid(data, 0.05, Pose2D(-1.0, 2.0, 0.25))


def test_grid_round_trip_keeps_rows_and_origin() -> None:
    grid = sample_grid()
    msg = fill_grid_msg(fake_grid_msg(), grid, "map", "STAMP")
    assert msg.header.frame_id == "map" and msg.header.stamp == "STAMP"
    assert (msg.info.width, msg.info.height) == (5, 3)
    # ROS row-major: index = iy * width + ix, row 0 at the origin.
    assert msg.data[0] == 100 and msg.data[2 * 5 + 4] == -1 and msg.data[1 * 5 + 2] == 42
    back = grid_from_msg(msg)
    assert back == grid


def test_grid_from_bytes_like_data() -> None:
    grid = sample_grid()
    msg = fill_grid_msg(fake_grid_msg(), grid, "map", None)
    msg.data = grid.data.tobytes()
    assert grid_from_msg(msg) == grid


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda m: setattr(m, "data", m.data[:-1]), "expected 5 x 3 = 15 cells, got 14"),
        (lambda m: setattr(m.info, "width", 0), "width and height"),
        (lambda m: setattr(m.info, "resolution", float("nan")), "resolution"),
        (lambda m: setattr(m, "data", [300] * 15), "int8"),
    ],
)
def test_bad_grid_messages(change: Any, match: str) -> None:
    msg = fill_grid_msg(fake_grid_msg(), sample_grid(), "map", None)
    change(msg)
    with pytest.raises(MessageError, match=match):
        grid_from_msg(msg)


# --- images ----------------------------------------------------------------------------------


def test_mono8_with_row_padding() -> None:
    img = np.arange(12, dtype=np.uint8).reshape(3, 4)
    padded = np.zeros((3, 8), dtype=np.uint8)
    padded[:, :4] = img
    padded[:, 4:] = 255  # padding must not leak into the image
    out = image_from_msg(fake_image_msg(3, 4, "mono8", 8, padded.tobytes()))
    assert out.shape == (3, 4) and np.array_equal(out, img)


def test_unpadded_last_row_is_accepted() -> None:
    img = np.arange(12, dtype=np.uint8).reshape(3, 4)
    padded = np.zeros((3, 6), dtype=np.uint8)
    padded[:, :4] = img
    data = padded.tobytes()[:-2]
    assert np.array_equal(image_from_msg(fake_image_msg(3, 4, "mono8", 6, data)), img)


def test_rgb8_becomes_bgr_and_bgr8_stays() -> None:
    rgb = np.zeros((2, 3, 3), dtype=np.uint8)
    rgb[..., 0] = 10  # R
    rgb[..., 1] = 20
    rgb[..., 2] = 30  # B
    out = image_from_msg(fake_image_msg(2, 3, "rgb8", 9, rgb.tobytes()))
    assert out.shape == (2, 3, 3) and out[0, 0].tolist() == [30, 20, 10]
    assert out.flags.c_contiguous
    same = image_from_msg(fake_image_msg(2, 3, "bgr8", 9, rgb.tobytes()))
    assert same[0, 0].tolist() == [10, 20, 30]


def test_image_data_as_list_of_ints() -> None:
    out = image_from_msg(fake_image_msg(1, 2, "mono8", 2, [7, 9]))  # type: ignore[arg-type]
    assert out.tolist() == [[7, 9]]


@pytest.mark.parametrize(
    ("h", "w", "enc", "step", "n", "match"),
    [
        (2, 2, "16UC1", 4, 8, "encoding"),
        (2, 2, "bayer_rggb8", 2, 4, "encoding"),
        (2, 4, "bgr8", 8, 24, "step"),
        (2, 2, "mono8", 2, 3, "data"),
        (0, 2, "mono8", 2, 0, "width and height"),
    ],
)
def test_unusable_images(h: int, w: int, enc: str, step: int, n: int, match: str) -> None:
    with pytest.raises(MessageError, match=match):
        image_from_msg(fake_image_msg(h, w, enc, step, bytes(n)))


@pytest.mark.parametrize("encoding", list(Encoding))
def test_image_fill_round_trip(encoding: Encoding) -> None:
    rng = np.random.default_rng(3)
    shape = (4, 5) if encoding is Encoding.MONO8 else (4, 5, 3)
    img = rng.integers(0, 256, size=shape, dtype=np.uint8)
    msg = fill_image_msg(fake_image_msg(0, 0, "", 0, b""), img, encoding, "cam", None)
    assert msg.encoding == encoding.value and msg.step == 5 * encoding.channels
    assert np.array_equal(image_from_msg(msg), img)


def test_image_fill_refuses_wrong_shape() -> None:
    with pytest.raises(MessageError, match="dimensions"):
        fill_image_msg(fake_image_msg(0, 0, "", 0, b""), np.zeros((4, 5), np.uint8), Encoding.BGR8, "c", None)


# --- camera info -------------------------------------------------------------------------------


def fake_camera_info() -> SimpleNamespace:
    return SimpleNamespace(
        header=SimpleNamespace(frame_id="", stamp=None), width=0, height=0,
        distortion_model="", D=[], K=[0.0] * 9, R=[0.0] * 9, P=[0.0] * 12,
    )


def test_camera_info_round_trip() -> None:
    intr = CameraIntrinsics(640, 480, 520.0, 521.0, 318.0, 241.0, (0.1, -0.2, 0.001, 0.002, 0.05))
    msg = fill_camera_info(fake_camera_info(), intr, "cam_optical", None)
    assert msg.P[0] == 520.0 and msg.P[6] == 241.0
    assert intrinsics_from_camera_info(msg) == intr


def test_camera_info_lowercase_fields_and_no_distortion() -> None:
    msg = SimpleNamespace(width=64, height=48, distortion_model="", d=[], k=[50.0, 0, 32, 0, 50.0, 24, 0, 0, 1])
    intr = intrinsics_from_camera_info(msg)
    assert (intr.fx, intr.cy) == (50.0, 24.0) and intr.distortion == (0.0,) * 5


def test_uncalibrated_and_unsupported_camera_info() -> None:
    msg = fake_camera_info()
    msg.width, msg.height = 640, 480
    with pytest.raises(MessageError, match="calibrated"):
        intrinsics_from_camera_info(msg)
    msg.K = [500.0, 0, 320, 0, 500.0, 240, 0, 0, 1]
    msg.D = [0.1, 0.0, 0.0, 0.0]
    msg.distortion_model = "equidistant"
    with pytest.raises(MessageError, match="distortion_model"):
        intrinsics_from_camera_info(msg)


# --- twist and markers -------------------------------------------------------------------------


def test_twist() -> None:
    msg = SimpleNamespace(linear=vec3(), angular=vec3())
    fill_twist(msg, 0.3, -0.5)
    assert velocity_from_twist(msg) == (0.3, -0.5)
    msg.linear.x = float("nan")
    assert velocity_from_twist(msg) == (0.0, 0.0)


def test_marker_specs_colour_by_side() -> None:
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    inside = Border.with_side(square, KeepOffSide.INSIDE)
    outside = Border.with_side(square + 2.0, KeepOffSide.OUTSIDE)
    specs = border_marker_specs([inside, outside], recording=square[:3], seed=np.array([0.5, 0.5]))
    lines = [s for s in specs if s.ns == "borders"]
    assert [s.rgba for s in lines] == [KEEP_OFF_INSIDE_RGBA, KEEP_OFF_OUTSIDE_RGBA]
    assert all(s.shape is MarkerShape.LINE_STRIP for s in lines)
    # Closed rings: the first vertex is repeated at the end.
    assert np.array_equal(lines[0].points[0], lines[0].points[-1]) and len(lines[0].points) == 5
    assert [s.ns for s in specs].count("recording") == 1
    assert [s.ns for s in specs].count("keep_off_seed") == 1
    assert border_marker_specs([], recording=square[:1]) == []


# --- speed mask and filter info ---------------------------------------------------------------


def test_speed_mask_output_follows_the_zones_and_ends_with_a_zero_mask() -> None:
    import yaml

    from virtual_borders.core.kinds.zone import SpeedLimit, Zone
    from virtual_borders.errors import BorderError
    from virtual_borders.io.speedmask import ABSOLUTE_TYPE

    prior = OccupancyGrid.filled(40, 30, 0.1, origin=Pose2D(0.0, 0.0, 0.0))
    square = np.array([[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]])
    wall = Border.with_side(square + 2.0, KeepOffSide.INSIDE)
    slow = Zone(square, SpeedLimit.parse("0.3m/s"))
    slower = Zone(square + 0.5, SpeedLimit.parse("0.12m/s"))
    out = SpeedMaskOutput()
    assert out.update(prior, [wall]) is None  # never a zone: nothing published

    got = out.update(prior, [wall, slow, slower])
    assert got is not None
    mask, encoding = got
    assert encoding is not None and encoding.filter_type == ABSOLUTE_TYPE and encoding.multiplier == 0.01
    a, b = slow.cells(prior), slower.cells(prior)
    # The values the bundle's mask file holds: 0.3 m/s -> 30, 0.12 m/s -> 12, overlap the lower.
    assert set(np.unique(mask.data)) == {0, 12, 30}
    assert np.all(mask.data[b] == 12) and np.all(mask.data[a & ~b] == 30) and np.all(mask.data[~(a | b)] == 0)
    info = speed_filter_info(encoding, "/virtual_borders/speed_mask")
    assert info.params() == {"type": 2, "base": 0.0, "multiplier": 0.01, "mask_topic": "/virtual_borders/speed_mask"}
    assert yaml.safe_load(info.params_yaml()) == info.params()

    # Mixed units cannot share a mask: refused, and the last mask counts as still out.
    with pytest.raises(BorderError, match="cannot mix"):
        out.update(prior, [slow, Zone(square, SpeedLimit.parse("50%"))])
    # The last zone disabled: one zero mask (no limit anywhere), then nothing.
    zero = out.update(prior, [wall, slow.replace(enabled=False), slower.replace(enabled=False)])
    assert zero is not None and zero[1] is None
    assert zero[0].shape == prior.shape and not zero[0].data.any()
    assert encoding.limit_of(0) is None
    assert out.update(prior, [wall]) is None


def test_filter_info_fills_a_costmap_filter_info() -> None:
    msg = SimpleNamespace(header=SimpleNamespace(frame_id="", stamp=None), type=-1, filter_mask_topic="",
                          base=-1.0, multiplier=-1.0)
    fill_filter_info(msg, FilterInfo(1, 0.0, 1.0, "/vb/speed_mask"), "map", 7)
    assert (msg.header.frame_id, msg.header.stamp, msg.type) == ("map", 7, 1)
    assert (msg.filter_mask_topic, msg.base, msg.multiplier) == ("/vb/speed_mask", 0.0, 1.0)
    assert keepout_filter_info("/vb/keepout_mask") == FilterInfo(0, 0.0, 1.0, "/vb/keepout_mask")


def test_filter_info_says_what_the_bundles_params_files_say(tmp_path: Any) -> None:
    import yaml

    from virtual_borders.core.kinds.zone import SpeedLimit
    from virtual_borders.io.nav2 import keepout_filter_params
    from virtual_borders.io.speedmask import speed_encoding, speed_filter_params

    def server(text: str, name: str) -> dict[str, Any]:
        params: dict[str, Any] = yaml.safe_load(text)[name]["ros__parameters"]
        return params

    keepout = server(keepout_filter_params(tmp_path / "k.yaml", mask_topic="/a/keepout"), "costmap_filter_info_server")
    keys = ("type", "base", "multiplier", "mask_topic")
    assert {k: keepout[k] for k in keys} == keepout_filter_info("/a/keepout").params()
    for limits in (["30%"], ["0.3m/s", "2.4m/s"]):
        encoding = speed_encoding([SpeedLimit.parse(t) for t in limits])
        speed = server(speed_filter_params(tmp_path / "s.yaml", encoding, mask_topic="/a/speed"),
                       "speed_costmap_filter_info_server")
        assert {k: speed[k] for k in keys} == speed_filter_info(encoding, "/a/speed").params()


# --- with real messages ------------------------------------------------------------------------


def test_real_messages_survive_serialization() -> None:
    ros_or_skip()
    from io import BytesIO

    import rospy
    from nav_msgs.msg import OccupancyGrid as GridMsg
    from sensor_msgs.msg import CameraInfo, Image

    def round_trip(msg: Any) -> Any:
        buf = BytesIO()
        msg.serialize(buf)
        return type(msg)().deserialize(buf.getvalue())

    grid = sample_grid()
    back = grid_from_msg(round_trip(fill_grid_msg(GridMsg(), grid, "map", rospy.Time(12, 5))))
    # float32 resolution and origin: equal after rounding to what a map can mean.
    assert back.resolution == grid.resolution and np.array_equal(back.data, grid.data)
    assert back.origin.as_tuple() == pytest.approx(grid.origin.as_tuple())

    img = np.random.default_rng(0).integers(0, 256, size=(6, 7, 3), dtype=np.uint8)
    msg = round_trip(fill_image_msg(Image(), img, Encoding.RGB8, "cam", rospy.Time(1)))
    assert np.array_equal(image_from_msg(msg), img)

    intr = CameraIntrinsics()
    assert intrinsics_from_camera_info(round_trip(fill_camera_info(CameraInfo(), intr, "c", rospy.Time(1)))) == intr
