"""How the evaluation states its speed: per trial, simulated seconds over the wall seconds of
the whole task in its worker process, with the CPU seconds beside it; for the run, the same
over all trials, and the pool's figure (the main trials' wall time times the workers)."""

from __future__ import annotations

import math
from pathlib import Path

from virtual_borders.evaluation.dataset import load_dataset
from virtual_borders.evaluation.pipeline import EvaluationOptions, evaluate, select_maps
from virtual_borders.evaluation.trials import TrialTask, run_task


def test_a_records_real_time_factor_is_its_simulated_over_its_wall_seconds() -> None:
    m = select_maps(load_dataset(), ["4"])[0]
    rec = run_task(TrialTask("main", "walk", m, 1, {"interface": "ideal", "teacher": {"style": "walk"}}))
    assert rec.success, rec.reason
    assert rec.wall_time_s > 0 and rec.cpu_time_s > 0 and math.isfinite(rec.sim_time_s)
    assert rec.real_time_factor == rec.sim_time_s / rec.wall_time_s


def test_a_task_that_cannot_run_has_its_wall_time_and_no_real_time_factor() -> None:
    m = select_maps(load_dataset(), ["4"])[0]
    rec = run_task(TrialTask("main", "walk", m, 1, {"interface": "no_such_interface"}))
    assert not rec.success and rec.reason.startswith("error:")
    assert rec.wall_time_s > 0 and math.isnan(rec.real_time_factor)


def test_the_run_states_the_real_time_factor_three_ways(tmp_path: Path) -> None:
    out = evaluate(EvaluationOptions(out=tmp_path / "eval", trials=1, workers=1, maps=("4",), progress=False,
                                     plots=False, overrides={"interface": "ideal"}))
    run = out.summary["run"]
    (rec,) = out.main
    assert run["real_time_factor"] == round(rec.sim_time_s / rec.wall_time_s, 2)
    assert run["real_time_factor_cpu"] == round(rec.sim_time_s / rec.cpu_time_s, 2)
    # The pool's figure counts the whole main phase (here one trial in this process).
    assert 0 < run["real_time_factor_pool"] <= run["real_time_factor"] + 0.01
