"""The pose recorder: thinning, composition of map_from_odom with odom_from_base, staleness."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from virtual_borders.core.geometry import Pose2D
from virtual_borders.teaching.recorder import PointTrail, PoseRecorder, StampedPose, compose_stamped


def test_standing_still_adds_one_pose() -> None:
    rec = PoseRecorder(0.0125)
    for k in range(1000):
        rec.add(0.033 * k, Pose2D(1.0, 2.0, 0.3))
    assert len(rec) == 1
    assert rec.path.tolist() == [[1.0, 2.0]]


def test_keeps_poses_half_a_cell_apart() -> None:
    rec = PoseRecorder(0.0125)
    xs = np.linspace(0.0, 1.0, 1001)  # 1 mm steps
    for k, x in enumerate(xs):
        rec.add(0.01 * k, Pose2D(float(x), 0.0, 0.0))
    steps = np.diff(rec.path[:, 0])
    assert np.all(steps > 0.0125) and np.all(steps < 0.0125 + 0.0011)
    assert len(rec) == pytest.approx(1.0 / 0.0135, abs=3)
    assert np.all(np.diff(rec.times) > 0)


def test_force_keeps_the_last_pose() -> None:
    rec = PoseRecorder(0.1)
    rec.add(0.0, Pose2D())
    assert not rec.add(1.0, Pose2D(0.05, 0.0))
    assert rec.add(1.0, Pose2D(0.05, 0.0), force=True)
    assert len(rec) == 2


def test_out_of_order_and_non_finite_are_dropped() -> None:
    trail = PointTrail(0.01)
    assert trail.add(1.0, [0.0, 0.0])
    assert not trail.add(0.5, [1.0, 0.0])
    assert not trail.add(2.0, [math.nan, 0.0])
    assert len(trail) == 1


def test_composes_map_from_odom_with_odom_from_base() -> None:
    map_from_odom = StampedPose(Pose2D(1.0, 0.0, math.pi / 2), 10.0)
    odom_from_base = StampedPose(Pose2D(2.0, 0.0, 0.0), 10.2)
    got = compose_stamped(map_from_odom, odom_from_base)
    assert got is not None
    assert got.t == 10.2
    assert (got.pose.x, got.pose.y) == pytest.approx((1.0, 2.0))
    assert got.pose.theta == pytest.approx(math.pi / 2)
    rec = PoseRecorder(0.01)
    assert rec.add_transforms(map_from_odom, odom_from_base)
    assert rec.path[0] == pytest.approx([1.0, 2.0])
    assert rec.poses[0].theta == pytest.approx(math.pi / 2)


def test_stale_localization_is_not_recorded() -> None:
    rec = PoseRecorder(0.01)
    stale = StampedPose(Pose2D(), 0.0)
    assert compose_stamped(stale, StampedPose(Pose2D(1.0, 0.0), 5.0), max_age_s=1.0) is None
    assert not rec.add_transforms(stale, StampedPose(Pose2D(1.0, 0.0), 5.0))
    assert len(rec) == 0


def test_newest_first_walks_back_along_the_trail_by_length_and_spacing() -> None:
    trail = PointTrail(0.0)
    for k in range(101):  # 1 m along x, a point every centimetre
        trail.add(float(k), (0.01 * k, 0.0))
    back = trail.newest_first(0.5, 0.1)
    assert back[0] == (1.0, 0.0)  # the newest first
    xs = [p[0] for p in back]
    assert all(a > b for a, b in itertools.pairwise(xs))
    assert min(xs) >= 0.5 - 1e-9  # no farther back than half a metre of trail
    assert all(a - b >= 0.1 - 1e-9 for a, b in itertools.pairwise(xs))
    assert len(back) == 6
