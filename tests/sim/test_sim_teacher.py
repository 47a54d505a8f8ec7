"""The simulated teacher, driven by an ideal follower instead of the full simulation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from virtual_borders.core.border import KeepOffSide
from virtual_borders.core.geometry import Pose2D, point_in_polygon, wrap_angle
from virtual_borders.interfaces.cube import cube_face_markers
from virtual_borders.interfaces.markers import MarkerConfig
from virtual_borders.sim.camera import SimCameraConfig, cube_model_from_layout
from virtual_borders.sim.teacher import Colour, Teacher, TeacherConfig, TeacherOutput, TeacherPhase, ViewCone

CUBE = cube_model_from_layout(cube_face_markers())
MC = MarkerConfig()
IDS = {Colour.GREEN: MC.green_id, Colour.BLUE: MC.blue_id, Colour.RED: MC.red_id}
VIEW = ViewCone.from_camera(SimCameraConfig(), CUBE.size_m, 7.0, 2.2)
SQUARE = np.array([[2.0, 1.0], [3.2, 1.0], [3.2, 2.0], [2.0, 2.0]])


def _follow(
    teacher: Teacher, start: Pose2D, seconds: float, stop: float = 0.5
) -> list[tuple[float, Pose2D, TeacherOutput]]:
    """A robot that turns towards the cube and drives to ``stop`` metres short of it."""
    pose = start
    out = []
    dt = 1 / 15
    for k in range(round(seconds / dt)):
        t = k * dt
        shown = teacher.update(t, pose)
        out.append((t, pose, shown))
        if shown.cube is None:
            continue
        dx, dy = shown.cube.x - pose.x, shown.cube.y - pose.y
        bearing = wrap_angle(math.atan2(dy, dx) - pose.theta)
        rng = math.hypot(dx, dy)
        v = min(0.3, 0.8 * max(0.0, rng - stop)) * max(0.0, 1 - abs(bearing) / 1.0)
        w = max(-1.5, min(1.5, 2.0 * bearing))
        th = pose.theta + w * dt
        pose = Pose2D(pose.x + v * dt * math.cos(th), pose.y + v * dt * math.sin(th), th)
    return out


@pytest.mark.parametrize("side", [KeepOffSide.INSIDE, KeepOffSide.OUTSIDE])
def test_teacher_walks_the_phases_and_shows_the_side(side: KeepOffSide) -> None:
    teacher = Teacher(TeacherConfig(), SQUARE, side, CUBE, IDS, VIEW, np.random.default_rng(1))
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
    teacher = Teacher(TeacherConfig(), SQUARE, KeepOffSide.INSIDE, CUBE, IDS, VIEW, np.random.default_rng(2))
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
    teacher = Teacher(cfg, SQUARE, KeepOffSide.INSIDE, CUBE, IDS, VIEW, np.random.default_rng(3), cancel_at_s=20.0)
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
