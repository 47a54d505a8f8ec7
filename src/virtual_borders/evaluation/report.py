"""Tables and files of an evaluation: results.csv, summary.json, report.md (plots: ``plots``).

Figures, and what they mean:

* **Jaccard** is the paper's figure, "equal cells / all cells" of the posterior against the
  ground truth (prior + the true border), over the whole 6.1 m x 3.5 m lab grid;
* **IoU** is intersection over union of the occupied cells with the prior's occupied cells left
  out (``core.metrics.iou(posterior, truth, exclude=prior)``): only what the border added is
  compared, so unlike the Jaccard it does not credit the thousands of agreeing free cells;
* **deviation** is the mean (and max) distance between the learned and the true border lines.

Every statistic counts failed trials: they are listed as failed beside the averages of the
trials that gave a border, never left out silently.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.geometry import FloatArray, resample_polyline
from ..io.atomic import atomic_write_text
from .trials import OUR_METHOD, PAPER_METHOD, Method, TrialRecord

# The paper's results (Sprute et al. 2017, section V, Table I and Fig. 5), as DESIGN.md 3.1 gives
# them. Only the 4 m and 13 m per-map averages are known; the others are not invented.
PAPER_JACCARD_AVG = 0.979
PAPER_JACCARD_MIN = 0.960
PAPER_JACCARD_MAX = 0.996
PAPER_MAP_AVG: dict[int, float] = {4: 0.992, 13: 0.969}
PAPER_TEACHING_TIME_S: dict[int, float] = {4: 59.0, 13: 176.0}

# Targets of the evaluation issue.
TARGET_PAPER_BAND = (0.96, 0.996)
TARGET_OURS_JACCARD = 0.99
TARGET_OURS_IOU = 0.95
TARGET_WALL_TIME_S = 600.0


@dataclass(frozen=True)
class Stats:
    """Of the ``n`` trials that gave a value (``failed`` more did not): mean, min, max, std."""

    n: int
    failed: int
    mean: float
    min: float
    max: float
    std: float

    def to_json(self, scale: float = 1.0, digits: int = 6) -> dict[str, Any]:
        def r(x: float) -> float | None:
            return None if not math.isfinite(x) else round(x * scale, digits)

        return {"n": self.n, "failed": self.failed, "mean": r(self.mean), "min": r(self.min),
                "max": r(self.max), "std": r(self.std)}


def stats(values: Iterable[float], failed: int = 0) -> Stats:
    v = np.array([x for x in values if math.isfinite(x)], dtype=np.float64)
    if len(v) == 0:
        return Stats(0, failed, math.nan, math.nan, math.nan, math.nan)
    return Stats(len(v), failed, float(v.mean()), float(v.min()), float(v.max()), float(v.std()))


def method_stats(records: Sequence[TrialRecord], method: Method, metric: str) -> Stats:
    """Statistics of one ``MethodScore`` field over the records, failures counted."""
    vals = []
    failed = 0
    for r in records:
        s = r.score(method)
        if s.ok:
            vals.append(float(getattr(s, metric)))
        else:
            failed += 1
    return stats(vals, failed)


def group_by_map(records: Sequence[TrialRecord]) -> dict[str, list[TrialRecord]]:
    out: dict[str, list[TrialRecord]] = {}
    for r in sorted(records, key=lambda r: (r.border_length_m, r.map_name, r.trial)):
        out.setdefault(r.map_name, []).append(r)
    return out


def group_by_config(records: Sequence[TrialRecord]) -> dict[str, list[TrialRecord]]:
    out: dict[str, list[TrialRecord]] = {}
    for r in records:
        out.setdefault(r.config, []).append(r)
    return out


@dataclass(frozen=True)
class LinearFit:
    """y = slope · x + intercept over ``n`` points, with the coefficient of determination."""

    slope: float
    intercept: float
    r2: float
    n: int


def linear_fit(x: Sequence[float], y: Sequence[float]) -> LinearFit:
    xa = np.asarray(x, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    ok = np.isfinite(xa) & np.isfinite(ya)
    xa, ya = xa[ok], ya[ok]
    if len(xa) < 2 or np.ptp(xa) == 0:
        return LinearFit(math.nan, math.nan, math.nan, len(xa))
    slope, intercept = np.polyfit(xa, ya, 1)
    pred = slope * xa + intercept
    ss_res = float(np.sum((ya - pred) ** 2))
    ss_tot = float(np.sum((ya - ya.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else math.nan
    return LinearFit(float(slope), float(intercept), r2, len(xa))


def teaching_time_fit(records: Sequence[TrialRecord]) -> LinearFit:
    ok = [r for r in records if r.success and math.isfinite(r.teaching_time_s)]
    return linear_fit([r.border_length_m for r in ok], [r.teaching_time_s for r in ok])


@dataclass(frozen=True)
class Paired:
    """``method`` minus ``baseline`` on the trials where both gave a border."""

    n: int
    mean: float
    std: float
    better: int  # trials where ``method`` is better (higher, or lower for a deviation)


def paired(records: Sequence[TrialRecord], method: Method, baseline: Method, metric: str) -> Paired:
    lower_is_better = metric.startswith("deviation")
    diffs = []
    for r in records:
        a, b = r.score(method), r.score(baseline)
        if a.ok and b.ok:
            diffs.append(float(getattr(a, metric)) - float(getattr(b, metric)))
    d = np.asarray(diffs)
    if len(d) == 0:
        return Paired(0, math.nan, math.nan, 0)
    better = int(np.count_nonzero(d < 0 if lower_is_better else d > 0))
    return Paired(len(d), float(d.mean()), float(d.std()), better)


# ----------------------------------------------------------------------------- results.csv

CSV_COLUMNS = (
    "experiment", "config", "map", "length_m", "keep_off", "convex", "trial", "seed", "method",
    "border_source", "keep_off_method", "trial_success", "method_ok", "reason", "jaccard", "iou",
    "iou_map", "deviation_mean_cm", "deviation_max_cm", "side_correct", "learned_length_m",
    "vertices", "teaching_time_s", "sim_time_s", "wall_time_s", "frames", "params",
)


def _f(x: float, digits: int = 6) -> str:
    return "" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def csv_rows(records: Sequence[TrialRecord]) -> list[dict[str, str]]:
    """One row per trial per method (a failed trial has a row for every method, each failed)."""
    rows = []
    for r in records:
        for s in r.scores:
            rows.append({
                "experiment": r.experiment,
                "config": r.config,
                "map": r.map_name,
                "length_m": _f(r.border_length_m, 4),
                "keep_off": r.keep_off,
                "convex": str(r.convex).lower(),
                "trial": str(r.trial),
                "seed": str(r.seed),
                "method": s.method.value,
                "border_source": s.method.source.value,
                "keep_off_method": s.method.keep_off.value,
                "trial_success": str(r.success).lower(),
                "method_ok": str(s.ok).lower(),
                "reason": s.reason if not s.ok else "",
                "jaccard": _f(s.jaccard),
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
            })
    return rows


def write_csv(path: Path, records: Sequence[TrialRecord]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(CSV_COLUMNS), lineterminator="\n")
    w.writeheader()
    w.writerows(csv_rows(records))
    atomic_write_text(path, buf.getvalue())


# ----------------------------------------------------------------------------- summary.json


def _method_block(records: Sequence[TrialRecord], method: Method) -> dict[str, Any]:
    sides = [r.score(method).side_correct for r in records if r.score(method).ok]
    return {
        "jaccard": method_stats(records, method, "jaccard").to_json(),
        "iou": method_stats(records, method, "iou").to_json(),
        "iou_map": method_stats(records, method, "iou_map").to_json(),
        "deviation_mean_cm": method_stats(records, method, "deviation_mean_m").to_json(100.0, 3),
        "deviation_max_cm": method_stats(records, method, "deviation_max_m").to_json(100.0, 3),
        "side_correct": int(sum(1 for s in sides if s)),
        "side_wrong": int(sum(1 for s in sides if s is False)),
        "failed": int(sum(1 for r in records if not r.score(method).ok)),
        "trials": len(records),
    }


def summarize(
    main: Sequence[TrialRecord],
    sweep: Sequence[TrialRecord] = (),
    ablation: Sequence[TrialRecord] = (),
    run: Mapping[str, Any] | None = None,
    other: Sequence[TrialRecord] = (),
) -> dict[str, Any]:
    """The summary.json document (every figure of the report, machine-readable). ``other``: the
    main trials rerun with the other teacher style (``run["other_style"]``), if any."""
    fit = teaching_time_fit(main)
    per_map = {}
    for name, recs in group_by_map(main).items():
        length = round(recs[0].border_length_m)
        tt = stats([r.teaching_time_s for r in recs if r.success], sum(1 for r in recs if not r.success))
        per_map[name] = {
            "length_m": round(recs[0].border_length_m, 4),
            "keep_off": recs[0].keep_off,
            "convex": recs[0].convex,
            "paper_jaccard_avg": PAPER_MAP_AVG.get(length),
            "teaching_time_s": tt.to_json(digits=3),
            "methods": {m.value: _method_block(recs, m) for m in Method},
        }
    comparisons = {}
    for m in Method:
        if m is PAPER_METHOD:
            continue
        comparisons[f"{m.value} - {PAPER_METHOD.value}"] = {
            metric: vars(paired(main, m, PAPER_METHOD, metric))
            for metric in ("jaccard", "iou", "deviation_mean_m")
        }
    doc: dict[str, Any] = {
        "paper": {
            "jaccard": {"avg": PAPER_JACCARD_AVG, "min": PAPER_JACCARD_MIN, "max": PAPER_JACCARD_MAX},
            "per_map_jaccard_avg": {f"{k} m": v for k, v in PAPER_MAP_AVG.items()},
            "teaching_time_s": {"4 m (minimum)": PAPER_TEACHING_TIME_S[4], "13 m (maximum)": PAPER_TEACHING_TIME_S[13]},
        },
        "methods": {
            "paper": PAPER_METHOD.value,
            "ours": OUR_METHOD.value,
            "all": [m.value for m in Method],
        },
        "iou_definition": "occupied cells (>= 65) of posterior and ground truth, the prior's occupied cells excluded",
        "trials": len(main),
        "failed_trials": sum(1 for r in main if not r.success),
        "failures": [{"map": r.map_name, "trial": r.trial, "reason": r.reason} for r in main if not r.success],
        "overall": {m.value: _method_block(main, m) for m in Method},
        "per_map": per_map,
        "comparisons": comparisons,
        "teaching_time_fit": {"slope_s_per_m": fit.slope, "intercept_s": fit.intercept, "r2": fit.r2, "n": fit.n},
        "targets": targets(main, run or {}),
        "run": dict(run or {}),
    }
    if sweep:
        doc["sweep"] = _config_table(sweep)
    if ablation:
        doc["ablation"] = _config_table(ablation)
    if other:
        ofit = teaching_time_fit(other)
        doc["other_style"] = {
            "teacher_style": (run or {}).get("other_style"),
            "trials": len(other),
            "failed_trials": sum(1 for r in other if not r.success),
            "overall": {m.value: _method_block(other, m) for m in Method},
            "teaching_time_fit": {"slope_s_per_m": ofit.slope, "intercept_s": ofit.intercept, "r2": ofit.r2,
                                  "n": ofit.n},
            "targets": {k: v for k, v in targets(other, {}).items() if k != "wall_time"},
        }
    return _clean(doc)


def _config_table(records: Sequence[TrialRecord]) -> dict[str, Any]:
    out = {}
    for config, recs in group_by_config(records).items():
        out[config] = {
            "params": dict(recs[0].params),
            "trials": len(recs),
            "failed_trials": sum(1 for r in recs if not r.success),
            "methods": {m.value: _method_block(recs, m) for m in Method},
        }
    return out


def targets(main: Sequence[TrialRecord], run: Mapping[str, Any]) -> dict[str, Any]:
    """The issue's targets, each with the measured value and whether it is met."""
    pj = method_stats(main, PAPER_METHOD, "jaccard")
    oj = method_stats(main, OUR_METHOD, "jaccard")
    oi = method_stats(main, OUR_METHOD, "iou")
    ours_failed = oj.failed
    wall = run.get("main_wall_time_s")
    lo, hi = TARGET_PAPER_BAND
    return {
        "paper_method_jaccard_in_band": {
            "target": f"{100 * lo:.1f} % <= avg <= {100 * hi:.1f} %",
            "measured": pj.mean,
            "met": bool(math.isfinite(pj.mean) and lo <= pj.mean <= hi),
        },
        "ours_jaccard": {"target": f">= {100 * TARGET_OURS_JACCARD:.1f} %", "measured": oj.mean,
                         "met": bool(math.isfinite(oj.mean) and oj.mean >= TARGET_OURS_JACCARD)},
        "ours_iou": {"target": f">= {TARGET_OURS_IOU:.2f}", "measured": oi.mean,
                     "met": bool(math.isfinite(oi.mean) and oi.mean >= TARGET_OURS_IOU)},
        "ours_no_failed_trial": {"target": "0 failed", "measured": ours_failed, "met": ours_failed == 0},
        "wall_time": {
            "target": f"<= {TARGET_WALL_TIME_S:.0f} s for {len(main)} trials",
            "measured": wall,
            "met": None if wall is None else bool(wall <= TARGET_WALL_TIME_S),
        },
    }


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


