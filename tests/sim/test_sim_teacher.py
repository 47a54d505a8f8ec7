"""The simulated teacher, driven by an ideal follower instead of the full simulation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from virtual_borders.core.border import KeepOffSide
from virtual_borders.core.geometry import Pose2D, point_in_polygon, point_segment_distances, wrap_angle
from virtual_borders.errors import ConfigError
from virtual_borders.interfaces.cube import cube_face_markers
from virtual_borders.interfaces.markers import MarkerConfig
from virtual_borders.sim.camera import SimCameraConfig, cube_model_from_layout
from virtual_borders.sim.teacher import (
    Colour,
    Teacher,
    TeacherConfig,
    TeacherOutput,
    TeacherPhase,
    TeacherStyle,
    ViewCone,
    make_teacher,
)

CUBE = cube_model_from_layout(cube_face_markers())
MC = MarkerConfig()
IDS = {Colour.GREEN: MC.green_id, Colour.BLUE: MC.blue_id, Colour.RED: MC.red_id}
VIEW = ViewCone.from_camera(SimCameraConfig(), CUBE.size_m, 7.0, 2.2)
SQUARE = np.array([[2.0, 1.0], [3.2, 1.0], [3.2, 2.0], [2.0, 2.0]])


def _follow(
    teacher: Teacher, start: Pose2D, seconds: float, stop: float = 0.5, seen_only: bool = False
) -> list[tuple[float, Pose2D, TeacherOutput]]:
    """A robot that turns towards the cube and drives to ``stop`` metres short of it; like the
    teaching's controller in Keep Off, it backs away from a red cube nearer than 0.55 m.
    ``seen_only``: it reacts only to a cube inside the camera's view (``VIEW``)."""
    pose = start
    out = []
    dt = 1 / 15
    for k in range(round(seconds / dt)):
        t = k * dt
        shown = teacher.update(t, pose)
        out.append((t, pose, shown))
        if shown.cube is None:
            continue
        at = np.array([shown.cube.x, shown.cube.y])
        if seen_only and not np.allclose(VIEW.clamp(pose, at), at, atol=0.02):
            continue
        dx, dy = shown.cube.x - pose.x, shown.cube.y - pose.y
        bearing = wrap_angle(math.atan2(dy, dx) - pose.theta)
        rng = math.hypot(dx, dy)
        # A deadband of 2 cm, as a real controller has: the cube's wander does not creep it on.
        v = min(0.3, 0.8 * max(0.0, rng - stop - 0.02)) * max(0.0, 1 - abs(bearing) / 1.0)
        if shown.colour is Colour.RED and rng < 0.55:
            v = -min(0.1, 0.8 * (0.55 - rng))
        w = max(-1.5, min(1.5, 2.0 * bearing))
        th = pose.theta + w * dt
        pose = Pose2D(pose.x + v * dt * math.cos(th), pose.y + v * dt * math.sin(th), th)
    return out


@pytest.mark.parametrize("side", [KeepOffSide.INSIDE, KeepOffSide.OUTSIDE])
def test_teacher_walks_the_phases_and_shows_the_side(side: KeepOffSide) -> None:
    teacher = make_teacher(TeacherConfig(), SQUARE, side, CUBE, IDS, VIEW, np.random.default_rng(1))
    log = _follow(teacher, Pose2D(1.0, 1.0, 0.0), 90.0)
    # The phases in order (FINISH may end at once when the cube already lies on the right side).
    assert [what.split(":")[0] for _, what in teacher.log] == ["record", "finish", "hold"]
    assert log[-1][2].phase is TeacherPhase.HOLD
    colours = {p.phase: p.colour for _, _, p in log}
    assert colours[TeacherPhase.LEAD] is Colour.GREEN
    assert colours[TeacherPhase.RECORD] is Colour.BLUE
    assert colours[TeacherPhase.HOLD] is Colour.RED
    point = teacher.keep_off_point
    assert point is not None
    assert point_in_polygon(point, SQUARE) == (side is KeepOffSide.INSIDE)
    # The follower went round: it passed near every corner.
    path = np.array([[pose.x, pose.y] for _, pose, _ in log])
    for corner in SQUARE:
        assert np.hypot(*(path - corner).T).min() < 0.1


