"""The stepped simulation: the one world both ``run_scenario`` and the ROS bridge drive."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from virtual_borders.errors import ConfigError
from virtual_borders.interfaces.markers import MarkerInterface
from virtual_borders.sim.runner import run_scenario
from virtual_borders.sim.scenario import Scenario, scenario_from_dict
from virtual_borders.sim.stepper import Collision, SteppedSimulation
from virtual_borders.sim.teacher import Colour, TeacherPhase
from virtual_borders.teaching.events import OutcomeKind
from virtual_borders.teaching.session import TeachingSession

SHORT = [[2.4, 1.4], [3.6, 1.4], [3.6, 2.0], [2.4, 2.0]]  # 3.6 m around


def _scenario(**changes: Any) -> Scenario:
    doc: dict[str, Any] = {
        "map": "lab",
        "border": SHORT,
        "keep_off": "inside",
        "start_pose": [1.9, 1.5, 0.0],
        "seed": 3,
        "time_limit_s": 120,
    }
    doc.update(changes)
    return scenario_from_dict(doc)


def _drive(sim: SteppedSimulation, v: float, omega: float, seconds: float) -> list[Collision]:
    """Tick for ``seconds`` under a constant fresh command, taking the frames that fall due."""
    hits = []
    for _ in range(round(seconds / sim.dt)):
        if sim.camera_due():
            sim.frame()
        hit = sim.tick(v, omega, True)
        if hit is not None:
            hits.append(hit)
    return hits


def test_a_hand_loop_over_the_stepper_is_run_scenario() -> None:
    # run_scenario with every extra it can keep (animation snapshots, progress): none of them
    # may perturb the simulation, so the bare loop gives the same trial to the bit.
    scenario = _scenario()
    seen: list[float] = []
    reference = run_scenario(scenario, progress=lambda p: seen.append(p.sim_time_s), animation_every_s=0.5)
    assert reference.outcome is OutcomeKind.DONE, reference.reason
    assert reference.frames and seen

    sim = SteppedSimulation(scenario)
    iface = MarkerInterface(sim.intrinsics, sim.mount, sim.marker_config)
    session = TeachingSession(iface, sim.mount, scenario.teaching, prior=sim.prior)
    v = omega = 0.0
    cmd_t = -math.inf
    true_rows = []
    while True:
        if sim.camera_due():
            frame = sim.frame()
            step = session.step(frame.t, frame.estimate, frame.image)
            v, omega, cmd_t = step.command.v, step.command.omega, frame.t
            true_rows.append(
                (frame.t, frame.true_pose.x, frame.true_pose.y, frame.true_pose.theta, frame.v, frame.omega)
            )
            if session.outcome is not None:
                break
        assert sim.tick(v, omega, sim.fresh(cmd_t)) is None
    assert session.outcome is not None and session.outcome.kind is OutcomeKind.DONE
    assert session.border is not None and reference.border is not None
    assert np.array_equal(session.border.polygon, reference.border.polygon)
    assert np.array_equal(session.border.seed, reference.border.seed)
    assert session.posterior == reference.posterior
    assert np.array_equal(np.array(true_rows), reference.true_path)
    assert sim.t == reference.sim_time_s
    assert sim.ground_truth == reference.ground_truth


def test_frames_come_at_the_camera_rate_and_carry_the_estimate() -> None:
    scenario = _scenario()
    sim = SteppedSimulation(scenario)
    rate = scenario.camera.rate_hz
    frames = []
    for _ in range(round(2.0 / sim.dt)):
        if sim.camera_due():
            frames.append(sim.frame())
            assert not sim.camera_due()  # one frame per slot
        sim.tick(0.2, 0.1, True)
    assert len(frames) == round(2.0 * rate)
    assert np.allclose(np.diff([f.t for f in frames]), 1.0 / rate, atol=sim.dt)
    last = frames[-1]
    assert last.image.dtype == np.uint8 and last.image.shape == (sim.intrinsics.height, sim.intrinsics.width)
    assert last.estimate == last.map_from_odom.compose(last.odom_pose)
    # The estimate is noisy: it is not the truth the frame was rendered from.
    assert last.estimate != last.true_pose
    assert last.v > 0.1 and last.phase is TeacherPhase.LEAD and last.colour is Colour.GREEN


def test_a_stale_command_stops_the_base() -> None:
    sim = SteppedSimulation(_scenario())
    assert sim.fresh(sim.t - sim.command_timeout_s)
    assert not sim.fresh(sim.t - sim.command_timeout_s - 1e-6)
    _drive(sim, 0.3, 0.0, 1.0)
    assert sim.robot.v > 0.2
    for _ in range(round(1.0 / sim.dt)):
        sim.tick(0.3, 0.0, False)
    assert sim.robot.v == 0.0
    pose = sim.robot.pose
    sim.tick(0.3, 0.0, False)
    assert sim.robot.pose == pose


def test_a_wall_stops_the_base_like_a_bumper() -> None:
    # Facing the lab's left wall 0.9 m away: the disc (radius 0.18 m) meets it within 4 s.
    sim = SteppedSimulation(_scenario(start_pose=[1.0, 1.5, math.pi]))
    hits = _drive(sim, 0.3, 0.0, 4.0)
    assert hits
    first = hits[0]
    assert first.pose.x < sim.robot.pose.x  # it would have gone on; it stayed where it was
    assert not sim.checker.collides(sim.robot.pose.x, sim.robot.pose.y)
    assert first.message == f"collision at ({first.pose.x:.2f}, {first.pose.y:.2f}) m, t = {first.t:.2f} s"
    # Pushing on: every tick hits, the base never gets through, odometry sees no motion.
    odom = sim.odometry.pose
    pose = sim.robot.pose
    assert sim.tick(0.3, 0.0, True) is not None
    assert sim.robot.pose == pose and sim.robot.v == 0.0 and sim.odometry.pose == odom


def test_restart_begins_a_new_trial_at_the_start_pose() -> None:
    scenario = _scenario()
    sim = SteppedSimulation(scenario)
    assert sim.ground_truth.values_at([[3.0, 1.7]]).tolist() == [100]
    assert sim.prior.values_at([[3.0, 1.7]]).tolist() == [0]
    _drive(sim, 0.3, 0.0, 2.0)
    assert sim.robot.pose.x > scenario.start_pose.x + 0.3
    t = sim.t
    sim.restart()
    assert sim.trial == 1 and sim.t == t and sim.trial_time == 0.0
    assert sim.robot.pose == scenario.start_pose and sim.robot.v == 0.0
    assert sim.camera_due()
    frame = sim.frame()
    assert frame.t == t and frame.phase is TeacherPhase.LEAD and frame.colour is Colour.GREEN


def test_the_seed_decides_the_noise() -> None:
    scenario = _scenario()

    def estimates(seed: int | None) -> list[tuple[float, float]]:
        sim = SteppedSimulation(scenario, seed=seed)
        out = []
        for _ in range(120):
            if sim.camera_due():
                e = sim.frame().estimate
                out.append((e.x, e.y))
            sim.tick(0.2, 0.0, True)
        return out

    same = estimates(None)
    assert same == estimates(scenario.seed)
    assert same != estimates(scenario.seed + 1)


def test_bad_start_or_border_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match=r"start_pose.*obstacle"):
        SteppedSimulation(_scenario(start_pose=[0.1, 0.1, 0.0]))
    with pytest.raises(ConfigError, match="border"):
        SteppedSimulation(_scenario(border=[[2.0, 1.0], [9.0, 1.0], [9.0, 2.0]]))
