"""The ArUco marker interface on a real photo and on frames rendered at known poses."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest
from marker_render import base_from_cube, facing_yaw, render_cube, render_cube_on_floor, textured_background

from virtual_borders.core.camera import CameraIntrinsics, CameraMount
from virtual_borders.errors import CalibrationError, ConfigError, TeachingError
from virtual_borders.interfaces.base import HumanRobotInterface
from virtual_borders.interfaces.cube import cube_face_markers
from virtual_borders.interfaces.markers import CornerRefinement, MarkerConfig, MarkerInterface
from virtual_borders.teaching.events import EventKind

DATA = Path(__file__).resolve().parents[1] / "data" / "aruco"
INTR = CameraIntrinsics()
MOUNT = CameraMount()
LAYOUT = cube_face_markers()
GREEN_YAW, BLUE_YAW = 0.0, math.pi / 2  # directions of the +x (green) and +y (blue) face normals

# From the photo's PROVENANCE.txt (OpenCV's own tutorial test).
PHOTO_CORNERS = {
    40: [(359, 310), (404, 310), (410, 350), (362, 350)],
    98: [(427, 255), (469, 256), (477, 289), (434, 288)],
    62: [(233, 273), (190, 273), (196, 241), (237, 241)],
    23: [(298, 185), (334, 186), (335, 212), (297, 211)],
    124: [(425, 163), (430, 186), (394, 186), (390, 162)],
    203: [(195, 155), (230, 155), (227, 178), (190, 178)],
}


def _iface(**kw: object) -> MarkerInterface:
    return MarkerInterface(INTR, MOUNT, MarkerConfig(**kw))  # type: ignore[arg-type]


def test_is_a_human_robot_interface() -> None:
    assert isinstance(_iface(), HumanRobotInterface)


def test_real_photo_ids_and_corners() -> None:
    img = np.asarray(cv2.imread(str(DATA / "singlemarkersoriginal.jpg")), dtype=np.uint8)
    assert img.shape == (480, 640, 3)
    iface = _iface(dictionary="DICT_6X6_250", green_id=40, blue_id=98, red_id=62)
    dets = iface.detect(img)
    assert [d.marker_id for d in dets] == [40, 98, 62, 23, 124, 203]
    for d in dets:
        assert np.abs(d.corners - np.array(PHOTO_CORNERS[d.marker_id])).max() <= 1.0
        assert d.reprojection_error < 1.0
    # The markers lie flat on a sheet under a camera that is not a robot's: taken through the
    # default robot mount none of them is a level face shown to the robot, so none counts.
    assert iface.choose(dets) is None
    # With the level rule relaxed, only the configured ids are cube faces; the largest counts.
    iface = _iface(dictionary="DICT_6X6_250", green_id=40, blue_id=98, red_id=62, max_face_tilt_deg=89.0)
    chosen = iface.choose(dets)
    assert chosen is not None and chosen.marker_id in (40, 98, 62)
    assert chosen.marker_id == max((d for d in dets if d.marker_id in (40, 98, 62)), key=lambda d: d.area_px).marker_id


@pytest.mark.parametrize(
    ("x", "y", "turn"),
    [(1.0, 0.0, 0.0), (0.97, 0.25, 0.3), (0.97, -0.25, -0.35), (0.95, 0.3, -0.5), (1.0, 0.0, 0.6)],
)
def test_position_error_below_2cm_at_1m(x: float, y: float, turn: float) -> None:
    rng = np.random.default_rng(int(1000 * (x + y + turn)) % 2**32)
    iface = _iface()
    frame, true_centre = render_cube_on_floor(INTR, MOUNT, LAYOUT, x, y, facing_yaw(x, y, GREEN_YAW) + turn, rng)
    out = iface.observe(0.0, frame)
    assert out.target is not None
    assert iface.last_chosen is not None and iface.last_chosen.marker_id == 0
    assert np.linalg.norm(out.target.position_robot - [x, y]) < 0.02
    assert out.target.position_camera is not None
    assert np.linalg.norm(out.target.position_camera - true_centre) < 0.02
    assert out.target.distance == pytest.approx(np.linalg.norm(iface.last_chosen.tvec))


def test_far_cube_is_still_found() -> None:
    rng = np.random.default_rng(5)
    frame, _ = render_cube_on_floor(INTR, MOUNT, LAYOUT, 2.0, 0.3, facing_yaw(2.0, 0.3, BLUE_YAW) + 0.2, rng)
    out = _iface().observe(0.0, frame)
    assert out.target is not None and np.linalg.norm(out.target.position_robot - [2.0, 0.3]) < 0.1


@pytest.mark.parametrize(("turn", "expected"), [(math.radians(30), 0), (math.radians(60), 1)])
def test_most_frontal_face_counts(turn: float, expected: int) -> None:
    # Turning the green face 30° away leaves blue at 60°, and the other way round.
    rng = np.random.default_rng(3)
    frame, _ = render_cube_on_floor(INTR, MOUNT, LAYOUT, 1.0, 0.0, facing_yaw(1.0, 0.0, GREEN_YAW) + turn, rng)
    iface = _iface()
    dets = iface.detect(frame)
    assert {d.marker_id for d in dets} >= {0, 1, 2}  # green, blue and the red top all in view
    chosen = iface.choose(dets)
    assert chosen is not None and chosen.marker_id == expected


@pytest.fixture(scope="module")
def frames() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(11)
    green, _ = render_cube_on_floor(INTR, MOUNT, LAYOUT, 1.0, 0.0, facing_yaw(1.0, 0.0, GREEN_YAW) + 0.1, rng)
    blue, _ = render_cube_on_floor(INTR, MOUNT, LAYOUT, 1.0, 0.0, facing_yaw(1.0, 0.0, BLUE_YAW) - 0.1, rng)
    # The red face towards the robot: the cube tipped onto its side.
    tip = np.eye(4)
    tip[:3, :3] = [[0, 0, -1], [0, 1, 0], [1, 0, 0]]  # rotates +z (red) onto -x, towards the robot
    red_pose = MOUNT.camera_from_base() @ base_from_cube(1.0, 0.0, 0.1) @ tip
    red = render_cube(INTR, red_pose, LAYOUT, textured_background(INTR, rng), rng)
    empty = textured_background(INTR, rng)
    return {"green": green, "blue": blue, "red": red, "empty": empty}


def test_debounce_needs_consecutive_frames(frames: dict[str, np.ndarray]) -> None:
    iface = _iface(debounce_frames=3)
    seq = ["green", "green", "green", "green", "blue", "green", "blue", "blue", "empty", "blue", "red", "red", "red"]
    fired: list[tuple[int, EventKind]] = []
    for k, name in enumerate(seq):
        out = iface.observe(0.1 * k, frames[name])
        fired.extend((k, e.kind) for e in out.events)
        assert (out.target is None) is (name == "empty")
    # green confirmed at its 3rd frame; a single blue does not count; blue, blue, (no cube), blue
    # does (frames without the cube neither confirm nor break the streak); red after three.
    assert fired == [(2, EventKind.GUIDE), (9, EventKind.RECORD), (12, EventKind.FINISH)]
    assert iface.active_id == 2


def test_debounce_of_one_frame_and_no_frame(frames: dict[str, np.ndarray]) -> None:
    iface = _iface(debounce_frames=1)
    assert iface.observe(0.0, None).events == ()
    out = iface.observe(0.1, frames["blue"])
    assert [e.kind for e in out.events] == [EventKind.RECORD]
    assert "marker 1 (blue)" in out.events[0].detail
    assert iface.observe(0.2, frames["blue"]).events == ()


def test_roi_tracking_matches_full_frame_and_recovers(frames: dict[str, np.ndarray]) -> None:
    tracking, full = _iface(), _iface(roi_tracking=False)
    for name in ("green", "green", "blue"):
        a, b = tracking.observe(0.0, frames[name]), full.observe(0.0, frames[name])
        assert a.target is not None and b.target is not None
        assert np.allclose(a.target.position_robot, b.target.position_robot, atol=1e-6)
    # The cube jumps far out of the window: the full-frame fallback finds it.
    rng = np.random.default_rng(2)
    moved, _ = render_cube_on_floor(INTR, MOUNT, LAYOUT, 1.2, -0.5, facing_yaw(1.2, -0.5, GREEN_YAW), rng)
    out = tracking.observe(0.1, moved)
    assert out.target is not None and np.linalg.norm(out.target.position_robot - [1.2, -0.5]) < 0.03


def test_foreign_markers_are_not_the_cube() -> None:
    cfg = MarkerConfig(green_id=10, blue_id=11, red_id=12)
    iface = MarkerInterface(INTR, MOUNT, cfg)
    rng = np.random.default_rng(4)
    frame, _ = render_cube_on_floor(INTR, MOUNT, LAYOUT, 1.0, 0.0, 0.5, rng)  # a cube with ids 0/1/2
    out = iface.observe(0.0, frame)
    assert out.target is None and out.events == ()
    assert len(iface.last_detections) >= 1  # seen, but not ours


def test_bad_observations() -> None:
    iface = _iface()
    with pytest.raises(TeachingError, match="expected a uint8 image array, got list"):
        iface.observe(0.0, [[0]])
    with pytest.raises(TeachingError, match="float64"):
        iface.observe(0.0, np.zeros((480, 640)))
    with pytest.raises(CalibrationError, match="image is 320x240 but the camera calibration is for 640x480"):
        iface.observe(0.0, np.zeros((240, 320), np.uint8))
    assert iface.observe(0.0, np.zeros((480, 640, 3), np.uint8)).target is None  # BGR accepted


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"dictionary": "DICT_9X9_1"}, "DICT_4X4_50, got 'DICT_9X9_1'"),
        ({"dictionary": "cv2"}, "expected an OpenCV name"),
        ({"green_id": 50}, r"green_id: expected an id in 0\.\.49 of DICT_4X4_50, got 50"),
        ({"red_id": -1}, "red_id"),
        ({"blue_id": 0}, "three different ids"),
        ({"marker_length_m": 0.1}, "marker_length_m: expected 0 < length < cube_size_m"),
        ({"debounce_frames": 0}, "debounce_frames"),
        ({"cube_size_m": -1.0}, "cube_size_m"),
        ({"corner_refinement": "subpix"}, "CornerRefinement"),
    ],
)
def test_config_errors_name_the_key(kw: dict[str, object], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        MarkerConfig(**kw)  # type: ignore[arg-type]


def test_other_corner_refinements_work() -> None:
    rng = np.random.default_rng(9)
    frame, centre = render_cube_on_floor(INTR, MOUNT, LAYOUT, 1.0, 0.1, facing_yaw(1.0, 0.1, GREEN_YAW) + 0.2, rng)
    for method in CornerRefinement:
        out = _iface(corner_refinement=method).observe(0.0, frame)
        assert out.target is not None and out.target.position_camera is not None
        assert np.linalg.norm(out.target.position_camera - centre) < 0.04, method


def test_roi_that_cuts_the_cube_falls_back_to_full_frame() -> None:
    """The cube comes 0.3 m closer between two frames: the old window holds only its top (red)
    face. The window result must not be trusted then, or red would be chosen over the blue front."""
    rng = np.random.default_rng(0)
    far, _ = render_cube_on_floor(INTR, MOUNT, LAYOUT, 1.2, 0.0, facing_yaw(1.2, 0.0, BLUE_YAW), rng)
    near, _ = render_cube_on_floor(INTR, MOUNT, LAYOUT, 0.9, 0.0, facing_yaw(0.9, 0.0, BLUE_YAW), rng)
    iface = _iface()
    iface.observe(0.0, far)
    iface.observe(0.1, far)
    iface.observe(0.2, near)
    assert iface.last_chosen is not None and iface.last_chosen.marker_id == 1


def _oblique_red_frame(rng: np.random.Generator) -> np.ndarray:
    """The cube 0.45 m ahead, a corner towards the robot: the red top, seen from above at about
    52°, looks larger than either side face (both at about 62°)."""
    cam_from_cube = MOUNT.camera_from_base() @ base_from_cube(0.45, 0.0, facing_yaw(0.45, 0.0, GREEN_YAW) + math.pi / 4)
    return render_cube(INTR, cam_from_cube, LAYOUT, textured_background(INTR, rng), rng)


def test_oblique_red_top_face_never_counts() -> None:
    rng = np.random.default_rng(5)
    iface = _iface()
    frame = _oblique_red_frame(rng)
    dets = iface.detect(frame)
    largest = iface.largest_face(dets)
    assert largest is not None and largest.marker_id == 2  # the old largest-face rule picked red
    assert math.degrees(largest.view_angle) > iface.config.max_face_angle_deg
    assert iface.choose(dets) is None
    out = iface.observe(0.0, frame)
    assert out.target is not None  # the cube is still followed
    assert np.linalg.norm(out.target.position_robot - [0.45, 0.0]) < 0.05


def test_oblique_red_face_does_not_end_a_recording(frames: dict[str, np.ndarray]) -> None:
    from virtual_borders.core.geometry import Pose2D
    from virtual_borders.teaching.events import TeachingState
    from virtual_borders.teaching.session import TeachingSession

    rng = np.random.default_rng(6)
    session = TeachingSession(_iface(), MOUNT)
    pose = Pose2D(1.0, 1.0, 0.0)
    t = 0.0
    for _ in range(3):
        session.step(t, pose, frames["blue"])
        t += 0.1
    assert session.state is TeachingState.RECORD
    for _ in range(10):  # far more than the debounce
        session.step(t, pose, _oblique_red_frame(rng))
        t += 0.1
    assert session.state is TeachingState.RECORD and session.outcome is None
    for _ in range(3):  # the red face shown squarely still finishes
        session.step(t, pose, frames["red"])
        t += 0.1
    assert session.state is not TeachingState.RECORD


def test_face_angle_limit_is_validated() -> None:
    with pytest.raises(ConfigError, match="max_face_angle_deg"):
        MarkerConfig(max_face_angle_deg=95.0)


def _face(iface: MarkerInterface, marker_id: int, centre_base: np.ndarray, normal_base: np.ndarray,
          area: float) -> object:
    """A detection of a face at ``centre_base`` with outward ``normal_base`` (base_link)."""
    from virtual_borders.interfaces.markers import MarkerDetection, _SquareModel

    cam_from_base = MOUNT.camera_from_base()
    z = cam_from_base[:3, :3] @ (normal_base / np.linalg.norm(normal_base))
    x = np.cross([0.0, 1.0, 0.0], z) if abs(z[1]) < 0.9 else np.cross([1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    rot = np.column_stack([x, np.cross(z, x), z])
    rvec, _ = cv2.Rodrigues(rot)
    tvec = cam_from_base[:3, :3] @ centre_base + cam_from_base[:3, 3]
    half = iface.config.marker_length_m / 2
    square = np.array([[-half, half, 0], [half, half, 0], [half, -half, 0], [-half, -half, 0]], dtype=float)
    model = _SquareModel(square, INTR.matrix, INTR.dist_coeffs)
    return MarkerDetection(marker_id, np.zeros((4, 2)), rvec.reshape(3), tvec, area, z, model)


def test_top_face_of_a_cube_carried_close_below_the_camera_never_counts() -> None:
    """Carried 0.3 m below the camera and 0.25 m ahead of it, the cube's blue front faces the robot
    and its red top faces up; seen from above at about 50°, the top is as square to the camera
    as the front and looked larger: before, red counted and ended the recording."""
    iface = _iface()
    cam = MOUNT.base_from_camera()[:3, 3]
    centre = cam + np.array([0.25, 0.0, -0.30])
    front = _face(iface, 1, centre - np.array([0.05, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0]), 4500.0)
    top = _face(iface, 2, centre + np.array([0.0, 0.0, 0.05]), np.array([0.0, 0.0, 1.0]), 4600.0)
    limit = iface.config.max_face_angle_deg
    assert math.degrees(top.view_angle) < limit < math.degrees(front.view_angle)  # type: ignore[attr-defined]
    assert iface.choose([front, top]) is None  # type: ignore[list-item]
    # The front shown a little more squarely counts; the top still never does.
    front_ok = _face(iface, 1, centre - np.array([0.05, 0.0, 0.0]), np.array([-1.0, 0.0, 0.35]), 4500.0)
    chosen = iface.choose([front_ok, top])  # type: ignore[list-item]
    assert chosen is not None and chosen.marker_id == 1


def test_face_tilt_limit_is_validated() -> None:
    with pytest.raises(ConfigError, match="max_face_tilt_deg"):
        MarkerConfig(max_face_tilt_deg=0.0)


def test_reprojection_error_and_normal_are_the_poses_own() -> None:
    """The detection's derived figures (computed once, the error only when asked for) are those
    of its pose: the error reprojects the square through the camera, the normal is the
    rotation's z axis, and neither can be changed through the detection."""
    img = np.asarray(cv2.imread(str(DATA / "singlemarkersoriginal.jpg")), dtype=np.uint8)
    iface = _iface(dictionary="DICT_6X6_250", green_id=40, blue_id=98, red_id=62)
    for d in iface.detect(img):
        obj = np.array([[-1, 1, 0], [1, 1, 0], [1, -1, 0], [-1, -1, 0]]) * (iface.config.marker_length_m / 2)
        proj, _ = cv2.projectPoints(obj, d.rvec, d.tvec, INTR.matrix, INTR.dist_coeffs)
        want = float(np.sqrt(np.mean(np.sum((proj.reshape(4, 2) - d.corners) ** 2, axis=1))))
        assert d.reprojection_error == pytest.approx(want, rel=1e-12)
        assert np.allclose(d.normal, cv2.Rodrigues(d.rvec)[0][:, 2])
        with pytest.raises(ValueError):
            d.normal[0] = 0.0


def test_an_area_tie_is_broken_by_the_smaller_reprojection_error() -> None:
    import dataclasses

    img = np.asarray(cv2.imread(str(DATA / "singlemarkersoriginal.jpg")), dtype=np.uint8)
    iface = _iface(dictionary="DICT_6X6_250", green_id=40, blue_id=98, red_id=62)
    faces = iface.cube_faces(iface.detect(img))
    assert len(faces) == 3
    # All three the same size; their poses nudged so that their errors differ.
    area = max(d.area_px for d in faces)
    tied = [dataclasses.replace(d, area_px=area, rvec=d.rvec + 0.01 * k) for k, d in enumerate(faces)]
    best = min(tied, key=lambda d: d.reprojection_error)
    assert len({round(d.reprojection_error, 9) for d in tied}) == 3
    assert iface.largest_face(tied) is best
    assert iface.largest_face(list(reversed(tied))) is best
    # Without a tie the largest wins, whatever its error.
    bigger = dataclasses.replace(tied[0], area_px=area + 1.0)
    assert iface.largest_face([*tied[1:], bigger]) is bigger
