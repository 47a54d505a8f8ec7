"""End to end through the evaluation machinery: two real simulated trials of the 4 m border."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from virtual_borders.cli import main
from virtual_borders.evaluation.dataset import load_dataset
from virtual_borders.evaluation.pipeline import EvaluationOptions, evaluate, select_maps
from virtual_borders.evaluation.trials import Method, TrialRecord, TrialTask, run_tasks


def _comparable(rec: TrialRecord) -> str:
    """Everything of a record except the wall-clock time (as text: NaN equals NaN there)."""
    return repr((
        rec.map_name, rec.trial, rec.seed, rec.success, rec.reason, rec.teaching_time_s, rec.sim_time_s, rec.frames,
        tuple((s.method, s.ok, s.reason, s.jaccard, s.region_iou, s.deviation_mean_m, s.side_correct)
              for s in rec.scores),
        None if rec.floor is None else rec.floor.region_iou,
    ))


@pytest.mark.slow
def test_evaluate_two_trials_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "eval"
    result = evaluate(EvaluationOptions(out=out, trials=2, workers=1, maps=("4",), progress=False))
    assert len(result.main) == 2
    for rec in result.main:
        assert not rec.reason.startswith("error:"), rec.reason
        # The protocol's teacher walks the border: every method is scored on the trial (how
        # good each is, is what the report measures), and the localization floor beside them.
        assert len(rec.scores) == len(Method.all())
        assert rec.floor is not None and rec.floor.ok and rec.floor.region_iou > 0.8
    for name in ("results.csv", "summary.json", "report.md", "teaching_time.png", "accuracy.png", "borders.png",
                 "dataset.png"):
        assert (out / name).is_file(), name
    with (out / "results.csv").open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 * (len(Method.all()) + 1)
    assert {r["trial"] for r in rows} == {"1", "2"}
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    walk = summary["styles"]["walk"]
    assert walk["trials"] == 2
    assert walk["per_map"]["border_04m"]["paper_jaccard_avg"] == 0.992
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "## Targets" in report and "Wall time of the 2 main trials" in report

    # Same seeds, two worker processes: the same records (wall time apart).
    m = select_maps(load_dataset(), ["4"])[0]
    walk = {"teacher": {"style": "walk"}}
    again = run_tasks([TrialTask("main", "walk", m, k, walk) for k in (1, 2)], workers=2)
    assert [_comparable(r) for r in again] == [_comparable(r) for r in result.main]


def test_evaluate_rejects_bad_arguments(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["evaluate", "--trials", "0", "--no-progress"]) == 2
    assert "--trials: expected an integer >= 1, got 0" in capsys.readouterr().err
    assert main(["evaluate", "--maps", "42", "--no-progress", "--out", "/nonexistent/never"]) == 2
    assert "--maps" in capsys.readouterr().err


def test_evaluate_all_styles_with_the_ideal_interface(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "eval"
    assert main(["evaluate", "--trials", "1", "--maps", "4", "--all-styles", "--interface", "ideal", "--workers", "1",
                 "--no-progress", "--no-plots", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "3 main trials" in printed and "targets:" in printed
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert list(summary["styles"]) == ["walk", "guide", "novice"]
    assert summary["run"]["interface"] == "ideal"
    with (out / "results.csv").open(newline="", encoding="utf-8") as fh:
        configs = {r["config"] for r in csv.DictReader(fh)}
    assert configs == {"walk", "guide", "novice"}


def test_a_seed_offset_runs_the_same_trials_with_other_seeds(tmp_path: Path) -> None:
    m = select_maps(load_dataset(), ["4"])[0]
    out = evaluate(EvaluationOptions(out=tmp_path / "eval", trials=2, workers=1, maps=("4",), progress=False,
                                     plots=False, overrides={"interface": "ideal"}, seed_offset=7000))
    assert [r.seed for r in out.main] == [m.trial(1).seed + 7000, m.trial(2).seed + 7000]
    assert out.summary["run"]["seed_offset"] == 7000