# ----------------------------------------------------------------------------- report.md


def _pct(x: float | None, digits: int = 1) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{100 * x:.{digits}f}"


def _num(x: float | None, digits: int = 2) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def _cm(x: float | None, digits: int = 1) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{100 * x:.{digits}f}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]], align: str | None = None) -> str:
    al = align or ("l" + "r" * (len(header) - 1))
    sep = ["---:" if a == "r" else ":---" for a in al]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(sep) + " |"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def _failed_cell(s: Stats) -> str:
    return f"**{s.failed}**" if s.failed else "0"


def accuracy_table(main: Sequence[TrialRecord], metric: str, methods: Sequence[Method],
                   paper_column: bool) -> str:
    """Table I style: per map the length and min / max / avg of ``metric`` for each method."""
    fmt = {"jaccard": _pct, "iou": lambda x: _num(x, 3), "deviation_mean_m": _cm, "deviation_max_m": _cm}[metric]
    header = ["map", "shape", "keep off", "length (m)"]
    if paper_column:
        header.append("paper avg")
    for m in methods:
        short = "paper's method" if m is PAPER_METHOD else ("ours" if m is OUR_METHOD else m.value)
        header += [f"{short} min", "max", "avg", "failed"]
    rows = []
    groups = group_by_map(main)
    for name, recs in groups.items():
        length = recs[0].border_length_m
        row = [name, "convex" if recs[0].convex else "non-convex", recs[0].keep_off, f"{length:.2f}"]
        if paper_column:
            row.append(_pct(PAPER_MAP_AVG.get(round(length))))
        for m in methods:
            s = method_stats(recs, m, metric)
            row += [fmt(s.min), fmt(s.max), f"**{fmt(s.mean)}**", _failed_cell(s)]
        rows.append(row)
    total = ["**all**", "", "", ""]
    if paper_column:
        total.append(f"{_pct(PAPER_JACCARD_AVG)} (min {_pct(PAPER_JACCARD_MIN)}, max {_pct(PAPER_JACCARD_MAX)})")
    for m in methods:
        s = method_stats(main, m, metric)
        total += [fmt(s.min), fmt(s.max), f"**{fmt(s.mean)}**", _failed_cell(s)]
    rows.append(total)
    return _table(header, rows, "llll" + "r" * (len(header) - 4))