def test_cube_stays_in_view_and_faces_the_robot() -> None:
    teacher = make_teacher(TeacherConfig(), SQUARE, KeepOffSide.INSIDE, CUBE, IDS, VIEW, np.random.default_rng(2))
    for _, pose, shown in _follow(teacher, Pose2D(1.0, 1.5, -0.5), 60.0):
        cube = shown.cube
        assert cube is not None
        rel = pose.inverse().transform_points(np.array([[cube.x, cube.y]]))[0]
        # Within the view cone (the cube wanders by its placement noise on top).
        assert abs(math.atan2(rel[1], rel[0])) < VIEW.half_angle_rad + 0.1
        assert np.hypot(*rel) > VIEW.min_range_m - 0.08
        # The face of the shown colour points at the robot, up to the face-angle noise.
        face = next(
            f
            for f in CUBE.faces
            if f.marker_id == IDS[shown.colour]
            and (cube.matrix @ f.normal)[2] < 0.5
            and (cube.matrix @ f.normal) @ np.array([pose.x - cube.x, pose.y - cube.y, 0.0]) > 0
        )
        n = cube.matrix @ face.normal
        to_robot = math.atan2(pose.y - cube.y, pose.x - cube.x)
        assert abs(wrap_angle(math.atan2(n[1], n[0]) - to_robot)) < math.radians(35)
        assert cube.z == pytest.approx(0.05)


def test_hidden_cube_and_cancel() -> None:
    cfg = TeacherConfig(hide_at_s=5.0, hide_for_s=2.0)
    teacher = make_teacher(cfg, SQUARE, KeepOffSide.INSIDE, CUBE, IDS, VIEW, np.random.default_rng(3), cancel_at_s=20.0)
    log = _follow(teacher, Pose2D(1.0, 1.0, 0.0), 25.0)
    hidden = [t for t, _, s in log if s.cube is None]
    assert hidden and min(hidden) >= 5.0 - 1e-9 and max(hidden) < 7.0
    after = [s for t, _, s in log if t >= 20.0]
    assert all(s.phase is TeacherPhase.CANCELLED and s.colour is Colour.GREEN for s in after)
    cubes = [s.cube for s in after if s.cube is not None]
    assert len(cubes) == len(after)
    positions = {(round(c.x, 9), round(c.y, 9)) for c in cubes}
    assert len(positions) == 1  # put down and left alone


def test_view_cone_clamp() -> None:
    robot = Pose2D(1.0, 1.0, math.pi / 2)
    inside = np.array([1.0, 2.0])
    assert np.allclose(VIEW.clamp(robot, inside), inside)
    behind = VIEW.clamp(robot, np.array([1.0, 0.0]))
    rel = robot.inverse().transform_points(behind.reshape(1, 2))[0]
    assert abs(math.atan2(rel[1], rel[0])) == pytest.approx(VIEW.half_angle_rad)
    near = VIEW.clamp(robot, np.array([1.0, 1.1]))
    assert np.hypot(*(near - robot.xy)) == pytest.approx(VIEW.min_range_m)


# ----------------------------------------------------------------------------- WALK style

L_SHAPE = np.array([[1.5, 0.8], [3.5, 0.8], [3.5, 1.6], [2.5, 1.6], [2.5, 2.6], [1.5, 2.6]])


def _walk(border: np.ndarray, seed: int, side: KeepOffSide = KeepOffSide.INSIDE, **kw: object) -> Teacher:
    cfg = TeacherConfig(style=TeacherStyle.WALK, **kw)  # type: ignore[arg-type]
    return make_teacher(cfg, border, side, CUBE, IDS, VIEW, np.random.default_rng(seed))


