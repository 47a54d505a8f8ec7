"""The simulator as a robot for the ROS front ends, without ROS: the bridge's options, one tick
of its loop, pacing and the log summary. Shared by ``vborders ros sim`` (``ros.bridge``) and
``vborders ros2 sim`` (``ros2.sim``), so it sits below both front ends."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..sim.stepper import CameraFrame, Collision, SteppedSimulation

SIM_NODE_NAME = "virtual_borders_sim"
# ROS time 0 means "no time" (and tf's "latest"): simulated second s is published as s + this.
STAMP_OFFSET_S = 1.0
CAMERA_FRAME = "camera_optical_frame"


@dataclass(frozen=True)
class SimBridgeOptions:
    """How the bridge runs (see ``vborders ros sim --help``)."""

    scenario: Path
    lockstep: bool = False
    speed: float = 1.0
    encoding: str = "mono8"
    lockstep_timeout_s: float = 2.0
    seed: int | None = None
    frame_done_topic: str = "virtual_borders/frame_done"
    wait_for_node_s: float = 60.0
    # (start, duration) in seconds of trial time during which no frame is published (a camera
    # that stalls): the teaching node must stop the robot and carry on afterwards.
    camera_dropout: tuple[float, float] | None = None
    # (start, distance, duration) in trial time: map -> odom as published jumps by ``distance``
    # metres along map x from ``start`` on, for ``duration`` s (None: for good). A localizer that
    # relocalizes wrongly; the simulated robot itself does not move.
    localization_jump: tuple[float, float, float | None] | None = None
    map_frame: str = "map"
    odom_frame: str = "odom"
    base_frame: str = "base_link"


# What the loop reads before each tick: the latest cmd_vel (v m/s, omega rad/s) and the simulated
# time it arrived (s).
CommandSource = Callable[[], tuple[float, float, float]]


def advance(
    sim: SteppedSimulation,
    send: Callable[[CameraFrame], None],
    command: CommandSource,
    dropped: bool = False,
) -> Collision | None:
    """One tick of the bridge's loop, without ROS: the camera frame due now goes to ``send``
    (unless the camera is stalled, ``dropped``: the frame is still taken, so the world moves on as
    it would, but never sent), then the base steps under ``command()``, which stops it once older
    than the base's command timeout. In lock-step ``send`` returns after the teaching node
    answered, so its command drives this very tick, as in ``sim.runner.run_scenario``."""
    if sim.camera_due():
        frame = sim.frame()
        if not dropped:
            send(frame)
    v, omega, cmd_t = command()
    return sim.tick(v, omega, sim.fresh(cmd_t))


def jump_active(jump: tuple[float, float, float | None], trial_time: float) -> bool:
    """Whether a ``localization_jump`` (start, distance, duration) applies at ``trial_time``."""
    start, _distance, duration = jump
    return trial_time >= start and (duration is None or trial_time < start + duration)


def as_bgr(image: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """A grey frame (H, W) as BGR (H, W, 3)."""
    return np.ascontiguousarray(np.repeat(image[:, :, None], 3, axis=2))


def pace_sleep_s(sim_elapsed: float, wall_elapsed: float, speed: float) -> float:
    """How long to sleep (wall s) so that simulated time runs at ``speed`` x the wall clock."""
    if not (math.isfinite(speed) and speed > 0):
        return 0.0
    return max(0.0, sim_elapsed / speed - wall_elapsed)


def summary(sim: SteppedSimulation) -> dict[str, Any]:
    """A short description for the bridge's log."""
    sc = sim.scenario
    mc = sim.marker_config
    return {
        "scenario": sc.name,
        "map": "lab" if sc.map_path is None else str(sc.map_path),
        "border_m": round(sc.border_length_m, 2),
        "keep_off": sc.keep_off.value,
        "camera_hz": sc.camera.rate_hz,
        "physics_hz": sc.robot.physics_hz,
        "markers": {
            "dictionary": mc.dictionary,
            "ids": list(mc.ids),
            "marker_length_m": mc.marker_length_m,
            "cube_size_m": mc.cube_size_m,
        },
    }