def methods_table(records: Sequence[TrialRecord]) -> str:
    rows = []
    for m in Method:
        j = method_stats(records, m, "jaccard")
        i = method_stats(records, m, "iou")
        d = method_stats(records, m, "deviation_mean_m")
        dm = method_stats(records, m, "deviation_max_m")
        sides = [r.score(m).side_correct for r in records if r.score(m).ok]
        role = " (paper)" if m is PAPER_METHOD else (" (ours)" if m is OUR_METHOD else "")
        rows.append([
            f"`{m.value}`{role}", m.title, f"{_pct(j.mean, 2)} ± {_pct(j.std, 2)}",
            f"{_num(i.mean, 3)} ± {_num(i.std, 3)}",
            f"{_cm(d.mean)} ± {_cm(d.std)}", _cm(dm.mean), f"{sum(1 for s in sides if s)}/{len(records)}",
            _failed_cell(j),
        ])
    return _table(["method", "what", "Jaccard % (mean ± sd)", "IoU", "deviation cm", "max dev. cm",
                   "side right", "failed"], rows, "llrrrrrr")


def paired_table(records: Sequence[TrialRecord]) -> str:
    rows = []
    for m in Method:
        if m is PAPER_METHOD:
            continue
        pj = paired(records, m, PAPER_METHOD, "jaccard")
        pi = paired(records, m, PAPER_METHOD, "iou")
        pd = paired(records, m, PAPER_METHOD, "deviation_mean_m")
        rows.append([
            f"`{m.value}`",
            f"{100 * pj.mean:+.2f} ± {100 * pj.std:.2f} (better in {pj.better}/{pj.n})" if pj.n else "—",
            f"{pi.mean:+.3f} ± {pi.std:.3f} (better in {pi.better}/{pi.n})" if pi.n else "—",
            f"{100 * pd.mean:+.2f} ± {100 * pd.std:.2f} (better in {pd.better}/{pd.n})" if pd.n else "—",
        ])
    return _table(["method − paper's, same trials", "Δ Jaccard (points)", "Δ IoU", "Δ deviation (cm)"], rows, "lrrr")