@pytest.mark.parametrize("border", [SQUARE, L_SHAPE], ids=["square", "L"])
def test_walk_teacher_walks_the_line_and_finishes(border: np.ndarray) -> None:
    teacher = _walk(border, 4)
    log = _follow(teacher, Pose2D(border[0, 0] - 1.0, border[0, 1], 0.0), 150.0)
    # It does not get stuck waiting for a robot that cuts the corners: red, then the side shown.
    assert [what.split(":")[0] for _, what in teacher.log] == ["record", "finish", "hold"]
    record = [(pose, s.cube) for _, pose, s in log if s.phase is TeacherPhase.RECORD and s.cube is not None]
    cubes = np.array([[c.x, c.y] for _, c in record])
    # The cube is carried on the border line (up to the placement noise, 1.5 cm sigma)...
    assert point_segment_distances(cubes, border).max() < 0.08
    # ... all the way round: near every corner.
    for corner in border:
        assert np.hypot(*(cubes - corner).T).min() < 0.05
    # ... and never far ahead of the robot: the person waits while it lags.
    gaps = np.array([math.hypot(c.x - pose.x, c.y - pose.y) for pose, c in record])
    assert gaps.max() < teacher.config.lead_m + 0.1
    # The follower cuts the corners: the walker's robot passes inside them, unlike the guide's.
    path = np.array([[pose.x, pose.y] for _, pose, _ in log])
    assert float(np.hypot(*(path - border[1]).T).min()) > 0.1
    guide = make_teacher(TeacherConfig(), border, KeepOffSide.INSIDE, CUBE, IDS, VIEW, np.random.default_rng(4))
    glog = _follow(guide, Pose2D(border[0, 0] - 1.0, border[0, 1], 0.0), 150.0)
    gpath = np.array([[pose.x, pose.y] for _, pose, _ in glog])
    assert float(np.hypot(*(gpath - border[1]).T).min()) < 0.1


def test_walk_teacher_waits_for_a_robot_that_stands_still() -> None:
    teacher = _walk(SQUARE, 5)
    # Let the follower be led to the start and begin recording, then freeze it.
    log = _follow(teacher, Pose2D(1.0, 1.0, 0.0), 12.0)
    assert log[-1][2].phase is TeacherPhase.RECORD
    pose = log[-1][1]
    s_frozen = teacher._s_cube
    assert s_frozen is not None
    cubes = []
    for k in range(300):
        shown = teacher.update(12.0 + k / 15, pose)
        assert shown.cube is not None
        cubes.append(math.hypot(shown.cube.x - pose.x, shown.cube.y - pose.y))
    assert teacher.phase is TeacherPhase.RECORD
    # The person waits within the lead distance; once the robot has stood still for
    # stall_wait_s, walks on a little (no deadlock) but never runs away from it.
    wait = round(teacher.config.stall_wait_s * 15) - 16
    assert max(cubes[:wait]) < teacher.config.lead_m + 0.06
    assert max(cubes) > teacher.config.lead_m + 0.1
    assert max(cubes) < teacher.config.lead_m + 0.5 + 0.06
    # 0.5 m along the border per stall_wait_s of stillness, never farther than lead + 0.5 m away.
    stalls = math.floor(300 / 15 / teacher.config.stall_wait_s)
    assert teacher._s_cube is not None and teacher._s_cube < s_frozen + 0.5 * stalls + 0.3


def test_walk_teacher_keeps_the_cube_off_obstacles() -> None:
    # A "cupboard" across the border's first corner: the person cannot put the cube in it.
    def free_at(p: np.ndarray) -> bool:
        return not (3.0 <= p[0] <= 3.5 and 0.8 <= p[1] <= 1.3)

    def deep_inside(x: float, y: float) -> bool:
        # Deeper than the placement noise (1.5 cm sigma) can carry a cube held outside.
        return 3.03 <= x <= 3.47 and 0.83 <= y <= 1.27

    cfg = TeacherConfig(style=TeacherStyle.WALK)
    for blocked, expect_inside in ((None, True), (free_at, False)):
        teacher = make_teacher(cfg, SQUARE, KeepOffSide.INSIDE, CUBE, IDS, VIEW, np.random.default_rng(6),
                               free_at=blocked)
        log = _follow(teacher, Pose2D(1.0, 1.0, 0.0), 60.0)
        cubes = [s.cube for _, _, s in log if s.cube is not None]
        assert any(deep_inside(c.x, c.y) for c in cubes) is expect_inside


