"""Keep-off geometry on hand-computed cases, the paper's formula included."""

from __future__ import annotations

import math

import numpy as np
import pytest

from virtual_borders.core.border import KeepOffSide
from virtual_borders.core.camera import CameraMount
from virtual_borders.core.geometry import Pose2D
from virtual_borders.teaching.config import KeepOffMethod
from virtual_borders.teaching.keepoff import (
    KeepOffObservation,
    keep_off_point,
    keep_off_point_exact,
    keep_off_point_paper,
    keep_off_side,
)


def test_paper_formula_3_4_5() -> None:
    # |RC| = 0.3, |CP| = 0.5 -> d = 0.4, heading +y from R = (1, 2).
    p = keep_off_point_paper(Pose2D(1.0, 2.0, math.pi / 2), camera_height=0.3, distance=0.5)
    assert p == pytest.approx([1.0, 2.4])


def test_paper_formula_diagonal() -> None:
    h, d = 0.45, 1.2
    cp = math.hypot(h, d)
    p = keep_off_point_paper(Pose2D(-1.0, 0.5, math.radians(135)), h, cp)
    assert p == pytest.approx([-1.0 - d / math.sqrt(2), 0.5 + d / math.sqrt(2)])


def test_paper_formula_marker_closer_than_camera_height() -> None:
    assert keep_off_point_paper(Pose2D(3.0, 4.0, 1.0), 0.45, 0.3) == pytest.approx([3.0, 4.0])


def test_exact_point_through_robot_pose() -> None:
    p = keep_off_point_exact(Pose2D(1.0, 1.0, math.pi / 2), [1.0, 0.5])
    assert p == pytest.approx([0.5, 2.0])


def test_methods_differ_when_robot_is_not_facing_the_marker() -> None:
    mount = CameraMount(z=0.45)
    robot = Pose2D(0.0, 0.0, 0.0)
    target = np.array([0.0, 1.0])  # 1 m to the left: the robot has not turned yet
    obs = KeepOffObservation(0.0, robot, target, math.hypot(1.0, 0.45))
    exact = keep_off_point(KeepOffMethod.EXACT, obs, robot, mount)
    paper = keep_off_point(KeepOffMethod.PAPER, obs, robot, mount)
    assert exact == pytest.approx([0.0, 1.0])
    assert paper == pytest.approx([1.0, 0.0])  # along the heading: why the robot must turn first
    turned = Pose2D(0.0, 0.0, math.pi / 2)
    assert keep_off_point(KeepOffMethod.PAPER, obs, turned, mount) == pytest.approx([0.0, 1.0])


def test_side_by_point_in_polygon() -> None:
    square = np.array([[0, 0], [2, 0], [2, 2], [0, 2.0]])
    assert keep_off_side([1.0, 1.0], square) is KeepOffSide.INSIDE
    assert keep_off_side([3.0, 1.0], square) is KeepOffSide.OUTSIDE