def config_table(records: Sequence[TrialRecord], methods: Sequence[Method]) -> str:
    header = ["configuration", "trials", "failed"]
    for m in methods:
        short = "paper's" if m is PAPER_METHOD else ("ours" if m is OUR_METHOD else m.value)
        header += [f"{short}: Jaccard %", "IoU", "dev. cm"]
    rows = []
    for config, recs in group_by_config(records).items():
        row = [config, str(len(recs)), str(sum(1 for r in recs if not r.success))]
        for m in methods:
            row += [_pct(method_stats(recs, m, "jaccard").mean, 2), _num(method_stats(recs, m, "iou").mean, 3),
                    _cm(method_stats(recs, m, "deviation_mean_m").mean, 2)]
        rows.append(row)
    return _table(header, rows, "l" + "r" * (len(header) - 1))


def teaching_time_table(main: Sequence[TrialRecord]) -> str:
    rows = []
    for name, recs in group_by_map(main).items():
        length = round(recs[0].border_length_m)
        t = stats([r.teaching_time_s for r in recs if r.success])
        paper = PAPER_TEACHING_TIME_S.get(length)
        rows.append([name, f"{recs[0].border_length_m:.2f}", _num(t.min, 1), _num(t.max, 1), f"**{_num(t.mean, 1)}**",
                     "—" if paper is None else f"{paper:.0f} ({'min' if length == 4 else 'max'})"])
    return _table(["map", "length (m)", "min (s)", "max (s)", "avg (s)", "paper (s)"], rows)


def improvement_table(main: Sequence[TrialRecord]) -> str:
    rows = []
    for m in Method:
        if m is PAPER_METHOD:
            continue
        j = method_stats(main, m, "jaccard")
        i = method_stats(main, m, "iou")
        met = (math.isfinite(j.mean) and j.mean >= TARGET_OURS_JACCARD and math.isfinite(i.mean)
               and i.mean >= TARGET_OURS_IOU and j.failed == 0)
        same = identical_to(main, m, PAPER_METHOD)
        role = " (ours)" if m is OUR_METHOD else ""
        rows.append([f"`{m.value}`{role}", f"{_pct(j.mean, 2)} %", _num(i.mean, 3), str(j.failed), _status(met),
                     "yes" if same else "no"])
    return _table(["method", "Jaccard", "IoU", "failed", "targets", "same border as the paper's on every trial"],
                  rows, "lrrrll")


def identical_to(records: Sequence[TrialRecord], a: Method, b: Method) -> bool:
    """Whether two methods gave the same cells on every trial (equal Jaccard and IoU, same failures)."""
    for r in records:
        sa, sb = r.score(a), r.score(b)
        if sa.ok != sb.ok:
            return False
        if sa.ok and (sa.jaccard != sb.jaccard or sa.iou != sb.iou):
            return False
    return True


def corner_deviation(records: Sequence[TrialRecord], borders: Mapping[str, FloatArray], method: Method,
                     radius_m: float = 0.5) -> tuple[float, float]:
    """Mean distance (m) of a method's learned border from the true one, split by where along the
    true border each learned point's nearest true point lies: within ``radius_m`` of a corner, or
    farther along an edge. Shows whether the error sits at the corners."""
    near: list[float] = []
    far: list[float] = []
    for r in records:
        s = r.score(method)
        truth = borders.get(r.map_name)
        if not s.ok or s.polygon is None or truth is None:
            continue
        corners = _corners(truth)
        pts = resample_polyline(s.polygon, 0.01)
        foot, d = _nearest_on_polygon(pts, truth)
        dc = np.min(np.hypot(foot[:, None, 0] - corners[None, :, 0], foot[:, None, 1] - corners[None, :, 1]), axis=1)
        near += d[dc <= radius_m].tolist()
        far += d[dc > radius_m].tolist()
    return (float(np.mean(near)) if near else math.nan, float(np.mean(far)) if far else math.nan)


def _nearest_on_polygon(points: FloatArray, polygon: FloatArray) -> tuple[FloatArray, FloatArray]:
    """For points (N, 2): the nearest point (N, 2) on the closed polygon's boundary and its distance (N,)."""
    a = np.asarray(polygon, dtype=np.float64)
    b = np.roll(a, -1, axis=0)
    ab = b - a
    ap = points[:, None, :] - a[None]
    t = np.clip(np.einsum("nij,ij->ni", ap, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18), 0.0, 1.0)
    q = a[None] + t[..., None] * ab[None]
    d = np.hypot(*(points[:, None, :] - q).transpose(2, 0, 1))
    k = np.argmin(d, axis=1)
    idx = np.arange(len(points))
    return q[idx, k], d[idx, k]


def _corners(polygon: FloatArray, min_turn_deg: float = 20.0) -> FloatArray:
    p = np.asarray(polygon, dtype=np.float64)
    a = p - np.roll(p, 1, axis=0)
    b = np.roll(p, -1, axis=0) - p
    turn = np.abs(np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], np.einsum("ij,ij->i", a, b)))
    c = p[turn > math.radians(min_turn_deg)]
    return c if len(c) else p


