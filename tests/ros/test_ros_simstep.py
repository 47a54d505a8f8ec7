"""The bridge's loop without ROS (``app.simbridge.advance``): with a teaching session that answers
each frame before the tick, as the node does in lock-step, it reproduces ``run_scenario``
exactly; a stalled camera stops the base through the command timeout."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from virtual_borders.app.simbridge import BridgeCore, SimBridgeOptions, advance, as_bgr, pace_sleep_s, summary
from virtual_borders.interfaces.markers import MarkerInterface
from virtual_borders.sim.runner import run_scenario
from virtual_borders.sim.scenario import Scenario, scenario_from_dict
from virtual_borders.sim.stepper import CameraFrame, SteppedSimulation
from virtual_borders.teaching.events import OutcomeKind
from virtual_borders.teaching.session import TeachingSession

SCENARIO = {
    "name": "ros_rect",
    "map": "lab",
    "border": [[1.6, 1.0], [3.6, 1.0], [3.6, 2.4], [1.6, 2.4]],
    "keep_off": "inside",
    "start_pose": [1.0, 0.8, 0.0],
    "seed": 3,
    "teacher": {"speed_m_s": 0.3},
    "time_limit_s": 200,
}


class LockstepNode:
    """Stands in for ``vborders ros teach`` in lock-step: each frame it is sent is handled (and
    its cmd_vel stamped with the simulated time it arrived) before the bridge ticks on."""

    def __init__(self, sim: SteppedSimulation, scenario: Scenario) -> None:
        self.sim = sim
        iface = MarkerInterface(sim.intrinsics, sim.mount, sim.marker_config)
        self.session = TeachingSession(iface, sim.mount, scenario.teaching, prior=sim.prior)
        self.cmd = (0.0, 0.0, -math.inf)
        self.frames: list[CameraFrame] = []

    def send(self, frame: CameraFrame) -> None:
        self.frames.append(frame)
        step = self.session.step(frame.t, frame.estimate, frame.image)
        self.cmd = (step.command.v, step.command.omega, self.sim.t)

    def command(self) -> tuple[float, float, float]:
        return self.cmd


@pytest.mark.slow
def test_the_bridge_loop_in_lockstep_reproduces_run_scenario() -> None:
    scenario = scenario_from_dict(SCENARIO)
    reference = run_scenario(scenario)
    assert reference.outcome is OutcomeKind.DONE, reference.reason
    sim = SteppedSimulation(scenario)
    node = LockstepNode(sim, scenario)
    while node.session.outcome is None and sim.t < scenario.time_limit_s:
        assert advance(sim, node.send, node.command) is None
    session = node.session
    assert session.outcome is not None and session.outcome.kind is OutcomeKind.DONE
    assert session.border is not None and reference.border is not None
    assert np.array_equal(session.border.polygon, reference.border.polygon)
    assert np.array_equal(session.border.seed, reference.border.seed)
    assert session.posterior == reference.posterior
    path = [(f.t, f.true_pose.x, f.true_pose.y, f.true_pose.theta, f.v, f.omega) for f in node.frames]
    assert np.array_equal(np.array(path), reference.true_path)


def test_a_stalled_camera_sends_nothing_and_the_base_stops() -> None:
    scenario = scenario_from_dict(SCENARIO)
    sim = SteppedSimulation(scenario)
    node = LockstepNode(sim, scenario)
    while sim.t < 8.0:
        advance(sim, node.send, node.command)
    assert sim.robot.v > 0.05  # following the green cube
    sent = len(node.frames)
    while sim.t < 9.5:
        advance(sim, node.send, node.command, dropped=True)
    assert len(node.frames) == sent
    assert sim.robot.v == 0.0 and sim.robot.omega == 0.0  # the last command went stale
    while sim.t < 10.0:
        advance(sim, node.send, node.command)
    # Frames flow again, on the camera's schedule (the stalled ones were taken, not queued).
    assert len(node.frames) > sent
    assert node.frames[sent].t >= 9.5 - 1.0 / scenario.camera.rate_hz


def test_helpers() -> None:
    grey = np.arange(6, dtype=np.uint8).reshape(2, 3)
    bgr = as_bgr(grey)
    assert bgr.shape == (2, 3, 3) and np.array_equal(bgr[..., 1], grey)
    assert pace_sleep_s(2.0, 0.5, 1.0) == pytest.approx(1.5)
    assert pace_sleep_s(2.0, 0.5, 4.0) == 0.0
    assert pace_sleep_s(2.0, 0.5, math.inf) == 0.0
    doc: dict[str, Any] = summary(SteppedSimulation(scenario_from_dict(SCENARIO)))
    assert doc["scenario"] == "ros_rect" and doc["map"] == "lab" and doc["keep_off"] == "inside"
    assert doc["border_m"] == pytest.approx(6.8)


class RecordingBridge(BridgeCore):
    """``BridgeCore`` with its middleware hooks recording what a front end would publish and log
    (the loop, its rules and its threads are the real ones)."""

    def __init__(self, options: SimBridgeOptions, sim: SteppedSimulation, restart_at_s: float | None = None) -> None:
        super().__init__(options, sim)
        self.log: list[tuple[str, str]] = []
        self.frames: list[CameraFrame] = []
        self.corrections: list[Any] = []
        self.restart_at_s = restart_at_s

    def _stopped(self) -> bool:
        return False

    def _stamp(self, t: float) -> float:
        return t

    def _publish_tick(self, stamp: Any) -> None:
        self.corrections.append((self.sim.trial_time, self.published_correction()))
        if self.restart_at_s is not None and self.sim.trial == 0 and self.sim.trial_time >= self.restart_at_s:
            self.request_restart()

    def _send(self, frame: CameraFrame) -> None:
        self.frames.append(frame)

    def _wait_for_node(self) -> None:
        pass

    def _log(self, level: str, message: str, throttled: bool = False) -> None:
        self.log.append((level, message))


def test_the_shared_loop_stops_at_the_time_limit_after_a_restart_and_applies_dropout_and_jump() -> None:
    scenario = scenario_from_dict({**SCENARIO, "time_limit_s": 2.0})
    sim = SteppedSimulation(scenario)
    options = SimBridgeOptions(scenario=Path("unused.yaml"), speed=math.inf, camera_dropout=(0.5, 0.5),
                               localization_jump=(1.0, 0.5, None))
    bridge = RecordingBridge(options, sim, restart_at_s=1.5)
    assert bridge.run() == 1
    # Trial 0 restarted at 1.5 s; trial 1 then ran its own 2 s: the limit counts trial time.
    assert sim.trial == 1 and sim.trial_time == pytest.approx(2.0, abs=2 * sim.dt)
    assert ("info", "restart requested: a new trial begins at the next tick") in bridge.log
    assert bridge.log[-1] == ("error", "trial 1 failed: time limit of 2 s reached (scenario key time_limit_s); "
                                       "the simulator stops")
    assert ("warn", "camera dropout from 0.5 s for 0.5 s (trial time)") in bridge.log
    # No frame stamped inside the dropout was sent.
    frames0 = [f for f in bridge.frames if f.t < 1.5]
    assert frames0 and not any(0.5 + 1e-9 < f.t < 1.0 - 1e-9 for f in frames0)
    # The published correction jumps 0.5 m along x from 1 s of trial time on; the robot does not.
    before = [c for tt, c in bridge.corrections if tt < 1.0]
    after = [c for tt, c in bridge.corrections if 1.0 <= tt < 1.4]
    assert after[0].x - before[-1].x == pytest.approx(0.5, abs=0.05)


def test_the_shared_loop_takes_the_latest_command_and_its_arrival_time() -> None:
    sim = SteppedSimulation(scenario_from_dict(SCENARIO))
    bridge = RecordingBridge(SimBridgeOptions(scenario=Path("unused.yaml")), sim)
    assert bridge.command() == (0.0, 0.0, -1e9)
    bridge.on_cmd(0.2, -0.1)
    assert bridge.command() == (0.2, -0.1, sim.t)
    bridge.on_frame_done(5.0)
    assert bridge.wait_handled(4.0, 0.0) and not bridge.wait_handled(6.0, 0.01)
