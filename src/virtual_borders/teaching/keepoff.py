"""The keep-off decision: where the person put the marker (P), and so which side of the border
the robot keeps off (the side P lies on, by point-in-polygon)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..core.border import KeepOffSide
from ..core.camera import CameraMount
from ..core.geometry import FloatArray, Pose2D, point_in_polygon
from .config import KeepOffMethod


@dataclass(frozen=True, eq=False)
class KeepOffObservation:
    """One sighting of the keep-off marker: the robot's map pose when the frame was taken, the
    target in base_link (2,) metres, and the camera-to-marker distance |CP| in metres."""

    t: float
    robot: Pose2D
    target_robot: FloatArray
    distance: float


def keep_off_point_paper(robot: Pose2D, camera_height: float, distance: float) -> FloatArray:
    """The paper's P (2,) in the map frame: P = R + d (cos θ, sin θ), d = sqrt(|CP|² − |RC|²).

    R, θ: the robot's position and heading after it turned towards the marker; |RC|: the height
    of the camera above R; |CP|: the measured camera-to-marker distance. The formula takes the
    marker to lie on the floor straight ahead; a marker nearer than the camera height gives d = 0.
    """
    d = math.sqrt(max(0.0, distance * distance - camera_height * camera_height))
    return np.array([robot.x + d * math.cos(robot.theta), robot.y + d * math.sin(robot.theta)])


def keep_off_point_exact(robot: Pose2D, target_robot: ArrayLike) -> FloatArray:
    """P (2,) in the map frame from the marker's position in base_link (from its full 3-D pose
    through the camera mount): no assumption about the heading, the marker's height or range."""
    return robot.transform_points(np.asarray(target_robot, dtype=np.float64).reshape(1, 2))[0]


def keep_off_point(
    method: KeepOffMethod, observation: KeepOffObservation, final_pose: Pose2D, mount: CameraMount
) -> FloatArray:
    """P by ``method``: PAPER uses the robot's final pose (turned to the marker) and the last
    distance; EXACT the last observation through the pose the robot had when it was made."""
    if method is KeepOffMethod.PAPER:
        return keep_off_point_paper(final_pose, mount.height, observation.distance)
    return keep_off_point_exact(observation.robot, observation.target_robot)


def keep_off_side(point: ArrayLike, polygon: ArrayLike) -> KeepOffSide:
    """Φ(Px, Py, B): INSIDE (a keep-off area) when P lies in the polygon, else OUTSIDE (a
    working area)."""
    return KeepOffSide.INSIDE if point_in_polygon(point, polygon) else KeepOffSide.OUTSIDE
