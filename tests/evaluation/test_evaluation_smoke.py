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


def _comparable(rec: TrialRecord) -> tuple[object, ...]:
    """Everything of a record except the wall-clock time."""
    return (
        rec.map_name, rec.trial, rec.seed, rec.success, rec.reason, rec.teaching_time_s, rec.sim_time_s, rec.frames,
        tuple((s.method, s.ok, s.reason, s.jaccard, s.iou, s.deviation_mean_m, s.side_correct) for s in rec.scores),
    )


@pytest.mark.slow
def test_evaluate_two_trials_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "eval"
    result = evaluate(EvaluationOptions(out=out, trials=2, workers=1, maps=("4",), progress=False))
    assert len(result.main) == 2
    for rec in result.main:
        assert not rec.reason.startswith("error:"), rec.reason
        assert rec.success, rec.reason
        # The protocol's teacher walks the border: the marker trail follows it closely, the robot,
        # cutting corners, gives a border too (how good is what the report measures).
        ours = rec.score(Method.TRAIL_EXACT)
        assert ours.ok and ours.side_correct
        assert 0.98 < ours.jaccard <= 1.0
        assert rec.score(Method.PAPER).ok
    for name in ("results.csv", "summary.json", "report.md", "teaching_time.png", "accuracy.png", "borders.png",
                 "dataset.png"):
        assert (out / name).is_file(), name
    with (out / "results.csv").open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 * len(Method)
    assert {r["trial"] for r in rows} == {"1", "2"}
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["trials"] == 2 and summary["failed_trials"] == 0
    assert summary["per_map"]["border_04m"]["paper_jaccard_avg"] == 0.992
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "Table I" in report and "Wall time of the 2-trial run" in report

    # Same seeds, two worker processes: the same records (wall time apart).
    m = select_maps(load_dataset(), ["4"])[0]
    walk = {"teacher": {"style": "walk"}}
    again = run_tasks([TrialTask("main", "default", m, k, walk) for k in (1, 2)], workers=2)
    assert [_comparable(r) for r in again] == [_comparable(r) for r in result.main]


def test_evaluate_rejects_bad_arguments(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["evaluate", "--trials", "0", "--no-progress"]) == 2
    assert "--trials: expected an integer >= 1, got 0" in capsys.readouterr().err
    assert main(["evaluate", "--maps", "42", "--no-progress", "--out", "/nonexistent/never"]) == 2
    assert "--maps" in capsys.readouterr().err
