"""A small renderer for the marker tests: the cube's faces warped into a pinhole camera image.

(The simulator has its own renderer; this one exists so the interface tests depend on nothing
outside the interface layer.)
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from virtual_borders.core.camera import CameraIntrinsics, CameraMount
from virtual_borders.interfaces.cube import CubeLayout


def textured_background(intr: CameraIntrinsics, rng: np.random.Generator) -> np.ndarray:
    noise = rng.uniform(0, 255, (intr.height // 8 + 1, intr.width // 8 + 1)).astype(np.float32)
    tex = cv2.resize(noise, (intr.width, intr.height), interpolation=cv2.INTER_CUBIC)
    return np.clip(70 + 0.5 * tex, 0, 255).astype(np.uint8)


def base_from_cube(x: float, y: float, yaw: float, z: float = 0.05) -> np.ndarray:
    """The cube standing on the floor at (x, y) in base_link, turned by ``yaw`` about z."""
    c, s = math.cos(yaw), math.sin(yaw)
    t = np.eye(4)
    t[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    t[:3, 3] = (x, y, z)
    return t


def render_cube(
    intr: CameraIntrinsics,
    camera_from_cube: np.ndarray,
    layout: CubeLayout,
    background: np.ndarray,
    rng: np.random.Generator | None = None,
    noise_sigma: float = 2.0,
) -> np.ndarray:
    """Gray image (H, W) uint8 of the cube's visible faces over ``background``.

    Each face texture is generated at 30·k pixels, at least twice its projected size, so the
    marker covers exactly 0.8 of the face in whole pixels and whole 4x4 cells (a one-pixel rounding
    on a 40 px face would scale the marker by 3 % and bias the depth by 3 cm at 1 m); it is
    low-pass filtered to its projected resolution before the bilinear warp so it does not alias.
    """
    img = background.astype(np.float64)
    for face in layout.faces:
        corners_cube = face.corners_in_cube(layout.face_size_m)
        pts = corners_cube @ camera_from_cube[:3, :3].T + camera_from_cube[:3, 3]
        normal = camera_from_cube[:3, :3] @ face.normal
        centre = pts.mean(axis=0)
        if np.any(pts[:, 2] <= 0.01) or float(normal @ centre) >= 0:
            continue  # behind the camera or facing away
        dst = intr.project(pts).astype(np.float32)
        side = float(np.max(np.hypot(*np.diff(np.vstack([dst, dst[:1]]), axis=0).T)))
        face_px = 30 * max(1, math.ceil(2.0 * side / 30.0))
        tex = layout.face_image(face, face_px).astype(np.float64)
        tex = np.asarray(cv2.GaussianBlur(tex, (0, 0), sigmaX=0.45 * face_px / max(side, 1.0)), dtype=np.float64)
        e = face_px - 0.5
        src = np.array([[-0.5, -0.5], [e, -0.5], [e, e], [-0.5, e]], dtype=np.float32)
        h = cv2.getPerspectiveTransform(src, dst)
        size = (intr.width, intr.height)
        warped = cv2.warpPerspective(tex, h, size, flags=cv2.INTER_LINEAR, borderValue=0)
        mask = cv2.warpPerspective(np.ones_like(tex), h, size, flags=cv2.INTER_LINEAR, borderValue=0)
        img = img * (1.0 - mask) + warped
    if rng is not None and noise_sigma > 0:
        img = img + rng.normal(0.0, noise_sigma, img.shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def render_cube_on_floor(
    intr: CameraIntrinsics,
    mount: CameraMount,
    layout: CubeLayout,
    x: float,
    y: float,
    yaw: float,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """Frame and true cube centre (3,) in the optical frame for a cube on the floor at (x, y)."""
    cam_from_cube = mount.camera_from_base() @ base_from_cube(x, y, yaw)
    frame = render_cube(intr, cam_from_cube, layout, textured_background(intr, rng), rng)
    return frame, cam_from_cube[:3, 3].copy()


def facing_yaw(x: float, y: float, face_normal_yaw: float) -> float:
    """Cube yaw that turns a side face whose normal points at ``face_normal_yaw`` (in the cube
    frame) straight at the robot's origin."""
    return math.atan2(-y, -x) - face_normal_yaw
