"""The marker interface driving a real teaching session on rendered frames."""

from __future__ import annotations

import math

import numpy as np
from marker_render import render_cube_on_floor

from virtual_borders.core.camera import CameraIntrinsics, CameraMount
from virtual_borders.core.geometry import Pose2D
from virtual_borders.interfaces.cube import cube_face_markers
from virtual_borders.interfaces.markers import MarkerInterface
from virtual_borders.teaching.events import EventKind, OutcomeKind, TeachingState
from virtual_borders.teaching.session import TeachingSession

INTR, MOUNT, LAYOUT = CameraIntrinsics(), CameraMount(), cube_face_markers()


def test_green_then_blue_then_green_cancels() -> None:
    rng = np.random.default_rng(1)
    x, y = 1.3, 0.3  # ahead and to the left
    green, _ = render_cube_on_floor(INTR, MOUNT, LAYOUT, x, y, math.atan2(-y, -x), rng)
    blue, _ = render_cube_on_floor(INTR, MOUNT, LAYOUT, x, y, math.atan2(-y, -x) - math.pi / 2, rng)
    session = TeachingSession(MarkerInterface(INTR, MOUNT), MOUNT)
    pose = Pose2D()
    states, kinds = [], []
    for k, frame in enumerate([green] * 4 + [blue] * 4 + [green] * 4):
        res = session.step(0.1 * k, pose, frame)
        states.append(res.state)
        kinds += [e.kind for e in res.events if e.kind is not EventKind.TARGET]
    assert kinds == [EventKind.GUIDE, EventKind.RECORD, EventKind.GUIDE]
    assert states[2] is TeachingState.START and states[6] is TeachingState.RECORD
    assert states[-1] is TeachingState.START
    assert session.outcome is not None and session.outcome.kind is OutcomeKind.CANCELLED
    assert res.command.v > 0 and res.command.omega > 0  # following the cube, turning left to it
