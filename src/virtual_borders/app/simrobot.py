"""A simulated robot driving a ``TeachingService``, in a thread, at real time or a chosen speed.

This is the simulator's live mode (``vborders simulate/demo --web``): the loop is
``sim.runner.run_scenario``'s (per physics tick the base follows the last command; per camera
frame the teacher reacts, the frame is rendered and processed), but the frames go through the
teaching service, as on a robot, so every front end bound to the service (the web page) sees the
teaching as it happens. ``speed`` 1 paces simulated time to the wall clock; 0 runs as fast as it
can. The run ends when the teaching ends (its border merged, or cancelled/failed), at the
scenario's time limit, on a collision or on ``stop()``.

``on_frame(t, pose, image)`` is called after each processed frame, under ``lock``, with the
estimated pose (what the service was given) and the rendered camera image.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..core.geometry import Pose2D
from ..sim.scenario import Scenario
from ..sim.stepper import SteppedSimulation
from .service import ServiceConfig, TeachingService

FrameCallback = Callable[[float, Pose2D, Any], None]


@dataclass(frozen=True)
class SimRunEnd:
    """Why the simulated run stopped: ``outcome`` (done/cancelled/failed) or a ``reason``."""

    outcome: str
    reason: str
    sim_time_s: float


class SimRobot:
    """See the module docstring. ``output``: the posterior YAML the service saves after every
    change (None keeps the borders in memory)."""

    def __init__(
        self,
        scenario: Scenario,
        output: Path | None = None,
        speed: float = 1.0,
        lock: threading.Lock | None = None,
        interface_factory: Any = None,
    ) -> None:
        if not speed >= 0:
            raise ValueError(f"speed: expected a number >= 0, got {speed}")
        self.scenario = scenario
        self.speed = float(speed)
        self.lock = lock if lock is not None else threading.Lock()
        self.sim = SteppedSimulation(scenario)
        prior_path = Path(scenario.map_path) if scenario.map_path is not None else None
        config = ServiceConfig(
            teaching=scenario.teaching,
            mount=self.sim.mount,
            output=output,
            auto_save=output is not None,
            output_arg="argument --out",
        )
        factory = interface_factory or self._scenario_interface
        self.service = TeachingService(config, factory)
        with self.lock:
            self.service.set_prior(self.sim.prior, prior_path)
            self.service.set_intrinsics(self.sim.intrinsics)
        self.on_frame: FrameCallback | None = None
        self.end: SimRunEnd | None = None
        self.error: BaseException | None = None
        self.frames = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def _scenario_interface(self, intrinsics: Any, mount: Any) -> Any:
        """The scenario's interface (``interface:``), built by name, as the runner builds it."""
        from ..interfaces.registry import InterfaceContext

        sim = self.sim
        context = InterfaceContext(intrinsics, mount, markers=sim.marker_config, seed=sim.seed)
        return sim.interface_spec.factory(context)

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run_safely, name="vborders-simrobot", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()

    def join(self, timeout_s: float | None = None) -> bool:
        """Wait for the run to end; True when it has."""
        if self._thread is not None:
            self._thread.join(timeout_s)
            return not self._thread.is_alive()
        return True

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def _run_safely(self) -> None:
        try:
            self.end = self.run()
        except BaseException as exc:  # reported by the caller (the thread has no one to tell)
            self.error = exc

    def run(self) -> SimRunEnd:
        """The loop (in the calling thread)."""
        sim, service, sc = self.sim, self.service, self.scenario
        v_cmd = w_cmd = 0.0
        cmd_t = -float("inf")
        wall0 = time.monotonic()
        while not self._stop.is_set():
            t = sim.t
            if sim.camera_due():
                frame = sim.frame()
                with self.lock:
                    result = service.on_frame(t, frame.observation, frame.estimate)
                    if self.on_frame is not None:
                        self.on_frame(t, frame.estimate, frame.image)
                self.frames += 1
                if result.command is not None:
                    v_cmd, w_cmd, cmd_t = result.command.v, result.command.omega, t
                if result.outcome is not None:
                    return SimRunEnd(result.outcome.kind.value, result.outcome.reason, t)
            if t >= sc.time_limit_s:
                return SimRunEnd("", f"time limit of {sc.time_limit_s:g} s reached", t)
            collision = sim.tick(v_cmd, w_cmd, sim.fresh(cmd_t))
            if collision is not None:
                return SimRunEnd("", collision.message, sim.t)
            if self.speed > 0:
                ahead = wall0 + sim.t / self.speed - time.monotonic()
                if ahead > 0:
                    self._stop.wait(ahead)
        return SimRunEnd("", "stopped", sim.t)
