"""Pinhole intrinsics and the camera mount (optical frame -> base_link, REP 103/105)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from virtual_borders.core.camera import CameraIntrinsics, CameraMount


def test_intrinsics_matrix_and_projection() -> None:
    k = CameraIntrinsics(width=640, height=480, fx=500.0, fy=400.0, cx=320.0, cy=240.0)
    np.testing.assert_array_equal(k.matrix, [[500, 0, 320], [0, 400, 240], [0, 0, 1]])
    # The optical axis hits the principal point; x right / y down in the image.
    np.testing.assert_allclose(k.project([[0.0, 0.0, 2.0], [1.0, 0.5, 2.0]]), [[320, 240], [570, 340]])
    assert k.dist_coeffs.shape == (5,)


def test_from_fov() -> None:
    k = CameraIntrinsics.from_fov(640, 480, 90.0)
    assert k.fx == pytest.approx(320.0)
    assert k.fy == pytest.approx(320.0)
    assert (k.cx, k.cy) == (319.5, 239.5)
    # A point at the edge of a 90° horizontal field of view lands on the image edge.
    assert k.project([[1.0, 0.0, 1.0]])[0, 0] == pytest.approx(639.5)


def test_level_mount_axes() -> None:
    m = CameraMount(x=0.1, y=-0.05, z=0.4, pitch=0.0, yaw=0.0, roll=0.0)
    t = m.base_from_camera()
    r = t[:3, :3]
    np.testing.assert_allclose(r @ [0, 0, 1], [1, 0, 0], atol=1e-12)  # optical z -> forward
    np.testing.assert_allclose(r @ [1, 0, 0], [0, -1, 0], atol=1e-12)  # image right -> robot right
    np.testing.assert_allclose(r @ [0, 1, 0], [0, 0, -1], atol=1e-12)  # image down -> down
    np.testing.assert_allclose(t[:3, 3], [0.1, -0.05, 0.4])
    np.testing.assert_allclose(t[3], [0, 0, 0, 1])
    assert m.height == pytest.approx(0.4)


def test_positive_pitch_looks_down_and_positive_yaw_looks_left() -> None:
    down = CameraMount(pitch=math.radians(30.0), yaw=0.0).base_from_camera()[:3, :3] @ [0, 0, 1]
    np.testing.assert_allclose(down, [math.cos(math.radians(30)), 0.0, -math.sin(math.radians(30))], atol=1e-12)
    left = CameraMount(pitch=0.0, yaw=math.radians(90.0)).base_from_camera()[:3, :3] @ [0, 0, 1]
    np.testing.assert_allclose(left, [0.0, 1.0, 0.0], atol=1e-12)


def test_pitched_camera_sees_the_floor_point_ahead() -> None:
    # A camera 0.5 m up pitched 45° down looks at the floor 0.5 m ahead of it.
    m = CameraMount(x=0.0, z=0.5, pitch=math.radians(45.0))
    floor = m.base_from_camera_points([[0.0, 0.0, math.sqrt(0.5)]])
    np.testing.assert_allclose(floor, [[0.5, 0.0, 0.0]], atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(
    x=st.floats(-1, 1),
    y=st.floats(-1, 1),
    z=st.floats(0, 2),
    pitch=st.floats(-1.5, 1.5),
    yaw=st.floats(-3.1, 3.1),
    roll=st.floats(-3.1, 3.1),
)
def test_mount_transform_is_rigid_and_inverts(
    x: float, y: float, z: float, pitch: float, yaw: float, roll: float
) -> None:
    m = CameraMount(x=x, y=y, z=z, pitch=pitch, yaw=yaw, roll=roll)
    t = m.base_from_camera()
    r = t[:3, :3]
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    np.testing.assert_allclose(m.camera_from_base() @ t, np.eye(4), atol=1e-12)
    pts = np.array([[0.1, -0.2, 1.5], [0.0, 0.0, 0.0]])
    homo = np.column_stack([pts, np.ones(2)]) @ t.T
    np.testing.assert_allclose(m.base_from_camera_points(pts), homo[:, :3], atol=1e-12)
    # Roll turns the image about the optical axis: the axis itself does not depend on it.
    axis = r @ [0, 0, 1]
    axis0 = CameraMount(x=x, y=y, z=z, pitch=pitch, yaw=yaw, roll=0.0).base_from_camera()[:3, :3] @ [0, 0, 1]
    np.testing.assert_allclose(axis, axis0, atol=1e-12)
