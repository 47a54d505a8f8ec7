"""The bridge's step-wise simulation is the simulator: stepped by hand with an in-process teaching
session, it reproduces ``run_scenario`` exactly (same seeds, same order within a tick)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from virtual_borders.errors import ConfigError
from virtual_borders.interfaces.markers import MarkerInterface
from virtual_borders.ros.simstep import SteppedSimulation, as_bgr, pace_sleep_s
from virtual_borders.sim.runner import run_scenario
from virtual_borders.sim.scenario import Scenario, scenario_from_dict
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


def stepped_run(scenario: Scenario) -> TeachingSession:
    sim = SteppedSimulation(scenario)
    iface = MarkerInterface(sim.intrinsics, sim.mount, sim.marker_config)
    session = TeachingSession(iface, sim.mount, scenario.teaching, prior=sim.prior)
    v = omega = 0.0
    cmd_t = -math.inf
    while sim.t < scenario.time_limit_s:
        if sim.camera_due():
            frame = sim.frame()
            step = session.step(frame.t, sim.estimate(), frame.image)
            v, omega, cmd_t = step.command.v, step.command.omega, frame.t
            if session.outcome is not None:
                break
        assert sim.tick(v, omega, sim.t - cmd_t <= sim.command_timeout_s) == ""
    return session


@pytest.mark.slow
def test_stepped_simulation_reproduces_run_scenario() -> None:
    scenario = scenario_from_dict(SCENARIO)
    reference = run_scenario(scenario)
    assert reference.outcome is OutcomeKind.DONE, reference.reason
    session = stepped_run(scenario)
    assert session.outcome is not None and session.outcome.kind is OutcomeKind.DONE
    assert session.border is not None and reference.border is not None
    assert np.array_equal(session.border.polygon, reference.border.polygon)
    assert np.array_equal(session.border.seed, reference.border.seed)
    assert session.posterior == reference.posterior


def test_restart_begins_a_new_trial_at_the_start_pose() -> None:
    scenario = scenario_from_dict(SCENARIO)
    sim = SteppedSimulation(scenario)
    assert sim.ground_truth.values_at([[2.6, 1.7]]).tolist() == [100]
    assert sim.prior.values_at([[2.6, 1.7]]).tolist() == [0]
    for _ in range(120):
        if sim.camera_due():
            sim.frame()
        sim.tick(0.3, 0.0, True)
    moved = sim.robot.pose
    assert moved.x > scenario.start_pose.x + 0.3
    t = sim.t
    sim.restart()
    assert sim.trial == 1 and sim.t == t and sim.trial_time == 0.0
    assert sim.robot.pose == scenario.start_pose and sim.robot.v == 0.0
    assert sim.camera_due()
    frame = sim.frame()
    assert frame.t == t and frame.image.shape == (sim.intrinsics.height, sim.intrinsics.width)
    assert frame.teacher_phase == "lead" and frame.colour == "green"


def test_bad_start_and_helpers() -> None:
    with pytest.raises(ConfigError, match="start_pose"):
        SteppedSimulation(scenario_from_dict({**SCENARIO, "start_pose": [0.1, 0.1, 0.0]}))
    grey = np.arange(6, dtype=np.uint8).reshape(2, 3)
    bgr = as_bgr(grey)
    assert bgr.shape == (2, 3, 3) and np.array_equal(bgr[..., 1], grey)
    assert pace_sleep_s(2.0, 0.5, 1.0) == pytest.approx(1.5)
    assert pace_sleep_s(2.0, 0.5, 4.0) == 0.0
