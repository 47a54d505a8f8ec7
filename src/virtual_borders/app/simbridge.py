"""The simulator as a robot for the ROS front ends, without ROS: the bridge's options, its loop
(``BridgeCore``: commands, the lock-step handshake, restarts, dropouts, the time limit, the
localizer's published correction), pacing and the log summary. Shared by ``vborders ros sim``
(``ros.bridge``) and ``vborders ros2 sim`` (``ros2.sim``), so it sits below both front ends;
each adds only its middleware's publishers, subscribers and logging."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.geometry import Pose2D
from ..sim.stepper import CameraFrame, Collision, SteppedSimulation
from ..sim.teacher import TeacherPhase
from .service import LogLevel

SIM_NODE_NAME = "virtual_borders_sim"
# ROS time 0 means "no time" (and tf's "latest"): simulated second s is published as s + this.
STAMP_OFFSET_S = 1.0
CAMERA_FRAME = "camera_optical_frame"
# How often a repeated warning (a dropout, a collision) is logged (s).
LOG_THROTTLE_S = 5.0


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


class BridgeCore:
    """The simulated robot's side of a ROS bridge, without a middleware. The callbacks
    (``on_cmd``, ``on_frame_done``, ``request_restart``) may run in any thread; ``run`` is the
    loop. A front end implements the hooks below ``run``."""

    def __init__(self, options: SimBridgeOptions, sim: SteppedSimulation) -> None:
        self.options = options
        self.sim = sim
        self._lock = threading.Lock()
        self._cmd = (0.0, 0.0)
        self._cmd_t = -1e9
        self._done = threading.Condition()
        self._done_stamp = -1.0
        self._restart = False
        self._phase: TeacherPhase | None = None
        self._warned_late = False

    # ------------------------------------------------------------- callbacks (any thread)

    def on_cmd(self, v: float, omega: float) -> None:
        """A cmd_vel arrived: it drives the base from the next tick, stamped with simulated time."""
        with self._lock:
            self._cmd = (v, omega)
            self._cmd_t = self.sim.t

    def on_frame_done(self, stamp_s: float) -> None:
        """The teaching node reports the frame stamped ``stamp_s`` (ROS seconds) handled."""
        with self._done:
            self._done_stamp = max(self._done_stamp, stamp_s)
            self._done.notify_all()

    def request_restart(self) -> str:
        """A new trial begins at the next tick; the answer for the service's caller."""
        with self._lock:
            self._restart = True
        message = "a new trial begins at the next tick"
        self._log("info", f"restart requested: {message}")
        return message

    # ------------------------------------------------------------- the loop

    def run(self) -> int:
        """Simulate until stopped (0) or until a trial reaches the scenario's time limit (1)."""
        opts = self.options
        if opts.lockstep:
            self._wait_for_node()
        wall0 = time.monotonic()
        sim0 = self.sim.t
        while not self._stopped():
            sim = self.sim
            with self._lock:  # a command arriving meanwhile is stamped with the new trial's time
                restart, self._restart = self._restart, False
                if restart:
                    sim.restart()
                    self._restarted()
            if restart:
                self._log("info", f"trial {sim.trial} started at t = {sim.t:.2f} s")
            limit = sim.scenario.time_limit_s
            if sim.trial_time >= limit:
                self._log("error", f"trial {sim.trial} failed: time limit of {limit:g} s reached (scenario key "
                            "time_limit_s); the simulator stops")
                return 1
            stamp = self._stamp(sim.t)
            self._publish_tick(stamp)
            dropped = self.dropped(sim.trial_time)
            if dropped:
                d = opts.camera_dropout
                assert d is not None
                self._log("warn", f"camera dropout from {d[0]:g} s for {d[1]:g} s (trial time)", throttled=True)
                if opts.lockstep:
                    # Nothing to wait for: run at the wall clock's pace, as the stall would on a
                    # robot, so the other nodes' timers see the time pass.
                    time.sleep(sim.dt)
            collision = advance(sim, self._send, self.command, dropped)
            if collision is not None:
                self._log("error", f"{collision.message}: the base stopped", throttled=True)
            if not opts.lockstep:
                pause = pace_sleep_s(sim.t - sim0, time.monotonic() - wall0, opts.speed)
                if pause > 0:
                    time.sleep(pause)
        return 0

    def command(self) -> tuple[float, float, float]:
        """The latest command: v (m/s), omega (rad/s) and the simulated time it arrived (s)."""
        with self._lock:
            return self._cmd[0], self._cmd[1], self._cmd_t

    def wait_handled(self, stamp_s: float, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` (wall) until the frame stamped ``stamp_s`` is reported handled."""
        end = time.monotonic() + timeout_s
        with self._done:
            while self._done_stamp < stamp_s - 1e-6:
                left = end - time.monotonic()
                if left <= 0 or self._stopped():
                    return False
                self._done.wait(timeout=min(left, 0.05))
        return True

    def warn_late_once(self, stamp_s: float) -> None:
        """The teaching node did not answer a frame in time: said once, then the loop goes on."""
        if not self._warned_late:
            self._warned_late = True
            self._log("warn", f"the teaching node did not report frame {stamp_s:.3f} within "
                       f"{self.options.lockstep_timeout_s:.1f} s (wall); going on")

    def dropped(self, trial_time: float) -> bool:
        """Whether the camera is stalled at ``trial_time`` (``camera_dropout``)."""
        d = self.options.camera_dropout
        return d is not None and d[0] <= trial_time < d[0] + d[1]

    def published_correction(self) -> Pose2D:
        """The localizer's map -> odom as published: with ``localization_jump`` applied (a
        localizer gone wrong; the simulated robot itself does not move)."""
        sim = self.sim
        correction = sim.localizer.map_from_odom
        jump = self.options.localization_jump
        if jump is not None and jump_active(jump, sim.trial_time):
            correction = Pose2D(correction.x + jump[1], correction.y, correction.theta)
        return correction

    def frame_image(self, frame: CameraFrame, bgr: bool) -> NDArray[np.uint8]:
        """The frame's image in the published encoding (the renderer draws grey)."""
        return as_bgr(frame.rendered_image) if bgr else frame.rendered_image

    def teacher_text(self, frame: CameraFrame) -> str | None:
        """The teacher's phase and colour when it changed at ``frame`` (for ``~teacher``), else None."""
        if frame.phase is self._phase:
            return None
        self._phase = frame.phase
        return f"{frame.phase.value} {frame.colour.value}"

    # ------------------------------------------------------------- the front end's hooks

    def _stopped(self) -> bool:
        raise NotImplementedError

    def _stamp(self, t: float) -> Any:
        """The middleware's time stamp of simulated time ``t`` (s)."""
        raise NotImplementedError

    def _publish_tick(self, stamp: Any) -> None:
        """The clock and the pose (odometry, and the localizer's output) at every tick."""
        raise NotImplementedError

    def _send(self, frame: CameraFrame) -> None:
        """Publish a frame; in lock-step, return once the teaching node reported it handled."""
        raise NotImplementedError

    def _wait_for_node(self) -> None:
        """Lock-step: wait (bounded) for the teaching node before simulated time starts."""
        raise NotImplementedError

    def _restarted(self) -> None:
        """A new trial has begun (the world was reset)."""

    def _log(self, level: LogLevel, message: str, throttled: bool = False) -> None:
        """Log ``message`` at ``level``; ``throttled``: at most once every ``LOG_THROTTLE_S``."""
        raise NotImplementedError
