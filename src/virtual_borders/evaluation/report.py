"""The machine-readable outputs of an evaluation: results.csv (and the other CSVs) and
summary.json. The statistics are in ``statistics``, the tables in ``tables``, the Markdown
report in ``markdown``.

Figures, and what they mean:

* **paper-Jaccard** is the paper's figure, "equal cells / all cells" of the posterior against
  the ground truth (prior + the true border), over the whole map; kept for comparison;
* **region IoU** (``sim.metrics``) is the IoU of the border's own region over the prior's free
  cells: what shows a failure (an unchanged map scores 0 for a keep-off area);
* **deviation** is the mean (and max) distance between the learned and the true border lines.

A failed method on a trial (trial failed, no border, wrong side) is scored with the unchanged map
and counts in every mean and min; its cause is listed.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..io.atomic import atomic_write_text
from .statistics import (
    STYLE_TARGETS,
    Target,
    cause_counts,
    cost_targets,
    floor_gap,
    group_by_config,
    group_by_map,
    method_stats,
    pace_target,
    style_targets,
    teaching_time_fit,
)
from .trials import OUR_METHOD, PAPER_METHOD, Method, MethodScore, TrialRecord

# The paper's results (Sprute et al. 2017, section V, Table I and Fig. 5). Only the 4 m and 13 m
# per-map averages are known; the others are not invented.
PAPER_JACCARD_AVG = 0.979
PAPER_JACCARD_MIN = 0.960
PAPER_JACCARD_MAX = 0.996
PAPER_MAP_AVG: dict[int, float] = {4: 0.992, 13: 0.969}
PAPER_TEACHING_TIME_S: dict[int, float] = {4: 59.0, 13: 176.0}

FLOOR_LABEL = "localization_floor"

CSV_COLUMNS = (
    "experiment", "config", "map", "length_m", "keep_off", "convex", "trial", "seed", "method",
    "border_source", "keep_off_method", "trial_cause", "trial_success", "method_ok", "cause", "reason",
    "jaccard", "region_iou", "iou", "iou_map", "deviation_mean_cm", "deviation_max_cm", "side_correct",
    "learned_length_m", "vertices", "teaching_time_s", "sim_time_s", "wall_time_s", "frames", "params",
)


def _f(x: float | None, digits: int = 6) -> str:
    return "" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def _row(r: TrialRecord, s: MethodScore, label: str, source: str, keep_off: str) -> dict[str, str]:
    return {
        "experiment": r.experiment,
        "config": r.config,
        "map": r.map_name,
        "length_m": _f(r.border_length_m, 4),
        "keep_off": r.keep_off,
        "convex": str(r.convex).lower(),
        "trial": str(r.trial),
        "seed": str(r.seed),
        "method": label,
        "border_source": source,
        "keep_off_method": keep_off,
        "trial_cause": r.cause,
        "trial_success": str(r.success).lower(),
        "method_ok": str(s.ok).lower(),
        "cause": "done" if s.ok else s.cause,
        "reason": s.reason if not s.ok else "",
        "jaccard": _f(s.jaccard),
        "region_iou": _f(s.region_iou),
        "iou": _f(s.iou),
        "iou_map": _f(s.iou_map),
        "deviation_mean_cm": _f(100 * s.deviation_mean_m, 3),
        "deviation_max_cm": _f(100 * s.deviation_max_m, 3),
        "side_correct": "" if s.side_correct is None else str(s.side_correct).lower(),
        "learned_length_m": _f(s.learned_length_m, 4),
        "vertices": str(s.vertices),
        "teaching_time_s": _f(r.teaching_time_s, 3),
        "sim_time_s": _f(r.sim_time_s, 3),
        "wall_time_s": _f(r.wall_time_s, 2),
        "frames": str(r.frames),
        "params": json.dumps(dict(r.params), sort_keys=True) if r.params else "",
    }


def csv_rows(records: Sequence[TrialRecord]) -> list[dict[str, str]]:
    """One row per trial per method (a failed trial has a row for every method, each failed),
    and one for the trial's localization floor (method ``localization_floor``)."""
    rows = []
    for r in records:
        for s in r.scores:
            rows.append(_row(r, s, s.method.value, s.method.source.value, s.method.keep_off.value))
        if r.floor is not None:
            rows.append(_row(r, r.floor, FLOOR_LABEL, "true_cube_path", "true_side"))
    return rows


def write_csv(path: Path, records: Sequence[TrialRecord]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(CSV_COLUMNS), lineterminator="\n")
    w.writeheader()
    w.writerows(csv_rows(records))
    atomic_write_text(path, buf.getvalue())