def observations(
    main: Sequence[TrialRecord],
    sweep: Sequence[TrialRecord],
    ablation: Sequence[TrialRecord],
    corners: Mapping[Method, tuple[float, float]],
    other: Sequence[TrialRecord] = (),
    styles: tuple[str, str] = ("walk", "guide"),
) -> list[str]:
    """Findings computed from the data (so the report's text cannot drift from its numbers).
    ``other``: the main trials with the other teacher style; ``styles``: (main's, other's)."""
    out: list[str] = []
    pj = method_stats(main, PAPER_METHOD, "jaccard")
    lo, hi = TARGET_PAPER_BAND
    if math.isfinite(pj.mean):
        where = "inside" if lo <= pj.mean <= hi else "outside"
        out.append(f"The paper's method averages {_pct(pj.mean, 2)} % in simulation, {where} the paper's range "
                   f"({_pct(lo)}–{_pct(hi)} %) and {100 * (pj.mean - PAPER_JACCARD_AVG):+.2f} points from its "
                   f"real-robot average of {_pct(PAPER_JACCARD_AVG)} %.")
    wrong = [r for r in main if r.score(PAPER_METHOD).ok and r.score(PAPER_METHOD).side_correct is False]
    if wrong:
        inside = sum(1 for r in wrong if r.keep_off == "inside")
        maps = sorted({r.map_name for r in wrong})
        out.append(f"The paper's method kept off the wrong side in {len(wrong)} of {len(main)} trials ({inside} of "
                   f"them keep-off areas; maps {', '.join(maps)}): the robot, cutting the corners, drove a loop "
                   "smaller than the border, and the point the person showed inside the border lies outside that "
                   "loop, so everything *but* the area is kept off. Its Jaccard there is that of an inverted map.")
    differ = [r for r in main if r.score(PAPER_METHOD).ok and r.score(Method.PATH_EXACT).ok
              and r.score(PAPER_METHOD).side_correct != r.score(Method.PATH_EXACT).side_correct]
    if differ:
        exact_right = sum(1 for r in differ if r.score(Method.PATH_EXACT).side_correct)
        out.append(f"On the robot's path the two keep-off points disagree in {len(differ)} of {len(main)} trials (the "
                   f"exact one right in {exact_right} of them): where the robot's loop passes close to the point the "
                   "person showed, the paper's point (along the robot's heading, at the marker's ground distance) "
                   "and the marker's 3-D position can fall on different sides of it.")
    if identical_to(main, Method.PATH_EXACT, PAPER_METHOD):
        sides = sum(1 for r in main if r.score(PAPER_METHOD).side_correct)
        if sides == len(main):
            out.append(f"The exact keep-off point changes nothing here: the paper's geometry already found the right "
                       f"side in {sides} of {len(main)} trials, and the side is all the keep-off point decides.")
        else:
            out.append(f"The exact keep-off point changes nothing here: on the robot's path both keep-off points "
                       f"fall on the same side in every trial (the right one in {sides} of {len(main)}); the side "
                       "is all the keep-off point decides, and where it is wrong, the border is.")
    for m in (OUR_METHOD, Method.TRAIL_PAPER):
        if m in corners and PAPER_METHOD in corners:
            (tn, tf), (pn, pf) = corners[m], corners[PAPER_METHOD]
            if math.isfinite(tn) and math.isfinite(tf):
                out.append(f"Where the error of `{m.value}` is: {100 * tn:.1f} cm mean distance within 0.5 m of a "
                           f"corner, {100 * tf:.1f} cm elsewhere (the robot path: {100 * pn:.1f} cm and "
                           f"{100 * pf:.1f} cm).")
                if pn > tn:
                    out.append("The robot path is worst at the corners, the marker trail is not: the person "
                               "walks the corner with the cube, and the robot, chasing the cube and stopping "
                               "short of it, cuts it (the paper's human-robot interaction error).")
            break
    fit = teaching_time_fit(main)
    if math.isfinite(fit.slope):
        from ..sim.teacher import TeacherConfig

        paper_slope = (PAPER_TEACHING_TIME_S[13] - PAPER_TEACHING_TIME_S[4]) / 9.0
        speeds = [r.border_length_m / r.teaching_time_s for r in main
                  if r.success and math.isfinite(r.teaching_time_s) and r.teaching_time_s > 0]
        out.append(f"Teaching time grows linearly with the border length, {fit.slope:.1f} s/m (R² {fit.r2:.2f}), "
                   f"against {paper_slope:.1f} s/m through the paper's two extremes: the simulated person walks at up "
                   f"to {TeacherConfig().speed_m_s:g} m/s and averages {float(np.mean(speeds)):.3f} m/s of border per "
                   f"second of teaching, the paper's {4 / 59:.3f} m/s (4 m in 59 s) to {13 / 176:.3f} m/s "
                   "(13 m in 176 s).")
    if other:
        mine, theirs = styles
        p0, p1 = method_stats(main, PAPER_METHOD, "jaccard"), method_stats(other, PAPER_METHOD, "jaccard")
        o0, o1 = method_stats(main, OUR_METHOD, "jaccard"), method_stats(other, OUR_METHOD, "jaccard")
        d0, d1 = (method_stats(x, PAPER_METHOD, "deviation_mean_m") for x in (main, other))
        out.append(f"With the `{theirs}` teacher on the same trials the paper's method averages {_pct(p1.mean, 2)} % "
                   f"({_cm(d1.mean)} cm mean deviation; `{mine}`: {_pct(p0.mean, 2)} %, {_cm(d0.mean)} cm) and ours "
                   f"{_pct(o1.mean, 2)} % (`{mine}`: {_pct(o0.mean, 2)} %): the robot path is only as good as the "
                   "person's guiding, the marker trail follows wherever the person puts the cube.")
    groups = group_by_config(ablation)
    default = next((recs for c, recs in groups.items() if "default" in c), None)
    if default is not None:
        base = method_stats(default, PAPER_METHOD, "deviation_mean_m").mean
        parts = []
        for c, recs in groups.items():
            if recs is default:
                continue
            d = method_stats(recs, PAPER_METHOD, "deviation_mean_m").mean
            j = method_stats(recs, PAPER_METHOD, "jaccard").mean
            parts.append(f"{c}: {_cm(d, 2)} cm, {_pct(j, 2)} %")
        out.append(f"Noise sources, paper's method, mean deviation and Jaccard on the same {len(default)} trials: "
                   f"default {_cm(base, 2)} cm, {_pct(method_stats(default, PAPER_METHOD, 'jaccard').mean, 2)} %; "
                   + "; ".join(parts) + ".")
        quiet = next((recs for c, recs in groups.items() if c == "no noise at all"), None)
        no_loc = next((recs for c, recs in groups.items() if c == "no localization error"), None)
        if quiet is not None and no_loc is not None:
            pq = method_stats(quiet, PAPER_METHOD, "deviation_mean_m").mean
            ob = method_stats(default, OUR_METHOD, "deviation_mean_m").mean
            ol = method_stats(no_loc, OUR_METHOD, "deviation_mean_m").mean
            oq = method_stats(quiet, OUR_METHOD, "deviation_mean_m").mean
            share = pq / base if base > 0 else math.nan
            what = ("most of it is the human-robot interaction (how the robot follows the cube), not noise"
                    if share > 0.5 else "most of it is noise")
            out.append(f"With every noise source off the paper's method still deviates {_cm(pq, 2)} cm "
                       f"({100 * share:.0f} % of its default {_cm(base, 2)} cm): {what}. Ours deviates "
                       f"{_cm(ob, 2)} cm by default, {_cm(ol, 2)} cm without the localization error and "
                       f"{_cm(oq, 2)} cm without any noise: its error is the localization's (the trail is put "
                       "into the map through the estimated pose, whose heading error also swings the cube's "
                       "position at its distance from the robot).")
    sig = sorted(
        ((recs[0].params["sigma_xy_m"], method_stats(recs, PAPER_METHOD, "jaccard").mean)
         for recs in group_by_config(sweep).values() if "sigma_xy_m" in recs[0].params),
    )
    if len(sig) >= 2:
        xs = np.array([x for x, _ in sig])
        ys = np.array([y for _, y in sig])
        ok = np.isfinite(ys)
        if ok.sum() >= 2 and ys[ok].min() <= PAPER_JACCARD_AVG <= ys[ok].max():
            # Jaccard falls with sigma: interpolate sigma at the paper's average.
            order = np.argsort(ys[ok])
            s_eq = float(np.interp(PAPER_JACCARD_AVG, ys[ok][order], xs[ok][order]))
            out.append(f"In the sweep the paper's method reaches the paper's real-robot average of "
                       f"{_pct(PAPER_JACCARD_AVG)} % at a localization error of about {100 * s_eq:.1f} cm per axis "
                       "(all other noise at its defaults).")
        elif ok.sum() >= 2:
            out.append(f"Over the localization sweep ({100 * xs.min():g}–{100 * xs.max():g} cm) the paper's method "
                       f"stays between {_pct(ys[ok].min(), 2)} and {_pct(ys[ok].max(), 2)} %.")
    return out


