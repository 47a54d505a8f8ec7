"""The pose seam: amcl_pose carried forward with odometry (message-free, no ROS needed)."""

from __future__ import annotations

import math

import pytest

from virtual_borders.core.geometry import Pose2D
from virtual_borders.ros2.pose import AmclOdomPose


def odom_track(t: float) -> Pose2D:
    """odom_from_base of a robot turning on a circle (1 rad/s, 0.2 m/s)."""
    th = 1.0 * t
    return Pose2D(0.2 * math.sin(th), 0.2 * (1 - math.cos(th)), th)


def close(a: Pose2D, b: Pose2D, tol: float = 1e-9) -> bool:
    return abs(a.x - b.x) < tol and abs(a.y - b.y) < tol and abs(math.remainder(a.theta - b.theta, math.tau)) < tol


def test_pose_is_the_correction_composed_with_odometry() -> None:
    src = AmclOdomPose()
    map_from_odom = Pose2D(1.5, -0.7, 0.4)
    for k in range(11):
        t = 0.1 * k
        src.on_odom(t, odom_track(t), arrival_s=t)
    # amcl at an odom stamp: map_from_base = correction ∘ odom(t).
    src.on_amcl(0.5, map_from_odom.compose(odom_track(0.5)), arrival_s=1.0)
    for k in range(11, 30):
        t = 0.1 * k
        src.on_odom(t, odom_track(t), arrival_s=t)
    pose, why = src.pose_at(2.9, max_age_s=0.5)
    assert why == "" and pose is not None
    assert close(pose, map_from_odom.compose(odom_track(2.9)))


def test_amcl_between_odom_samples_is_interpolated() -> None:
    src = AmclOdomPose()
    src.on_odom(0.0, Pose2D(0.0, 0.0, 0.0), 0.0)
    src.on_odom(1.0, Pose2D(1.0, 0.0, 0.2), 1.0)
    src.on_amcl(0.5, Pose2D(10.0, 5.0, 0.1), 1.0)  # base at odom (0.5, 0, 0.1)
    assert src.map_from_odom is not None
    assert close(src.map_from_odom.compose(Pose2D(0.5, 0.0, 0.1)), Pose2D(10.0, 5.0, 0.1), 1e-9)


def test_amcl_ahead_of_odometry_waits_for_it() -> None:
    src = AmclOdomPose()
    src.on_odom(0.0, Pose2D(0.0, 0.0, 0.0), 0.0)
    src.on_amcl(0.2, Pose2D(3.0, 0.0, 0.0), 0.2)  # no odom at 0.2 yet
    assert src.map_from_odom is None
    assert src.pose_at(0.2, 1.0) == (None, "no amcl_pose yet")
    src.on_odom(0.2, Pose2D(0.4, 0.0, 0.0), 0.2)
    pose, _ = src.pose_at(0.2, 1.0)
    assert pose is not None and close(pose, Pose2D(3.0, 0.0, 0.0))


def test_stale_odometry_gives_no_pose() -> None:
    src = AmclOdomPose()
    assert src.pose_at(0.0, 0.5) == (None, "no odom yet")
    assert src.stale(0.0, 0.5) == "no odom"
    src.on_odom(1.0, Pose2D(), arrival_s=10.0)
    src.on_amcl(1.0, Pose2D(1.0, 2.0, 0.0), arrival_s=10.0)
    assert src.pose_at(1.4, 0.5)[0] is not None
    pose, why = src.pose_at(1.6, 0.5)
    assert pose is None and "odom is 0.60 s older" in why
    assert src.stale(10.3, 0.5) == ""
    assert src.stale(10.6, 0.5).startswith("no odom for 0.60 s")


def test_a_clock_jump_back_forgets_the_old_run() -> None:
    src = AmclOdomPose()
    src.on_odom(50.0, Pose2D(), 0.0)
    src.on_amcl(50.0, Pose2D(1.0, 1.0, 0.0), 0.0)
    src.on_odom(2.0, Pose2D(), 1.0)  # a restarted simulation or a looping bag
    assert src.map_from_odom is None
    assert src.pose_at(2.0, 0.5) == (None, "no amcl_pose yet")


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_inputs_are_ignored(bad: float) -> None:
    src = AmclOdomPose()
    src.on_odom(0.0, Pose2D(bad, 0.0, 0.0), 0.0)
    assert src.stale(0.0, 1.0) == "no odom"
    src.on_odom(0.0, Pose2D(), 0.0)
    src.on_amcl(0.0, Pose2D(0.0, bad, 0.0), 0.0)
    assert src.map_from_odom is None