def method_block(records: Sequence[TrialRecord], method: Method) -> dict[str, Any]:
    """Every figure of one method over the records (failures scored with the unchanged map)."""
    return {
        "jaccard": method_stats(records, method, "jaccard").to_json(),
        "region_iou": method_stats(records, method, "region_iou").to_json(),
        "iou": method_stats(records, method, "iou").to_json(),
        "deviation_mean_cm": method_stats(records, method, "deviation_mean_m").to_json(100.0, 3),
        "gap_to_floor_region_iou": floor_gap(records, method),
        "failed": int(sum(1 for r in records if not r.score(method).ok)),
        "causes": cause_counts(records, method),
        "trials": len(records),
    }


def floor_block(records: Sequence[TrialRecord]) -> dict[str, Any]:
    return {
        "jaccard": method_stats(records, None, "jaccard").to_json(),
        "region_iou": method_stats(records, None, "region_iou").to_json(),
        "deviation_mean_cm": method_stats(records, None, "deviation_mean_m").to_json(100.0, 3),
    }


def style_block(records: Sequence[TrialRecord]) -> dict[str, Any]:
    fit = teaching_time_fit(records)
    per_map = {}
    for name, recs in group_by_map(records).items():
        per_map[name] = {
            "length_m": round(recs[0].border_length_m, 4),
            "keep_off": recs[0].keep_off,
            "paper_jaccard_avg": PAPER_MAP_AVG.get(round(recs[0].border_length_m)),
            "default": method_block(recs, OUR_METHOD),
            "floor": floor_block(recs),
        }
    return {
        "trials": len(records),
        "failed_trials": sum(1 for r in records if not r.success),
        "failures": [{"map": r.map_name, "trial": r.trial, "cause": r.cause, "reason": r.reason}
                     for r in records if not r.success],
        "methods": {m.value: method_block(records, m) for m in Method.all()},
        "floor": floor_block(records),
        "per_map": per_map,
        "teaching_time_fit": {"slope_s_per_m": fit.slope, "intercept_s": fit.intercept, "r2": fit.r2, "n": fit.n},
    }


def all_targets(by_style: Mapping[str, Sequence[TrialRecord]], pace: Sequence[TrialRecord],
                run: Mapping[str, Any]) -> list[Target]:
    """The issue's targets, for the default method, each with its measured value."""
    out: list[Target] = []
    for style, recs in by_style.items():
        out += style_targets(style, recs, OUR_METHOD)
    if pace or len(by_style) >= len(STYLE_TARGETS):
        out.append(pace_target(pace, OUR_METHOD))
    main = [r for recs in by_style.values() for r in recs]
    out += cost_targets(main, run.get("main_wall_time_s"), len(by_style))
    return out


def summarize(
    by_style: Mapping[str, Sequence[TrialRecord]],
    pace: Sequence[TrialRecord] = (),
    sweep: Sequence[TrialRecord] = (),
    ablation: Sequence[TrialRecord] = (),
    run: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The summary.json document (every figure of the report, machine-readable)."""
    run = dict(run or {})
    doc: dict[str, Any] = {
        "paper": {
            "jaccard": {"avg": PAPER_JACCARD_AVG, "min": PAPER_JACCARD_MIN, "max": PAPER_JACCARD_MAX},
            "per_map_jaccard_avg": {f"{k} m": v for k, v in PAPER_MAP_AVG.items()},
            "teaching_time_s": {"4 m (minimum)": PAPER_TEACHING_TIME_S[4], "13 m (maximum)": PAPER_TEACHING_TIME_S[13]},
        },
        "methods": {"paper": PAPER_METHOD.value, "default": OUR_METHOD.value,
                    "all": [m.value for m in Method.all()]},
        "region_iou_definition": (
            "T = prior-free cells inside the true polygon; L = newly occupied cells (keep-off area) or "
            "still-free cells (working area); failed trials scored with the unchanged map"
        ),
        "styles": {style: style_block(recs) for style, recs in by_style.items()},
        "targets": [t.to_json() for t in all_targets(by_style, pace, run)],
        "run": run,
    }
    for key, recs in (("pace", pace), ("sweep", sweep), ("ablation", ablation)):
        if recs:
            doc[key] = {
                config: {"params": dict(rs[0].params), "trials": len(rs),
                         "default": method_block(rs, OUR_METHOD), "paper": method_block(rs, PAPER_METHOD),
                         "floor": floor_block(rs)}
                for config, rs in group_by_config(recs).items()
            }
    return _clean(doc)


def _clean(obj: Any) -> Any:
    """JSON-safe: NaN and infinities become null, numpy scalars plain numbers."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        return round(f, 6) if math.isfinite(f) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def write_summary(path: Path, summary: Mapping[str, Any]) -> None:
    atomic_write_text(path, json.dumps(summary, indent=2, sort_keys=False) + "\n")
