"""Pinhole camera model and its mount on the robot, shared by the marker interface and the simulator.

Frames: ``base`` is the robot's base_link (x forward, y left, z up, on the floor); the camera's
optical frame has z along the optical axis, x to the right of the image and y down (REP 103/105).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .geometry import FloatArray

# Rotation of the optical frame in a camera body frame that looks along base x: z_opt = x_body,
# x_opt = -y_body, y_opt = -z_body.
_BODY_FROM_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics in pixels, with OpenCV's distortion coefficients (k1, k2, p1, p2[, k3…])."""

    width: int = 640
    height: int = 480
    fx: float = 525.0
    fy: float = 525.0
    cx: float = 319.5
    cy: float = 239.5
    distortion: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)

    @property
    def matrix(self) -> FloatArray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def dist_coeffs(self) -> FloatArray:
        return np.asarray(self.distortion, dtype=np.float64)

    @classmethod
    def from_fov(cls, width: int, height: int, hfov_deg: float) -> CameraIntrinsics:
        f = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
        return cls(width, height, f, f, (width - 1) / 2.0, (height - 1) / 2.0)

    def project(self, points_camera: ArrayLike) -> FloatArray:
        """Pixel coordinates (N, 2) of optical-frame points (N, 3), ignoring distortion; z must be > 0."""
        p = np.asarray(points_camera, dtype=np.float64).reshape(-1, 3)
        z = p[:, 2]
        return np.column_stack([self.fx * p[:, 0] / z + self.cx, self.fy * p[:, 1] / z + self.cy])


@dataclass(frozen=True)
class CameraMount:
    """Pose of the camera on the robot: position (m) in base_link and pitch (rad, positive looks
    down), yaw (rad, positive looks left) and roll of the camera body."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.45
    pitch: float = math.radians(33.0)
    yaw: float = 0.0
    roll: float = 0.0

    @property
    def height(self) -> float:
        """|RC| of the paper: the camera's height above the robot's floor position R, for a camera
        mounted straight above R."""
        return self.z

    def base_from_camera(self) -> FloatArray:
        """4x4 homogeneous transform from the optical frame to base_link."""
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        cr, sr = math.cos(self.roll), math.sin(self.roll)
        rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1.0]])
        # Positive pitch tilts the optical axis down, i.e. a rotation about body y by +pitch.
        ry = np.array([[cp, 0, sp], [0, 1.0, 0], [-sp, 0, cp]])
        rx = np.array([[1.0, 0, 0], [0, cr, -sr], [0, sr, cr]])
        t = np.eye(4)
        t[:3, :3] = rz @ ry @ rx @ _BODY_FROM_OPTICAL
        t[:3, 3] = (self.x, self.y, self.z)
        return t

    def camera_from_base(self) -> FloatArray:
        t = self.base_from_camera()
        inv = np.eye(4)
        inv[:3, :3] = t[:3, :3].T
        inv[:3, 3] = -t[:3, :3].T @ t[:3, 3]
        return inv

    def base_from_camera_points(self, points_camera: ArrayLike) -> FloatArray:
        """Optical-frame points (N, 3) expressed in base_link (N, 3)."""
        p = np.asarray(points_camera, dtype=np.float64).reshape(-1, 3)
        t = self.base_from_camera()
        out: NDArray[np.float64] = p @ t[:3, :3].T + t[:3, 3]
        return out
