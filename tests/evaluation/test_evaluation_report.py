"""Tables, files and statistics of the evaluation, on hand-made records (no simulation)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from virtual_borders.errors import ConfigError
from virtual_borders.evaluation.dataset import load_dataset
from virtual_borders.evaluation.pipeline import select_maps
from virtual_borders.evaluation.report import (
    CSV_COLUMNS,
    linear_fit,
    method_stats,
    paired,
    render_report,
    summarize,
    teaching_time_fit,
    write_csv,
    write_summary,
)
from virtual_borders.evaluation.sweep import (
    ABLATION_CONFIGS,
    SWEEP_LEAD_M,
    SWEEP_SIGMA_XY_M,
    ablation_tasks,
    sweep_tasks,
)
from virtual_borders.evaluation.trials import (
    OUR_METHOD,
    PAPER_METHOD,
    Method,
    MethodScore,
    TrialRecord,
    TrialTask,
    failed_record,
    run_tasks,
)


def _record(length: float, trial: int, jaccard: dict[Method, float], success: bool = True,
            teaching_time: float = math.nan, config: str = "default",
            params: dict[str, float] | None = None) -> TrialRecord:
    scores = []
    for m in Method:
        if not success or m not in jaccard:
            scores.append(MethodScore(m, False, "collision at (1.00, 1.00) m" if not success else "no trail"))
            continue
        j = jaccard[m]
        scores.append(MethodScore(m, True, "", jaccard=j, iou=1 - 10 * (1 - j), iou_map=j,
                                  deviation_mean_m=(1 - j), deviation_max_m=3 * (1 - j), side_correct=True,
                                  learned_length_m=length, vertices=8,
                                  polygon=np.array([[0, 0], [1, 0], [1, 1.0]])))
    empty = np.zeros((0, 2))
    reason = "done: border taught" if success else "collision at (1.00, 1.00) m"
    name = f"border_{round(length):02d}m"
    return TrialRecord("main", config, dict(params or {}), name, trial, 100 * round(length) + trial,
                       length, "inside", True, success, reason, teaching_time, 60.0, 2.0, 900, tuple(scores),
                       empty, empty, empty)


@pytest.fixture
def records() -> list[TrialRecord]:
    out = []
    for length in (4.0, 13.0):
        for k in range(1, 4):
            j_paper = 0.99 - 0.001 * k - (0.01 if length == 13 else 0)
            out.append(_record(length, k, {PAPER_METHOD: j_paper, Method.PATH_EXACT: j_paper,
                                           OUR_METHOD: j_paper + 0.004},
                               teaching_time=10.0 * length + 20 + k))
    out.append(_record(13.0, 4, {}, success=False))
    return out


def test_stats_count_failures_and_ignore_their_values(records: list[TrialRecord]) -> None:
    s = method_stats(records, PAPER_METHOD, "jaccard")
    assert s.n == 6 and s.failed == 1
    assert s.min == pytest.approx(0.977) and s.max == pytest.approx(0.989)
    t = method_stats(records, Method.TRAIL_PAPER, "jaccard")
    assert t.n == 0 and t.failed == 7 and math.isnan(t.mean)


def test_linear_fit_and_paired_difference(records: list[TrialRecord]) -> None:
    fit = linear_fit([4, 5, 6, 7], [60, 73, 86, 99])
    assert fit.slope == pytest.approx(13.0) and fit.intercept == pytest.approx(8.0) and fit.r2 == pytest.approx(1.0)
    tt = teaching_time_fit(records)
    assert tt.n == 6 and tt.slope == pytest.approx(10.0)
    d = paired(records, OUR_METHOD, PAPER_METHOD, "jaccard")
    assert d.n == 6 and d.mean == pytest.approx(0.004) and d.better == 6
    dev = paired(records, OUR_METHOD, PAPER_METHOD, "deviation_mean_m")
    assert dev.mean == pytest.approx(-0.004) and dev.better == 6


def test_csv_has_a_row_per_trial_and_method(tmp_path: Path, records: list[TrialRecord]) -> None:
    path = tmp_path / "results.csv"
    write_csv(path, records)
    with path.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(records) * len(Method)
    assert tuple(rows[0]) == CSV_COLUMNS
    failed = [r for r in rows if r["trial_success"] == "false"]
    assert len(failed) == len(Method)
    assert all(r["method_ok"] == "false" and r["jaccard"] == "" and "collision" in r["reason"] for r in failed)
    first = rows[0]
    assert first["method"] == Method.PAPER.value and float(first["jaccard"]) == pytest.approx(0.989)


def test_summary_and_report_show_failures_and_only_known_paper_numbers(
    tmp_path: Path, records: list[TrialRecord]
) -> None:
    summary = summarize(records, run={"main_wall_time_s": 12.5, "workers": 2})
    write_summary(tmp_path / "summary.json", summary)
    doc = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))
    assert doc["failed_trials"] == 1 and doc["trials"] == 7
    assert doc["failures"][0]["map"] == "border_13m"
    assert doc["overall"][PAPER_METHOD.value]["failed"] == 1
    assert doc["per_map"]["border_04m"]["paper_jaccard_avg"] == 0.992
    assert doc["targets"]["ours_no_failed_trial"]["met"] is False
    assert doc["targets"]["wall_time"]["met"] is True
    text = render_report(records, (), (), {"main_wall_time_s": 12.5, "workers": 2, "cpu_count": 2}, {})
    assert "99.2" in text and "96.9" in text and "97.9" in text
    assert "| border_13m | 4 | 1304 | collision" in text
    assert "**missed**" in text  # ours has a failed trial
    # No per-map paper numbers are invented: only the 4 m and 13 m rows carry one.
    table = text.split("## Table I")[1].split("##")[0]
    rows = [ln for ln in table.splitlines() if ln.startswith("| border_")]
    assert [r.split(" | ")[4] for r in rows] == ["99.2", "96.9"]


def test_the_other_teacher_style_gets_its_table_and_summary(records: list[TrialRecord]) -> None:
    import dataclasses

    # The same trials with the other style: the paper's method better, ours worse.
    def shifted(rec: TrialRecord) -> TrialRecord:
        scores = tuple(
            dataclasses.replace(sc, jaccard=sc.jaccard + (0.005 if sc.method.source.value == "robot_path" else -0.02))
            if sc.ok else sc
            for sc in rec.scores
        )
        return dataclasses.replace(rec, experiment="guide", config="teacher guide", scores=scores)

    other = [shifted(r) for r in records]
    run = {"main_wall_time_s": 12.5, "workers": 2, "cpu_count": 2, "teacher_style": "walk", "other_style": "guide"}
    doc = summarize(records, run=run, other=other)
    block = doc["other_style"]
    assert block["teacher_style"] == "guide" and block["trials"] == 7 and block["failed_trials"] == 1
    paper_main = doc["overall"][PAPER_METHOD.value]["jaccard"]["mean"]
    assert block["overall"][PAPER_METHOD.value]["jaccard"]["mean"] == pytest.approx(paper_main + 0.005)
    assert "wall_time" not in block["targets"]
    text = render_report(records, (), (), run, {}, other=other)
    assert "teacher style `walk`" in text
    section = text.split("## The teacher's style: `walk` (main run) vs `guide`")[1].split("\n## ")[0]
    rows = [ln for ln in section.splitlines() if ln.startswith("| `")]
    assert [r.split(" | ")[0] for r in rows[:4]] == ["| `walk`", "| `walk`", "| `guide`", "| `guide`"]
    paper_guide = method_stats(other, PAPER_METHOD, "jaccard").mean
    assert f"{100 * paper_guide:.2f}" in rows[2]
    assert "With the `guide` teacher on the same trials the paper's method averages" in text
    # Without the other run there is no such section.
    assert "## The teacher's style" not in render_report(records, (), (), run, {})


def test_a_flipped_side_is_explained(records: list[TrialRecord]) -> None:
    import dataclasses

    rec = records[0]
    scores = tuple(dataclasses.replace(sc, side_correct=False) if sc.method.source.value == "robot_path" else sc
                   for sc in rec.scores)
    flipped = [dataclasses.replace(rec, scores=scores), *records[1:]]
    text = render_report(flipped, (), (), {"main_wall_time_s": 1.0}, {})
    assert "The paper's method kept off the wrong side in 1 of 7 trials (1 of them keep-off areas; maps border_04m)" \
        in text
    assert "the right one in 5 of 7" in text
    assert "keep-off points disagree" not in text
    # Only the paper's keep-off point on the wrong side: the two points disagree once.
    scores = tuple(dataclasses.replace(sc, side_correct=False) if sc.method is PAPER_METHOD else sc
                   for sc in rec.scores)
    text = render_report([dataclasses.replace(rec, scores=scores), *records[1:]], (), (), {}, {})
    assert "the two keep-off points disagree in 1 of 7 trials (the exact one right in 1 of them)" in text


def test_plots_are_written(tmp_path: Path, records: list[TrialRecord]) -> None:
    from virtual_borders.evaluation import plots

    maps = select_maps(load_dataset(), ["4", "13"])
    plots.plot_teaching_time(tmp_path / "t.png", records)
    plots.plot_accuracy(tmp_path / "a.png", records)
    plots.plot_gallery(tmp_path / "g.png", records, maps)
    sweep = [_record(4.0, 1, {PAPER_METHOD: 0.99 - s, OUR_METHOD: 0.995 - s}, config=f"s{s}",
                     params={"sigma_xy_m": s}) for s in (0.0, 0.03)]
    sweep += [_record(4.0, 1, {PAPER_METHOD: 0.99, OUR_METHOD: 0.99}, config=f"l{v}", params={"lead_m": v})
              for v in (0.5, 0.8)]
    plots.plot_sweep(tmp_path / "s.png", sweep)
    plots.plot_ablation(tmp_path / "b.png", sweep)
    for name in ("t", "a", "g", "s", "b"):
        assert (tmp_path / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_sweep_and_ablation_tasks_are_paired_and_share_the_default() -> None:
    maps = select_maps(load_dataset(), ["4", "5"])
    st = sweep_tasks(maps, 1)
    assert len(st) == 2 * (len(SWEEP_SIGMA_XY_M) + len(SWEEP_LEAD_M))
    assert {t.trial for t in st} == {1}
    defaults = [t for t in st if not t.overrides]
    assert len(defaults) == 2 * 2  # sigma 3 cm and lead 0.8 m are the default run
    assert len({t.key for t in defaults}) == 2
    at = ablation_tasks(maps, 1)
    assert len(at) == 2 * len(ABLATION_CONFIGS)
    off = next(t for t in at if t.config == "no noise at all")
    assert off.overrides["noise"]["localization"]["sigma_xy_m"] == 0.0
    assert off.overrides["teacher"]["placement_noise_m"] == 0.0
    with pytest.raises(ConfigError, match="--maps"):
        select_maps(maps, ["99"])


def test_a_trial_that_cannot_run_is_a_failed_record_not_an_exception() -> None:
    m = select_maps(load_dataset(), ["4"])[0]
    bad = TrialTask("main", "default", m, 1, {"robot": {"radius_m": -1.0}})
    [rec] = run_tasks([bad], workers=1)
    assert not rec.success and rec.reason.startswith("error: ConfigError")
    assert all(not s.ok for s in rec.scores)
    assert failed_record(bad, "x").seed == 401


def test_corner_deviation_tells_corners_from_edges() -> None:
    import dataclasses

    from virtual_borders.evaluation.report import corner_deviation

    truth = np.array([[0, 0], [3.0, 0], [3.0, 3.0], [0, 3.0]])
    # The learned border bulges 0.3 m outwards past one corner and is exact elsewhere.
    learned = np.array([[0, 0], [3.3, 0], [3.3, -0.0], [3.0, 0.3], [3.0, 3.0], [0, 3.0]])
    rec = _record(12.0, 1, {PAPER_METHOD: 0.99})
    scores = tuple(dataclasses.replace(s, polygon=learned) if s.method is PAPER_METHOD else s for s in rec.scores)
    rec = dataclasses.replace(rec, scores=scores)
    near, far = corner_deviation([rec], {rec.map_name: truth}, PAPER_METHOD)
    assert near > 0.01 and far == pytest.approx(0.0, abs=1e-9)


def test_noise_bullet_tells_interaction_error_from_noise() -> None:
    # The paper's method as bad without noise as with it (0.01 -> 0.0099 of Jaccard loss), ours
    # three times better without the localization error.
    def rec(config: str, paper: float, ours: float) -> TrialRecord:
        return _record(4.0, 1, {PAPER_METHOD: paper, Method.PATH_EXACT: paper, OUR_METHOD: ours}, config=config)

    ablation = [rec("all noise (default)", 0.90, 0.97), rec("no localization error", 0.90, 0.99),
                rec("no noise at all", 0.901, 0.995)]
    text = render_report(ablation[:1], (), ablation, {}, {})
    assert "still deviates 9.90 cm (99 % of its default 10.00 cm): most of it is the human-robot interaction" in text
    assert "Ours deviates 3.00 cm by default, 1.00 cm without the localization error and 0.50 cm" in text