_STYLE_TEXT = {
    "walk": ("walks along the border line at walking pace (up to 0.2 m/s) with the cube on the line, waits while "
             "the robot lags (more than the lead distance, 0.8 m, away or about to lose the cube from view) and "
             "walks on past the start until the robot stands on it, as a person teaching with the cube would. The "
             "robot chases the cube and stops 0.5 m short of it, so it cuts the corners."),
    "guide": ("leads the robot round every corner: carries the cube past the corner, lets the robot stop on the "
              "corner and swings the cube round it onto the next edge, so the robot's path is accurate and the "
              "marker trail bulges at the corners."),
}


def style_table(main: Sequence[TrialRecord], other: Sequence[TrialRecord], styles: tuple[str, str]) -> str:
    """Paper's method and ours under the two teacher styles (the main run and the other one)."""
    rows = []
    for label, recs in zip(styles, (main, other)):
        fit = teaching_time_fit(recs)
        for m in (PAPER_METHOD, OUR_METHOD):
            j = method_stats(recs, m, "jaccard")
            sides = [r.score(m).side_correct for r in recs if r.score(m).ok]
            rows.append([
                f"`{label}`", f"`{m.value}`" + (" (paper)" if m is PAPER_METHOD else " (ours)"),
                f"{_pct(j.mean, 2)} ({_pct(j.min, 1)}–{_pct(j.max, 1)})",
                _num(method_stats(recs, m, "iou").mean, 3), _cm(method_stats(recs, m, "deviation_mean_m").mean),
                f"{sum(1 for s in sides if s)}/{len(recs)}", _failed_cell(j),
                f"{_num(fit.slope, 1)} s/m · L + {_num(fit.intercept, 1)} s",
            ])
    return _table(["teacher", "method", "Jaccard % avg (min–max)", "IoU", "deviation cm", "side right", "failed",
                   "teaching time"], rows, "llrrrrrl")


def _status(met: bool | None) -> str:
    return "n/a" if met is None else ("**met**" if met else "**missed**")


