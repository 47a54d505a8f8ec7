"""End to end: the real teaching stack on rendered frames in the simulated lab."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from virtual_borders.core.border import KeepOffSide
from virtual_borders.core.geometry import points_in_polygon
from virtual_borders.errors import ConfigError
from virtual_borders.io.mapfile import load_map
from virtual_borders.io.registry import load_registry
from virtual_borders.sim.outputs import write_trial
from virtual_borders.sim.runner import TrialResult, run_scenario
from virtual_borders.sim.scenario import Scenario, demo_scenario, scenario_from_dict
from virtual_borders.teaching.events import OutcomeKind

SMALL = [[2.5, 1.5], [3.3, 1.5], [3.3, 2.0], [2.5, 2.0]]  # 2.6 m around
SHORT = [[2.4, 1.4], [3.6, 1.4], [3.6, 2.0], [2.4, 2.0]]  # 3.6 m around


def _scenario(**changes: Any) -> Scenario:
    doc: dict[str, Any] = {
        "map": "lab",
        "border": SMALL,
        "keep_off": "inside",
        "start_pose": [1.9, 1.5, 0.0],
        "seed": 3,
        "time_limit_s": 120,
    }
    doc.update(changes)
    return scenario_from_dict(doc)


def _speed(result: TrialResult, t0: float, t1: float) -> np.ndarray:
    tp = result.true_path
    sel = (tp[:, 0] >= t0) & (tp[:, 0] <= t1)
    return np.hypot(tp[sel, 4], tp[sel, 5] * 0.18)


def _cells_inside(result: TrialResult, polygon: list[list[float]]) -> np.ndarray:
    g = result.prior
    iy, ix = np.mgrid[0 : g.height, 0 : g.width]
    centres = g.world_from_cell(np.column_stack([ix.ravel(), iy.ravel()]))
    return points_in_polygon(centres, polygon).reshape(g.shape)


def test_short_scenario_learns_the_border() -> None:
    # Light localization noise: this checks the geometry of the pipeline, not the noise model.
    lite = {"localization": {"sigma_xy_m": 0.01, "sigma_theta_deg": 0.5}}
    r = run_scenario(_scenario(border=SHORT, noise=lite))
    assert r.success, r.reason
    assert r.outcome is OutcomeKind.DONE
    assert r.iou >= 0.9
    assert r.jaccard >= 0.99
    assert r.side_correct
    assert r.border_deviation_m is not None and r.border_deviation_m[0] < 0.03
    # The paper's teaching time runs from entering Record to done, 10 s of stillness included.
    assert r.teaching_time_s is not None and 10.0 < r.teaching_time_s < r.sim_time_s
    assert r.border_length_m == pytest.approx(3.6)
    # The session saw estimates, not the truth.
    assert not np.allclose(r.true_path[:, 1:3], r.estimated_path[:, 1:3])
    kinds = [e.kind for e in r.events if e.source == "session"]
    assert kinds.index("guide") < kinds.index("record") < kinds.index("finish")


def test_working_area_keeps_off_the_outside() -> None:
    r = run_scenario(_scenario(keep_off="outside", seed=5))
    assert r.success, r.reason
    assert r.border is not None and r.border.side is KeepOffSide.OUTSIDE
    post = r.posterior.data
    inner = _cells_inside(r, [[2.6, 1.6], [3.2, 1.6], [3.2, 1.9], [2.6, 1.9]])
    outer = ~_cells_inside(r, [[2.4, 1.4], [3.4, 1.4], [3.4, 2.1], [2.4, 2.1]])
    # The working area inside stays as it was (free); everything well outside is kept off,
    # the room's unknown surroundings included.
    assert np.all(post[inner] == 0)
    assert np.all(post[outer] == 100)
    assert r.iou_map >= 0.9


def test_same_seed_same_result_other_seed_other_result() -> None:
    a = run_scenario(_scenario(time_limit_s=12))
    b = run_scenario(_scenario(time_limit_s=12))
    c = run_scenario(_scenario(time_limit_s=12, seed=4))
    assert np.array_equal(a.true_path, b.true_path)
    assert np.array_equal(a.estimated_path, b.estimated_path)
    assert [e.to_json() for e in a.events] == [e.to_json() for e in b.events]
    assert not np.array_equal(a.estimated_path, c.estimated_path)


def test_cancel_half_way_leaves_the_map_unchanged() -> None:
    r = run_scenario(_scenario(cancel_at_s=15))
    assert not r.success
    assert r.outcome is OutcomeKind.CANCELLED
    assert "cancel" in r.reason
    assert r.border is None
    assert r.posterior == r.prior
    # It was cancelled during the recording, half-way round.
    assert any(e.kind == "record" for e in r.events if e.source == "session" and e.t < 15)


def test_teacher_leaving_the_view_stops_the_robot() -> None:
    r = run_scenario(_scenario(teacher={"hide_at_s": 10.0, "hide_for_s": 5.0}, time_limit_s=17))
    assert _speed(r, 6.0, 10.0).max() > 0.05  # it was following
    # Lost after target_lost_timeout_s (0.5 s), then braking: at rest well before the cube returns.
    assert _speed(r, 11.5, 15.0).max() < 1e-3
    assert any(e.kind == "target" and e.detail == "lost" for e in r.events)


def test_collision_is_a_failure_with_the_reason() -> None:
    # The border runs through the desk along the lab's top wall; the person holds the cube on the
    # floor at the desk's edge (occlusion off), and the teaching believes the robot far thinner
    # than it is (its obstacle guard keeps only that disc off the desk) and lets it come within
    # 0.1 m of the cube, so the robot drives into the desk.
    border = [[1.0, 2.3], [2.0, 2.3], [2.0, 3.2], [1.0, 3.2]]
    thin = {"controller": {"robot_radius_m": 0.01, "obstacle_margin_m": 0.0, "stop_distance_m": 0.1,
                           "min_stop_distance_m": 0.1}}
    r = run_scenario(_scenario(border=border, start_pose=[0.9, 1.6, 0.0], camera={"occlusion_height_m": 0.0},
                               teaching=thin))
    assert not r.success
    assert r.reason.startswith("collision at")
    assert any(e.kind == "collision" for e in r.events)
    assert r.posterior == r.prior


def test_start_in_an_obstacle_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="start_pose"):
        run_scenario(_scenario(start_pose=[0.1, 1.0, 0.0]))


def test_border_off_the_map_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="border"):
        run_scenario(_scenario(border=[[2.0, 1.0], [9.0, 1.0], [9.0, 2.0]]))


@pytest.mark.slow
def test_demo_scenario_matches_the_paper() -> None:
    r = run_scenario(demo_scenario())
    assert r.success, r.reason
    assert r.jaccard >= 0.979  # the paper's average
    assert r.side_correct


DEPOT = Path(__file__).resolve().parents[1] / "data" / "maps" / "nav2_bringup" / "depot.yaml"


def test_map_file_world_and_outputs_refer_to_the_prior(tmp_path: Path) -> None:
    border = [[4.0, 7.0], [5.5, 7.0], [5.5, 8.2], [4.0, 8.2]]
    r = run_scenario(_scenario(map=str(DEPOT), border=border, start_pose=[3.0, 7.0, 0.0], time_limit_s=8))
    assert r.world.source == DEPOT and r.prior.resolution == 0.05
    assert r.reason.startswith("time limit of 8 s")
    # It got going: the robot follows the green cube towards the border.
    assert r.true_path[-1, 1] > 3.3
    files = write_trial(r, tmp_path / "out", pictures=False)
    assert "prior" not in files  # a map file's prior is referred to, never copied or rewritten
    assert load_registry(files["registry"]).prior.resolve() == DEPOT
    assert load_map(files["posterior"]) == load_map(DEPOT)
