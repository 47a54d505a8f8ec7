"""The ``interface:`` key (ideal runs through ``vborders simulate`` without rendering), region
IoU and failure causes in result.json, and the localization-jump fault injection."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from virtual_borders.cli import main
from virtual_borders.errors import ConfigError
from virtual_borders.sim.metrics import TrialCause
from virtual_borders.sim.noise import LocalizationJump
from virtual_borders.sim.runner import run_scenario
from virtual_borders.sim.scenario import scenario_from_dict
from virtual_borders.sim.stepper import SteppedSimulation

SCENARIO = """\
name: tiny-ideal
map: lab
interface: ideal
border: [[2.55, 1.05], [4.45, 1.05], [4.45, 2.35], [2.55, 2.35]]
keep_off: inside
start_pose: [1.2, 1.0, 0.0]
seed: 5
time_limit_s: 200
teacher: {style: walk}
"""


def _doc(**changes: Any) -> dict[str, Any]:
    doc: dict[str, Any] = {
        "map": "lab",
        "interface": "ideal",
        "border": [[2.55, 1.05], [4.45, 1.05], [4.45, 2.35], [2.55, 2.35]],
        "keep_off": "inside",
        "start_pose": [1.2, 1.0, 0.0],
        "seed": 5,
        "time_limit_s": 200,
        "teacher": {"style": "walk"},
    }
    doc.update(changes)
    return doc


def test_ideal_scenario_runs_through_simulate_without_rendering(tmp_path: Path,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(SCENARIO, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["simulate", str(scenario), "--out", str(out)]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["interface"] == "ideal"
    assert doc["cause"] == "done" and doc["failed"] is False
    assert doc["region_iou"] > 0.8
    sim = SteppedSimulation(scenario_from_dict(_doc()))
    frame = sim.frame()
    assert frame.image is None and sim.renderer.frames == 0


def test_unknown_interface_is_a_config_error_naming_the_key() -> None:
    with pytest.raises(ConfigError, match=r"key 'interface': expected one of .*markers"):
        scenario_from_dict(_doc(interface="laser"))


def test_failed_trial_scores_region_iou_of_the_unchanged_map() -> None:
    # Cancelled early: the map stays as it was, so a keep-off area scores region IoU 0.
    r = run_scenario(scenario_from_dict(_doc(cancel_at_s=8.0)))
    assert r.cause is TrialCause.CANCELLED and r.cause.failed
    assert r.region_iou == 0.0
    assert r.to_json()["cause"] == "cancelled"


def test_jump_config_is_validated_and_shifts_the_estimate_while_it_lasts() -> None:
    with pytest.raises(ConfigError, match=r"jump\.back_after_s"):
        LocalizationJump(t_s=1.0, dx_m=1.0, back_after_s=0.0)
    sc = scenario_from_dict(_doc(noise={"localization": {"sigma_xy_m": 0.0, "sigma_theta_deg": 0.0,
                                                         "jump": {"t_s": 1.0, "dx_m": 2.0, "back_after_s": 1.0}}}))
    sim = SteppedSimulation(sc)
    shifts = []
    while sim.t < 3.0:
        est = sim.estimate()
        shifts.append((sim.t, est.x - sim.robot.pose.x))
        sim.tick(0.0, 0.0, True)
    odom_err = 0.01  # the robot stands still: odometry adds nothing
    assert all(abs(d) < odom_err for t, d in shifts if t < 1.0 or t >= 2.0)
    assert all(abs(d - 2.0) < odom_err for t, d in shifts if 1.0 <= t < 2.0 - 1e-9)


def test_a_localization_jump_during_recording_fails_the_teaching() -> None:
    """The session's pose-jump guard, exercised through the simulator's fault injection: a 2 m
    jump that stays ends FAILED (never done); a 0.3 s glitch that comes back is ridden out."""
    stays = run_scenario(scenario_from_dict(_doc(noise={"localization": {"jump": {"t_s": 25.0, "dx_m": 2.0}}})))
    assert stays.cause is TrialCause.SESSION_FAILED
    assert "localization jumped" in stays.reason
    assert stays.posterior == stays.prior
    glitch = run_scenario(scenario_from_dict(_doc(
        noise={"localization": {"jump": {"t_s": 25.0, "dx_m": 2.0, "back_after_s": 0.3}}})))
    assert glitch.cause is TrialCause.DONE
    assert glitch.border_deviation_m is not None and glitch.border_deviation_m[1] < 0.5