@pytest.mark.parametrize("style", list(TeacherStyle))
def test_the_side_is_shown_on_free_floor(style: TeacherStyle) -> None:
    """Red shown past the border's start, the keep-off point behind the robot: the person
    carries the cube round towards it, held in the robot's view. Where that view ends in a desk
    the cube stays on the floor in front of it. Before, a guide carried it into the desk, which
    hid it from the robot for good (and a stale sighting became the keep-off point)."""
    def free_at(p: np.ndarray) -> bool:
        return not (p[0] <= 2.4 and p[1] >= 2.5)  # a desk up and to the left of the robot

    teacher = make_teacher(TeacherConfig(style=style), SQUARE, KeepOffSide.INSIDE, CUBE, IDS, VIEW,
                           np.random.default_rng(3), free_at=free_at)
    robot = Pose2D(2.0, 2.0, math.radians(120.0))  # on the start corner, facing the hold
    teacher.update(0.0, robot)
    teacher._set_phase(0.0, TeacherPhase.FINISH)
    teacher._keep_off_point = np.array([2.6, 1.5])  # inside the square, behind the robot
    teacher._pos = np.array([1.8, 2.4])
    for k in range(1, 150):  # 10 s, the robot standing (it does not see the cube)
        shown = teacher.update(k / 15, robot)
        assert shown.cube is not None
        assert free_at(np.array([shown.cube.x, shown.cube.y]) + np.array([0.0, 0.5 * CUBE.size_m]))


@pytest.mark.parametrize("robot", [(3.4, 1.8), (3.38, 1.75)])
def test_in_a_small_area_around_the_robot_the_side_is_shown_deep_inside(robot: tuple[float, float]) -> None:
    """A 0.8 m square: the follower ends the recording in its middle. The person puts the cube
    as deep in as the area allows, the robot backing away as the person comes, not a hand's
    breadth off its bumper: there, 0.13 m in, the learned border's few centimetres of error left
    it closer than the side margin and the teaching failed (2 of 9 such trials)."""
    square = np.array([[3.0, 1.4], [3.8, 1.4], [3.8, 2.2], [3.0, 2.2]])
    clear = []
    for seed in range(20):
        teacher = make_teacher(TeacherConfig(style=TeacherStyle.WALK), square, KeepOffSide.INSIDE, CUBE, IDS, VIEW,
                               np.random.default_rng(seed), robot_keep_off_m=0.55)
        teacher.update(0.0, Pose2D(*robot, 0.0))
        point = teacher._choose_keep_off_point(np.array(robot))
        assert point_in_polygon(point, square)
        clear.append(float(point_segment_distances(point.reshape(1, 2), square)[0]))
    assert min(clear) >= 0.25


def test_the_side_is_shown_where_the_robot_sees_the_cube_past_a_pillar() -> None:
    """A 1.2 m square round a pillar (0.4 m across, in its middle), the robot at the square's
    left edge. Every point half a metre in is on the pillar, and the standable ones nearest the
    cube lie behind it: shown there, the cube stayed hidden and the teaching failed. The person
    puts the cube where the robot's camera has a clear line of sight to it."""
    square = np.array([[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]])
    pillar = (-0.2, 0.2)
    robot = np.array([-0.42, -0.19])

    def free_at(p: np.ndarray) -> bool:
        return not (pillar[0] <= p[0] <= pillar[1] and pillar[0] <= p[1] <= pillar[1])

    def behind(p: np.ndarray) -> bool:  # the pillar's shadow from the robot, on the floor
        d = p - robot
        along = float(np.clip(np.dot(-robot, d) / max(float(np.dot(d, d)), 1e-12), 0.0, 1.0))
        return float(np.hypot(*(robot + along * d))) < 0.25 and float(np.hypot(*d)) > float(np.hypot(*robot))

    def sees(at: np.ndarray, points: np.ndarray) -> np.ndarray:
        assert np.allclose(at, robot)
        return np.array([not behind(p) for p in np.asarray(points).reshape(-1, 2)])

    for seed in range(10):
        teacher = make_teacher(TeacherConfig(style=TeacherStyle.WALK), square, KeepOffSide.INSIDE, CUBE, IDS, VIEW,
                               np.random.default_rng(seed), free_at=free_at, sees=sees)
        teacher.update(0.0, Pose2D(float(robot[0]), float(robot[1]), 0.0))
        teacher._pos = np.array([0.3, -0.45])  # the cube ended on the far side of the pillar
        point = teacher._choose_keep_off_point(robot)
        assert point_in_polygon(point, square) and free_at(point)
        assert not behind(point)
        assert float(point_segment_distances(point.reshape(1, 2), square)[0]) >= 0.2


