"""Rendered frames: the real marker interface must see the cube where it is, and only then."""

from __future__ import annotations

import math

import numpy as np
import pytest

from virtual_borders.core.geometry import Pose2D
from virtual_borders.interfaces.cube import cube_face_markers
from virtual_borders.interfaces.markers import MarkerConfig, MarkerInterface
from virtual_borders.sim.camera import (
    CameraRenderer,
    CubePose,
    FloorTexture,
    SimCameraConfig,
    build_floor_texture,
    cube_model_from_layout,
)
from virtual_borders.sim.lab import build_lab

CUBE = cube_model_from_layout(cube_face_markers())
CFG = MarkerConfig()


def _yaw(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _renderer(seed: int = 0, **camera: object) -> CameraRenderer:
    cfg = SimCameraConfig(**camera)  # type: ignore[arg-type]
    lab = build_lab()
    rng = np.random.default_rng(seed)
    floor = build_floor_texture(lab.grid, lab.carpet, np.array([[2.0, 1.5], [4.0, 2.0]]), cfg, rng)
    return CameraRenderer(cfg, floor, CUBE, rng)


def _interface(r: CameraRenderer) -> MarkerInterface:
    return MarkerInterface(r.config.intrinsics, r.config.mount, CFG)


ROBOT = Pose2D(2.0, 1.7, 0.0)


@pytest.mark.parametrize(
    ("dx", "dy", "yaw"), [(0.8, 0.1, math.pi + 0.2), (1.4, -0.3, math.pi - 0.3), (0.6, 0.0, math.pi)]
)
def test_cube_in_view_is_detected_at_its_place(dx: float, dy: float, yaw: float) -> None:
    r = _renderer()
    mi = _interface(r)
    # Cube frame +x (green) turned towards the robot.
    cube = CubePose(ROBOT.x + dx, ROBOT.y + dy, 0.05, _yaw(yaw))
    dets = mi.detect(r.render(0.0, ROBOT, cube))
    chosen = mi.choose(dets)
    assert chosen is not None and chosen.marker_id == CFG.green_id
    target = mi.target_from(chosen)
    assert np.hypot(*(target.position_robot - [dx, dy])) < 0.02


def test_only_faces_towards_the_camera_are_drawn() -> None:
    r = _renderer()
    mi = _interface(r)
    # The -y (blue) face looks straight at the robot: the green faces are edge-on or behind.
    cube = CubePose(ROBOT.x + 0.9, ROBOT.y, 0.05, _yaw(math.pi / 2))
    ids = {d.marker_id for d in mi.detect(r.render(0.0, ROBOT, cube))}
    assert CFG.blue_id in ids
    assert CFG.green_id not in ids


@pytest.mark.parametrize(
    "cube",
    [
        None,
        CubePose(ROBOT.x - 0.9, ROBOT.y, 0.05, _yaw(0.0)),  # behind
        CubePose(ROBOT.x + 0.6, ROBOT.y + 1.2, 0.05, _yaw(-math.pi / 2)),  # far left, out of view
        CubePose(ROBOT.x + 0.1, ROBOT.y, 0.05, _yaw(math.pi)),  # below the image, under the camera
    ],
)
def test_cube_out_of_view_is_not_seen(cube: CubePose | None) -> None:
    r = _renderer()
    assert _interface(r).detect(r.render(0.0, ROBOT, cube)) == []


@pytest.mark.parametrize(("scale", "width"), [(1.0, 640), (0.5, 640), (0.5, 642), (0.4, 640)])
def test_floor_point_lands_on_its_projection(scale: float, width: int) -> None:
    quiet = {"pixel_noise_std": 0.0, "lighting_gain_std": 0.0, "lighting_offset_std": 0.0, "vignetting": 0.0}
    cfg = SimCameraConfig(floor_render_scale=scale, width=width, **quiet)  # type: ignore[arg-type]
    img = np.full((201, 201), 60, dtype=np.uint8)
    img[98:103, 98:103] = 255  # a 5 cm bright square centred on map (1.0, 0.5) at 1 cm per pixel
    map_from_tex = np.array([[0.01, 0.0, 0.0], [0.0, 0.01, -0.5], [0.0, 0.0, 1.0]])
    r = CameraRenderer(cfg, FloorTexture(img, map_from_tex), CUBE, np.random.default_rng(0))
    robot = Pose2D(0.2, 0.4, 0.1)
    frame = r.render(0.0, robot, None)
    p_cam = r.camera_from_map(robot) @ np.array([1.0, 0.5, 0.0, 1.0])
    u, v = cfg.intrinsics.project(p_cam[:3])[0]
    # Brightness-weighted centre of the spot (scaled-up renders blur it a little).
    spot = np.clip(frame.astype(float) - 60.0, 0.0, None)
    spot[np.hypot(*np.mgrid[0 : frame.shape[0], 0 : frame.shape[1]][::-1] - np.array([u, v])[:, None, None]) > 30] = 0
    ys, xs = np.mgrid[0 : frame.shape[0], 0 : frame.shape[1]]
    assert spot.sum() > 0
    assert abs((xs * spot).sum() / spot.sum() - u) < 0.5
    assert abs((ys * spot).sum() / spot.sum() - v) < 0.5


def test_sky_above_the_horizon_is_wall() -> None:
    r = _renderer(pitch_deg=0.0, pixel_noise_std=0.0, lighting_gain_std=0.0, lighting_offset_std=0.0, vignetting=0.0)
    frame = r.render(0.0, ROBOT, None)
    assert np.all(frame[:200] == r.config.wall_gray)
    assert not np.all(frame[-100:] == r.config.wall_gray)


def test_frames_are_seeded() -> None:
    cube = CubePose(ROBOT.x + 0.8, ROBOT.y, 0.05, _yaw(math.pi))
    a = _renderer(5).render(0.0, ROBOT, cube)
    b = _renderer(5).render(0.0, ROBOT, cube)
    c = _renderer(6).render(0.0, ROBOT, cube)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
