"""Statistics, tables, CSV, summary and report of an evaluation, on hand-made records."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from virtual_borders.errors import ConfigError
from virtual_borders.evaluation.dataset import load_dataset
from virtual_borders.evaluation.markdown import render_report
from virtual_borders.evaluation.pipeline import select_maps
from virtual_borders.evaluation.report import CSV_COLUMNS, FLOOR_LABEL, summarize, write_csv, write_summary
from virtual_borders.evaluation.statistics import (
    cause_counts,
    floor_gap,
    linear_fit,
    method_stats,
    paired,
    style_targets,
    teaching_time_fit,
)
from virtual_borders.evaluation.sweep import (
    ABLATION_CONFIGS,
    PACE_LEVELS_M_S,
    SWEEP_LEAD_M,
    SWEEP_SIGMA_XY_M,
    ablation_tasks,
    pace_tasks,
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
    nearest_on_polygon,
    run_tasks,
)

UNCHANGED_REGION_IOU = 0.0  # a keep-off area on an unchanged map


def _record(length: float, trial: int, region: dict[Method, float], cause: str = "done",
            teaching_time: float = math.nan, config: str = "walk", floor: float = 0.95,
            params: dict[str, float] | None = None, experiment: str = "main") -> TrialRecord:
    scores = []
    broken = cause not in ("done", "wrong_side")
    for m in Method.all():
        if broken or m not in region:
            why = "collision at (1.00, 1.00) m" if broken else "no trail"
            scores.append(MethodScore(m, False, why, jaccard=0.96, iou=0.0, region_iou=UNCHANGED_REGION_IOU,
                                      cause=cause if broken else "no_border"))
            continue
        r = region[m]
        ok = not (cause == "wrong_side" and m == OUR_METHOD)
        scores.append(MethodScore(m, ok, "" if ok else "wrong side", jaccard=0.99 + 0.01 * r if ok else 0.96,
                                  iou=r, iou_map=r, region_iou=r if ok else UNCHANGED_REGION_IOU,
                                  cause="done" if ok else "wrong_side", deviation_mean_m=(1 - r) / 10,
                                  deviation_max_m=3 * (1 - r) / 10, side_correct=ok, learned_length_m=length,
                                  vertices=8, polygon=np.array([[0, 0], [1, 0], [1, 1.0]])))
    fl = MethodScore(OUR_METHOD, True, "", jaccard=0.999, region_iou=floor, deviation_mean_m=0.01)
    empty = np.zeros((0, 2))
    success = cause == "done"
    return TrialRecord(experiment, config, dict(params or {}), f"border_{round(length):02d}m", trial,
                       100 * round(length) + trial, length, "inside", True, success,
                       "done: border taught" if success else cause, teaching_time, 60.0, 2.0, 900, tuple(scores),
                       empty, empty, empty, cause=cause, floor=fl)


@pytest.fixture
def records() -> list[TrialRecord]:
    out = []
    for length in (4.0, 13.0):
        for k in range(1, 4):
            r = 0.9 - 0.01 * k
            out.append(_record(length, k, {PAPER_METHOD: r - 0.3, Method.PATH_EXACT: r - 0.2, OUR_METHOD: r},
                               teaching_time=10.0 * length + 20 + k))
    out.append(_record(13.0, 4, {}, cause="collision"))
    out.append(_record(13.0, 5, {OUR_METHOD: 0.9, PAPER_METHOD: 0.5}, cause="wrong_side"))
    return out


def test_failures_count_in_the_mean_and_the_min_with_their_cause(records: list[TrialRecord]) -> None:
    st = method_stats(records, OUR_METHOD, "region_iou")
    assert st.n == len(records) and st.failed == 2
    assert st.min == UNCHANGED_REGION_IOU
    ok = [0.9 - 0.01 * k for _ in range(2) for k in range(1, 4)]
    assert st.mean == pytest.approx(sum(ok) / len(records))
    causes = cause_counts(records, OUR_METHOD)
    assert causes["collision"] == 1 and causes["wrong_side"] == 1 and sum(causes.values()) == 2
    # The paper's method kept the right side on the trial where the default did not.
    assert cause_counts(records, PAPER_METHOD)["wrong_side"] == 0
    assert method_stats(records, None, "region_iou").mean == pytest.approx(0.95)
    assert floor_gap(records, OUR_METHOD) == pytest.approx(st.mean - 0.95)


def test_targets_say_missed_and_name_the_failures(records: list[TrialRecord]) -> None:
    t = {x.name: x for x in style_targets("walk", records, OUR_METHOD)}
    assert t["walk: min region IoU"].met is False
    assert t["walk: wrong side kept off"].measured == "1" and t["walk: wrong side kept off"].met is False
    assert t["walk: collisions"].met is False
    assert t["walk: failed trials"].measured == f"2 of {len(records)}"


def test_linear_fit_and_paired_difference(records: list[TrialRecord]) -> None:
    fit = teaching_time_fit(records)
    assert fit.n == 6 and fit.slope == pytest.approx(10.0) and fit.intercept == pytest.approx(22.0)
    assert math.isnan(linear_fit([1.0], [2.0]).slope)
    d = paired(records, OUR_METHOD, PAPER_METHOD, "region_iou")
    assert d.n == 6 and d.mean == pytest.approx(0.3) and d.better == 6


def test_csv_has_a_row_per_trial_and_method_and_the_floor(tmp_path: Path, records: list[TrialRecord]) -> None:
    write_csv(tmp_path / "r.csv", records)
    with (tmp_path / "r.csv").open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == list(CSV_COLUMNS)
    assert len(rows) == len(records) * (len(Method.all()) + 1)
    assert sum(r["method"] == FLOOR_LABEL for r in rows) == len(records)
    crash = [r for r in rows if r["trial_cause"] == "collision" and r["method"] == OUR_METHOD.value]
    assert crash[0]["cause"] == "collision" and crash[0]["region_iou"] == "0.000000"


def test_summary_and_report_hold_every_style_the_floor_and_the_missed_targets(
    tmp_path: Path, records: list[TrialRecord]
) -> None:
    guide = [_record(4.0, k, {OUR_METHOD: 0.95, PAPER_METHOD: 0.95}, config="guide") for k in (1, 2)]
    by_style = {"walk": records, "guide": guide}
    pace = [_record(4.0, 1, {OUR_METHOD: 0.8}, config=f"walk {v:g} m/s", params={"pace_m_s": v},
                    experiment="pace") for v in (0.1, 0.3)]
    run = {"command": "vborders evaluate --full", "main_wall_time_s": 120.0, "workers": 2, "cpu_count": 2,
           "simulated_s": 900.0, "real_time_factor": 25.0}
    summary = summarize(by_style, pace, (), (), run)
    write_summary(tmp_path / "s.json", summary)
    doc = json.loads((tmp_path / "s.json").read_text())
    assert set(doc["styles"]) == {"walk", "guide"}
    walk = doc["styles"]["walk"]["methods"][OUR_METHOD.value]
    assert walk["causes"]["collision"] == 1 and walk["region_iou"]["min"] == 0.0
    assert doc["styles"]["walk"]["floor"]["region_iou"]["mean"] == pytest.approx(0.95)
    pace_target = next(t for t in doc["targets"] if t["name"].startswith("walk at 0.3"))
    assert pace_target["met"] is False and "(1 trials)" in pace_target["measured"]
    text = render_report(by_style, pace, (), (), run, {})
    assert "## Targets" in text and "**missed**" in text and "targets are missed:" in text
    assert "localization floor" in text and "gap to floor" in text
    assert "`guide`" in text and "## Teacher pace" in text
    assert "Wall time of the 10 main trials: 120 s" in text
    for cause in ("wrong side", "collision", "session failed", "time limit"):
        assert cause in text


def test_plots_are_written(tmp_path: Path, records: list[TrialRecord]) -> None:
    from virtual_borders.evaluation import plots

    maps = select_maps(load_dataset(), ["4", "13"])
    plots.plot_teaching_time(tmp_path / "t.png", records)
    plots.plot_accuracy(tmp_path / "a.png", records)
    plots.plot_gallery(tmp_path / "g.png", records, maps)
    pace = [_record(4.0, 1, {OUR_METHOD: 0.9 - v}, config=f"{s} {v:g} m/s", params={"pace_m_s": v})
            for s in ("walk", "novice") for v in (0.1, 0.3)]
    plots.plot_pace(tmp_path / "p.png", pace)
    for name in ("t", "a", "g", "p"):
        assert (tmp_path / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_sweep_ablation_and_pace_tasks_are_paired_and_share_the_default() -> None:
    maps = select_maps(load_dataset(), ["4", "5"])
    st = sweep_tasks(maps, 1)
    assert len(st) == 2 * (len(SWEEP_SIGMA_XY_M) + len(SWEEP_LEAD_M))
    assert {t.trial for t in st} == {1}
    at = ablation_tasks(maps, 1)
    assert len(at) == 2 * len(ABLATION_CONFIGS)
    pt = pace_tasks(maps, 1)
    assert len(pt) == 2 * 2 * len(PACE_LEVELS_M_S)
    # WALK at its default pace is the main run's task exactly (run once).
    walk_default = [t for t in pt if t.config == "walk 0.2 m/s"]
    assert all(t.overrides == {"teacher": {"style": "walk"}} for t in walk_default)
    novice = next(t for t in pt if t.config == "novice 0.4 m/s")
    assert novice.overrides["teacher"]["novice"] == {"speed_min_m_s": 0.2, "speed_max_m_s": 0.6000000000000001}
    with pytest.raises(ConfigError, match="--maps"):
        select_maps(maps, ["99"])


def test_a_trial_that_cannot_run_is_a_failed_record_not_an_exception() -> None:
    m = select_maps(load_dataset(), ["4"])[0]
    bad = TrialTask("main", "walk", m, 1, {"robot": {"radius_m": -1.0}})
    [rec] = run_tasks([bad], workers=1)
    assert not rec.success and rec.reason.startswith("error: ConfigError") and rec.cause == "error"
    assert all(not s.ok for s in rec.scores)
    assert failed_record(bad, "x").seed == 401


def test_every_border_source_is_a_method() -> None:
    from virtual_borders.teaching.config import BorderSource, KeepOffMethod

    assert len(Method.all()) == len(BorderSource) * len(KeepOffMethod)
    assert Method.parse(OUR_METHOD.value) == OUR_METHOD


def test_nearest_on_polygon() -> None:
    square = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
    pts = np.array([[1.0, -0.5], [2.5, 1.0], [1.0, 1.2], [np.nan, 0.0]])
    out = nearest_on_polygon(pts, square)
    assert np.allclose(out[:3], [[1.0, 0.0], [2.0, 1.0], [1.0, 2.0]])
    assert np.isnan(out[3]).all()


def test_the_report_names_the_maps_its_borders_lie_on() -> None:
    from virtual_borders.evaluation.markdown import _section_intro

    lab = "\n".join(_section_intro({}, {}))
    assert "in the built-in 6.1 m x 3.5 m lab" in lab
    other = "\n".join(_section_intro({}, {"maps": ["depot.yaml", "tb3_sandbox.yaml"]}))
    assert "on the maps `depot.yaml`, `tb3_sandbox.yaml`" in other and "6.1 m x 3.5 m" not in other