def test_a_guide_holds_the_cube_on_the_floor_past_a_corner_by_a_wall() -> None:
    """A wall 0.15 m past the square's second corner: the hold past that corner (0.5 m) would be
    inside it, where the camera never sees the cube. The guide holds it at the wall instead, the
    robot stops short, and once it has stood still the person swings the cube round from there:
    the teaching goes on to the end."""
    def free_at(p: np.ndarray) -> bool:
        return bool(p[0] < 3.35)

    teacher = make_teacher(TeacherConfig(style=TeacherStyle.GUIDE), SQUARE, KeepOffSide.INSIDE, CUBE, IDS, VIEW,
                           np.random.default_rng(5), free_at=free_at)
    log = _follow(teacher, Pose2D(1.0, 1.0, 0.0), 150.0)
    assert [what.split(":")[0] for _, what in teacher.log] == ["record", "finish", "hold"]
    cubes = np.array([[s.cube.x, s.cube.y] for _, _, s in log if s.cube is not None])
    assert cubes[:, 0].max() < 3.35 - 0.5 * CUBE.size_m + 0.05  # up to the placement noise


def test_a_walker_shows_blue_on_the_line_when_the_robot_stopped_short_of_the_start() -> None:
    """The robot stands 0.3 m short of the start (a small area, furniture) and does not come
    closer. The person carries the cube round the start itself onto the first edge and shows
    blue there: before, round the robot, blue began 0.3 m inside the border, off the line."""
    teacher = make_teacher(TeacherConfig(style=TeacherStyle.WALK), SQUARE, KeepOffSide.INSIDE, CUBE, IDS, VIEW,
                           np.random.default_rng(6))
    robot = Pose2D(2.0, 0.7, math.pi / 2)  # facing the start (2, 1) from below; the first edge runs +x
    first_blue = None
    for k in range(15 * 30):
        shown = teacher.update(k / 15, robot)
        if shown.cube is not None:  # it turns on the spot after the cube
            robot = Pose2D(robot.x, robot.y, math.atan2(shown.cube.y - robot.y, shown.cube.x - robot.x))
        if shown.phase is TeacherPhase.RECORD and shown.cube is not None:
            first_blue = np.array([shown.cube.x, shown.cube.y])
            break
    assert first_blue is not None
    assert float(point_segment_distances(first_blue.reshape(1, 2), SQUARE)[0]) < 0.06


def test_first_placement_is_on_free_floor() -> None:
    # The robot faces a wall 0.5 m ahead: the cube is not put inside it.
    def free_at(p: np.ndarray) -> bool:
        return bool(p[0] < 1.5)

    for style in TeacherStyle:
        teacher = make_teacher(TeacherConfig(style=style), SQUARE, KeepOffSide.INSIDE, CUBE, IDS, VIEW,
                          np.random.default_rng(7), free_at=free_at)
        shown = teacher.update(0.0, Pose2D(1.0, 1.5, 0.0))
        assert shown.cube is not None and shown.cube.x < 1.5 - 0.04


def test_style_is_validated_and_guide_is_the_default() -> None:
    assert TeacherConfig().style is TeacherStyle.GUIDE
    with pytest.raises(ConfigError, match=r"teacher\.style"):
        TeacherConfig(style="walk")  # type: ignore[arg-type]


@pytest.mark.parametrize("style", [TeacherStyle.WALK, TeacherStyle.GUIDE])
def test_at_a_start_by_a_wall_the_cube_is_swung_round_the_free_side(style: TeacherStyle) -> None:
    """The start lies 0.3 m from a wall and the robot arrives there nearly facing away from the
    first edge. The shorter way round the robot runs through the wall: held at the robot's side
    by it, the cube never came into the robot's view and the two waited on each other until the
    time limit (a strip along a wall, 2 of 6 trials). The person goes round the free side."""
    def free_at(p: np.ndarray) -> bool:
        return bool(p[1] > 0.7)

    teacher = make_teacher(TeacherConfig(style=style), SQUARE, KeepOffSide.INSIDE, CUBE, IDS, VIEW,
                           np.random.default_rng(4), free_at=free_at)
    log = _follow(teacher, Pose2D(3.0, 1.35, math.radians(200.0)), 150.0, seen_only=True)
    assert [what.split(":")[0] for _, what in teacher.log] == ["record", "finish", "hold"]
    cubes = np.array([[s.cube.x, s.cube.y] for _, _, s in log if s.cube is not None])
    assert cubes[:, 1].min() > 0.7
