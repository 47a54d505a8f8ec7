"""The bridge's loop without ROS (``ros.bridge.advance``): with a teaching session that answers
each frame before the tick, as the node does in lock-step, it reproduces ``run_scenario``
exactly; a stalled camera stops the base through the command timeout."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from virtual_borders.interfaces.markers import MarkerInterface
from virtual_borders.ros.bridge import advance, as_bgr, pace_sleep_s, summary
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
