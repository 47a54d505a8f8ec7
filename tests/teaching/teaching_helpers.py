"""Helpers for the teaching tests: a unicycle robot and a scripted teacher walking a border."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from virtual_borders.core.camera import CameraMount
from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.interfaces.base import Target
from virtual_borders.interfaces.scripted import ScriptedInterface
from virtual_borders.teaching.config import TeachingConfig
from virtual_borders.teaching.events import Event, EventKind
from virtual_borders.teaching.session import TeachingSession

MOUNT = CameraMount(z=0.45)


def target_for(robot: Pose2D, point_map: np.ndarray, mount: CameraMount = MOUNT) -> Target:
    """The exact target a perfect marker interface would report for a marker on the floor."""
    rel = robot.inverse().transform_points(np.asarray(point_map).reshape(1, 2))[0]
    cam = np.array([mount.x, mount.y])
    dist = math.sqrt(float(np.sum((rel - cam) ** 2)) + mount.z**2)
    return Target(rel, dist)


def square(side: float = 2.0, x0: float = 1.0, y0: float = 1.0) -> np.ndarray:
    return np.array([[x0, y0], [x0 + side, y0], [x0 + side, y0 + side], [x0, y0 + side]])


def point_along(path: np.ndarray, s: float) -> np.ndarray:
    """The point at arc length s along the closed path (wrapping past the start)."""
    ring = np.vstack([path, path[:1]])
    seg = np.hypot(*np.diff(ring, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = s % cum[-1]
    i = min(int(np.searchsorted(cum, s, side="right")) - 1, len(seg) - 1)
    f = (s - cum[i]) / seg[i]
    return ring[i] + f * (ring[i + 1] - ring[i])


@dataclass
class TeachingRun:
    session: TeachingSession
    poses: list[Pose2D]
    t: float


def simulate_teaching(
    border: np.ndarray,
    keep_off: np.ndarray,
    config: TeachingConfig | None = None,
    prior: OccupancyGrid | None = None,
    dt: float = 0.05,
    teacher_speed: float = 0.35,
    lead: float = 1.0,
    overshoot: float | None = None,
    t_max: float = 200.0,
    hooks: Callable[[float, TeachingSession], None] | None = None,
) -> TeachingRun:
    """A teacher walks ``border`` (closed, from its first vertex) keeping ``lead`` metres ahead of
    a unicycle robot, walks ``overshoot`` (default: lead + 0.4 m, so the robot closes the loop)
    past the start, shows red and puts the marker at
    ``keep_off``; the session's commands move the robot. Ends when the session has an outcome."""
    if overshoot is None:
        overshoot = lead + 0.4
    iface = ScriptedInterface(targets=lambda t, robot: _marker_target(t, robot, state))
    session = TeachingSession(iface, MOUNT, config, prior=prior)
    start = border[0]
    heading = math.atan2(*(border[1] - border[0])[::-1])
    robot = Pose2D(start[0] - 0.3 * math.cos(heading), start[1] - 0.3 * math.sin(heading), heading)
    state = {"s": 0.0, "marker": border[0].copy(), "phase": "guide"}
    perim = float(np.sum(np.hypot(*np.diff(np.vstack([border, border[:1]]), axis=0).T)))
    poses = [robot]
    t = 0.0
    iface.push(Event(EventKind.GUIDE, 0.0, "test"))
    while t < t_max:
        phase = state["phase"]
        if phase == "guide" and t >= 1.0:
            iface.push(Event(EventKind.RECORD, t, "test"))
            state["phase"] = "record"
        elif phase == "record":
            if math.dist(state["marker"], (robot.x, robot.y)) < lead:
                state["s"] = float(state["s"]) + teacher_speed * dt
            state["marker"] = point_along(border, float(state["s"]))
            if float(state["s"]) >= perim + overshoot:
                iface.push(Event(EventKind.FINISH, t, "test"))
                state["phase"] = "keep_off"
                state["marker"] = np.asarray(keep_off, dtype=float)
        res = session.step(t, robot, robot)
        if hooks is not None:
            hooks(t, session)
        if session.outcome is not None and phase == "keep_off":
            break
        c = res.command
        robot = Pose2D(
            robot.x + c.v * math.cos(robot.theta) * dt,
            robot.y + c.v * math.sin(robot.theta) * dt,
            robot.theta + c.omega * dt,
        )
        poses.append(robot)
        t = round(t + dt, 9)
    return TeachingRun(session, poses, t)


def _marker_target(t: float, robot: object, state: dict[str, object]) -> Target | None:
    assert isinstance(robot, Pose2D)
    return target_for(robot, np.asarray(state["marker"]))