def render_report(
    main: Sequence[TrialRecord],
    sweep: Sequence[TrialRecord],
    ablation: Sequence[TrialRecord],
    run: Mapping[str, Any],
    pictures: Mapping[str, str],
    notes: Sequence[str] = (),
    corners: Mapping[Method, tuple[float, float]] | None = None,
    other: Sequence[TrialRecord] = (),
    other_corners: Mapping[Method, tuple[float, float]] | None = None,
) -> str:
    """The Markdown report. ``pictures`` maps a role (teaching_time, accuracy, gallery, dataset,
    sweep, ablation) to a file name beside the report; ``other``: the main trials rerun with the
    other teacher style (``run["other_style"]``) and ``other_corners`` their corner deviations."""
    fit = teaching_time_fit(main)
    tg = targets(main, run)
    pj = method_stats(main, PAPER_METHOD, "jaccard")
    oj = method_stats(main, OUR_METHOD, "jaccard")
    oi = method_stats(main, OUR_METHOD, "iou")
    pi = method_stats(main, PAPER_METHOD, "iou")
    pd = method_stats(main, PAPER_METHOD, "deviation_mean_m")
    od = method_stats(main, OUR_METHOD, "deviation_mean_m")
    failed = [r for r in main if not r.success]
    n_maps = len(group_by_map(main))
    per_map = len(main) // n_maps if n_maps else 0
    wall = run.get("main_wall_time_s")
    out: list[str] = []
    add = out.append
    add("# Evaluation: the paper's Table I and teaching-time figure, reproduced in simulation\n")
    add(
        f"{len(main)} simulated teachings ({n_maps} borders x {per_map} trials from different start poses and "
        f"seeds) in the built-in 6.1 m x 3.5 m lab at 2.5 cm per cell, with {run.get('perception', 'rendered')} "
        "perception: the real ArUco marker interface, teaching session, follow controller and recorder run on "
        "rendered 640 x 480 camera frames, and the session only ever sees the *estimated* pose (odometry drift "
        "plus an amcl-like localization error), never the true one.\n"
    )
    style = str(run.get("teacher_style", "guide"))
    other_style = str(run.get("other_style") or ("guide" if style == "walk" else "walk"))
    add(f"The simulated person (teacher style `{style}`): " + _STYLE_TEXT.get(style, style) + "\n")
    add(f"Command: `{run.get('command', 'vborders evaluate')}`\n")
    if wall is not None:
        add(
            f"**Wall time of the {len(main)}-trial run: {wall:.0f} s ({wall / 60:.1f} min)** with "
            f"{run.get('workers', '?')} worker processes on {run.get('cpu_count', '?')} CPUs "
            f"({run.get('simulated_s', math.nan):.0f} simulated seconds in total, "
            f"{run.get('real_time_factor', math.nan):.1f}x real time per worker on average).\n"
        )

    add("## Headline\n")
    add(_table(
        ["", "the paper (real robot)", "paper's method, simulated", "ours, simulated"],
        [
            ["Jaccard avg (equal cells / all cells)", f"{_pct(PAPER_JACCARD_AVG)} %", f"{_pct(pj.mean, 2)} %",
             f"{_pct(oj.mean, 2)} %"],
            ["Jaccard min / max", f"{_pct(PAPER_JACCARD_MIN)} / {_pct(PAPER_JACCARD_MAX)} %",
             f"{_pct(pj.min, 2)} / {_pct(pj.max, 2)} %", f"{_pct(oj.min, 2)} / {_pct(oj.max, 2)} %"],
            ["IoU of the kept-off cells (strict)", "not reported", _num(pi.mean, 3), _num(oi.mean, 3)],
            ["border deviation, mean", "not reported", f"{_cm(pd.mean)} cm", f"{_cm(od.mean)} cm"],
            ["failed trials", "none reported", str(pj.failed), str(oj.failed)],
            ["teaching time", "59 s (4 m) … 176 s (13 m)",
             f"{_num(fit.slope, 1)} s/m · L + {_num(fit.intercept, 1)} s (R² {_num(fit.r2, 3)})", "same trials"],
        ],
        "lrrr",
    ))
    add("")
    add(f"*Paper's method* = `{PAPER_METHOD.value}`: the border is the robot's own recorded path, the keep-off point "
        "is the paper's d = sqrt(|CP|² − |RC|²) along the robot's heading. *Ours* = "
        f"`{OUR_METHOD.value}`: the border is the trail of marker positions observed while recording, the keep-off "
        "point is the marker's 3-D position from its pose estimate. All four combinations are built from the *same* "
        "recording of each trial (`TeachingSession.border_variants()`), so their differences are paired.\n")

    add("## Targets\n")
    rows = []
    labels = {
        "paper_method_jaccard_in_band": "paper's method: avg Jaccard in the paper's band",
        "ours_jaccard": "ours: avg Jaccard",
        "ours_iou": "ours: avg IoU",
        "ours_no_failed_trial": "ours: no failed trial",
        "wall_time": "wall time of the run",
    }
    for key, label in labels.items():
        t = tg[key]
        meas = t["measured"]
        if key in ("paper_method_jaccard_in_band", "ours_jaccard"):
            shown = f"{_pct(meas, 2)} %"
        elif key == "ours_iou":
            shown = _num(meas, 3)
        elif key == "wall_time":
            shown = "—" if meas is None else f"{meas:.0f} s"
        else:
            shown = str(meas)
        rows.append([label, t["target"], shown, _status(t["met"])])
    add(_table(["target", "wanted", "measured", ""], rows, "llrl"))
    add("")
    add("Each combination against the improved method's targets (Jaccard >= 99.0 %, IoU >= 0.95, no failed trial):\n")
    add(improvement_table(main))
    add("")
    for n in notes:
        add(n + "\n")
    findings = observations(main, sweep, ablation, corners or {}, other, (style, other_style))
    if findings:
        add("## What the numbers say\n")
        for f in findings:
            add(f"- {f}")
        add("")

    add("## Table I: the paper's Jaccard index per border\n")
    add("The paper's figure: cells equal in the posterior and the ground truth over all cells of the map. The paper "
        "gives per-map averages only for the shortest and the longest border (99.2 % at 4 m, 96.9 % at 13 m) and "
        "the overall average, minimum and maximum; the other cells of its column are left empty rather than "
        "guessed. Values in %.\n")
    add(accuracy_table(main, "jaccard", [PAPER_METHOD, OUR_METHOD], paper_column=True))
    add("")
    add("## The same for the IoU of the kept-off cells\n")
    add("IoU = |A ∩ B| / |A ∪ B| of the cells that are occupied (≥ 65) in the learned and in the true posterior, "
        "with the prior's occupied cells (walls, furniture) left out: `iou(posterior, truth, exclude=prior)`. "
        "It does not count the thousands of free cells both maps agree on, so it shows the border's quality "
        "independent of the map size. For a keep-off area it is the overlap of the areas; for a working area "
        "(keep off the outside) it is the overlap of everything outside, which is large, so those IoUs are "
        "higher for the same line error.\n")
    add(accuracy_table(main, "iou", [PAPER_METHOD, OUR_METHOD], paper_column=False))
    add("")
    add("## The same for the border deviation (cm)\n")
    add("Mean distance between the learned and the true border line (both sampled every 5 mm, both directions "
        "averaged).\n")
    add(accuracy_table(main, "deviation_mean_m", [PAPER_METHOD, OUR_METHOD], paper_column=False))
    add("")
    if "accuracy" in pictures:
        add(f"![accuracy per border]({pictures['accuracy']})\n")

    add("## Paper's method vs ours, on the same trials\n")
    add(methods_table(main))
    add("")
    add("Differences to the paper's method, per trial, on the trials where both gave a border:\n")
    add(paired_table(main))
    add("")
    if "gallery" in pictures:
        add(f"![learned borders]({pictures['gallery']})\n")

    if other:
        add(f"## The teacher's style: `{style}` (main run) vs `{other_style}`, on the same trials\n")
        add(f"The {len(other)} trials of the main run (same start poses and seeds) with the teacher style "
            f"`{other_style}`: " + _STYLE_TEXT.get(other_style, other_style) + "\n")
        add(style_table(main, other, (style, other_style)))
        add("")
        add(f"All four combinations with the `{other_style}` teacher:\n")
        add(methods_table(other))
        add("")
        oc = other_corners or {}
        if PAPER_METHOD in oc and OUR_METHOD in oc and corners and PAPER_METHOD in corners and OUR_METHOD in corners:
            rows = []
            for label, cc in ((style, corners), (other_style, oc)):
                (pn, pf), (tn, tf) = cc[PAPER_METHOD], cc[OUR_METHOD]
                rows.append([f"`{label}`", _cm(pn), _cm(pf), _cm(tn), _cm(tf)])
            add("Mean distance (cm) to the true border within 0.5 m of a corner and elsewhere:\n")
            add(_table(["teacher", "paper's: corners", "elsewhere", "ours: corners", "elsewhere"], rows, "lrrrr"))
            add("")
        failed_other = [r for r in other if not r.success]
        if failed_other:
            add(f"Failed trials with the `{other_style}` teacher:\n")
            add(_table(["map", "trial", "seed", "reason"],
                       [[r.map_name, str(r.trial), str(r.seed), r.reason] for r in failed_other], "lrrl"))
            add("")

    add("## Teaching time\n")
    add(f"From entering Record to done (the robot still for 10 s), as the paper measures it. Linear fit over the "
        f"{fit.n} successful trials: **{_num(fit.slope, 2)} s/m · length + {_num(fit.intercept, 1)} s, "
        f"R² = {_num(fit.r2, 3)}**. The paper's extremes, 59 s (4 m) and 176 s (13 m), lie on a line of "
        f"{(176 - 59) / 9:.1f} s/m.\n")
    add(teaching_time_table(main))
    add("")
    if "teaching_time" in pictures:
        add(f"![teaching time]({pictures['teaching_time']})\n")

    if ablation:
        add("## Which noise sources make the error\n")
        add("The first trial of every border rerun with one error source switched off at a time (the rest at their "
            "defaults), and with all of them off. The default row is the same trials as in the main run.\n")
        add(config_table(ablation, [PAPER_METHOD, OUR_METHOD, Method.PATH_EXACT]))
        add("")
        if "ablation" in pictures:
            add(f"![noise sources]({pictures['ablation']})\n")

    if sweep:
        add("## Sensitivity: localization error and the teacher's lead distance\n")
        add("The first trial of every border at each level (paired: same start poses and seeds). The localization "
            "error's heading sigma scales with its position sigma as in the default (1.5° at 3 cm).\n")
        add(config_table(sweep, [PAPER_METHOD, OUR_METHOD]))
        add("")
        if "sweep" in pictures:
            add(f"![sensitivity]({pictures['sweep']})\n")

    add("## Failed trials\n")
    if failed:
        rows = [[r.map_name, str(r.trial), str(r.seed), r.reason] for r in failed]
        add(_table(["map", "trial", "seed", "reason"], rows, "lrrl"))
    else:
        add("None: every trial of the main run ended with a taught border.")
    add("")
    others = [r for r in (*ablation, *sweep) if not r.success]
    if others:
        add("\nFailed trials of the noise-source and sensitivity runs (counted in their tables above):\n")
        add(_table(["run", "configuration", "map", "trial", "reason"],
                   [[r.experiment, r.config, r.map_name, str(r.trial), r.reason] for r in others], "lllrl"))
        add("")
    method_failures = [
        (r, s) for r in main if r.success for s in r.scores if not s.ok
    ]
    if method_failures:
        add("\nMethods that gave no border on a successful trial:\n")
        add(_table(["map", "trial", "method", "reason"],
                   [[r.map_name, str(r.trial), s.method.value, s.reason] for r, s in method_failures], "lrll"))
        add("")

    add("## The dataset\n")
    add("Ten borders of 4, 5, …, 13 m (perimeters exact to 1 mm), five of them non-convex (L, T, notch, U), "
        "five keep-off areas (inside) and five working areas (outside); every border point at least 0.35 m from "
        "furniture and walls and every notch or arm at least 0.7 m wide; five start poses per border on free "
        "floor. Files: `src/virtual_borders/data/evaluation/*.yaml` (regenerate with `vborders dataset DIR`).\n")
    if "dataset" in pictures:
        add(f"![dataset]({pictures['dataset']})\n")

    add("## Reproduce\n")
    add("```sh\nvborders evaluate --full --out docs/evaluation   # this report (main run, noise sources, sweep, "
        "other teacher style)\n"
        "vborders evaluate --quick --out out/eval-quick    # 2 trials, a smoke run\n"
        "vborders dataset --check                          # regenerate the dataset and compare it with the files\n"
        "vborders dataset out/dataset                      # write the 10 scenario files\n```\n")
    add("Everything except the wall times is determined by the scenario seeds: the same command gives the same "
        "`results.csv` apart from the `wall_time_s` column, whatever the number of workers.\n")
    env = run.get("environment")
    if env:
        add("Environment: " + ", ".join(f"{k} {v}" for k, v in env.items()) + ".\n")
    return "\n".join(out).rstrip() + "\n"
