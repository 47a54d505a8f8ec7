"""Statistics of evaluation records: per-method figures over every trial (failures included,
scored with the unchanged map), failure causes, the localization floor, fits and paired
differences. Pure functions of ``TrialRecord``s; the tables and the Markdown build on them."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .trials import Method, MethodScore, TrialRecord

# Causes of a failed method on a trial, in the order the tables list them.
CAUSES: tuple[tuple[str, str], ...] = (
    ("wrong_side", "wrong side"),
    ("collision", "collision"),
    ("session_failed", "session failed"),
    ("time_limit", "time limit"),
    ("cancelled", "cancelled"),
    ("no_border", "no border"),
    ("error", "error"),
)


@dataclass(frozen=True)
class Stats:
    """Of the ``n`` values (``failed`` of them from failed trials): mean, min, max, std."""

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


def _scores(records: Sequence[TrialRecord], method: Method | None) -> list[MethodScore]:
    """The method's score on every record (``None``: the localization floor)."""
    out = []
    for r in records:
        s = r.floor if method is None else r.score(method)
        if s is not None:
            out.append(s)
    return out


def method_stats(records: Sequence[TrialRecord], method: Method | None, metric: str) -> Stats:
    """One ``MethodScore`` field over every record, failed ones included where the metric has a
    value for them (Jaccard and region IoU are scored with the unchanged map; a deviation has
    none). ``method`` None: the localization floor."""
    sc = _scores(records, method)
    failed = sum(1 for s in sc if not s.ok)
    return stats([float(getattr(s, metric)) for s in sc], failed)


def cause_counts(records: Sequence[TrialRecord], method: Method) -> dict[str, int]:
    """How many trials the method failed, by cause (every key of ``CAUSES``)."""
    c = Counter(s.cause for s in _scores(records, method) if not s.ok)
    out = {key: int(c.get(key, 0)) for key, _ in CAUSES}
    other = sum(v for k, v in c.items() if k not in out)
    if other:
        out["error"] += other
    return out


def floor_gap(records: Sequence[TrialRecord], method: Method, metric: str = "region_iou") -> float:
    """Mean of (method - floor) over the trials that have a floor value and a method value."""
    d = []
    for r in records:
        s, f = r.score(method), r.floor
        if f is None:
            continue
        a, b = float(getattr(s, metric)), float(getattr(f, metric))
        if math.isfinite(a) and math.isfinite(b):
            d.append(a - b)
    return float(np.mean(d)) if d else math.nan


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


def real_time_factor(records: Sequence[TrialRecord]) -> float:
    """Simulated seconds over the trials' own wall seconds (per worker)."""
    sim = sum(r.sim_time_s for r in records if math.isfinite(r.sim_time_s))
    wall = sum(r.wall_time_s for r in records if math.isfinite(r.wall_time_s))
    return sim / wall if wall > 0 else math.nan


# ----------------------------------------------------------------------------- targets

# Per teacher style: mean paper-Jaccard, mean region IoU, min region IoU (the targets).
STYLE_TARGETS: dict[str, tuple[float, float, float]] = {
    "walk": (0.990, 0.92, 0.85),
    "guide": (0.990, 0.92, 0.85),
    "novice": (0.985, 0.90, 0.80),
}
PACE_TARGET: tuple[str, float, float] = ("walk", 0.3, 0.90)  # style, pace m/s, mean region IoU
TARGET_REAL_TIME_FACTOR = 20.0
TARGET_WALL_TIME_S = 600.0
AIM_WALL_TIME_S = 300.0


@dataclass(frozen=True)
class Target:
    """One target: what is wanted, what was measured, whether it is met (None: not measured)."""

    name: str
    wanted: str
    measured: str
    met: bool | None

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "wanted": self.wanted, "measured": self.measured, "met": self.met}


def _fmt(x: float, pct: bool = False, digits: int = 3) -> str:
    if not math.isfinite(x):
        return "—"
    return f"{100 * x:.2f} %" if pct else f"{x:.{digits}f}"


def style_targets(style: str, records: Sequence[TrialRecord], method: Method) -> list[Target]:
    """The issue's targets for one teacher style, on the method a user gets by default."""
    out: list[Target] = []
    want = STYLE_TARGETS.get(style)
    j = method_stats(records, method, "jaccard")
    r = method_stats(records, method, "region_iou")
    causes = cause_counts(records, method)
    failed = sum(1 for rec in records if not rec.score(method).ok)
    if want is not None:
        wj, wr, wmin = want
        out += [
            Target(f"{style}: mean paper-Jaccard", f">= {100 * wj:.1f} %", _fmt(j.mean, pct=True),
                   bool(math.isfinite(j.mean) and j.mean >= wj)),
            Target(f"{style}: mean region IoU", f">= {wr:.2f}", _fmt(r.mean),
                   bool(math.isfinite(r.mean) and r.mean >= wr)),
            Target(f"{style}: min region IoU", f">= {wmin:.2f}", _fmt(r.min),
                   bool(math.isfinite(r.min) and r.min >= wmin)),
        ]
    out += [
        Target(f"{style}: wrong side kept off", "0", str(causes["wrong_side"]), causes["wrong_side"] == 0),
        Target(f"{style}: collisions", "0", str(causes["collision"]), causes["collision"] == 0),
        Target(f"{style}: failed trials", "0", f"{failed} of {len(records)}", failed == 0),
    ]
    return out


def pace_target(pace: Sequence[TrialRecord], method: Method) -> Target:
    style, v, want = PACE_TARGET
    recs = [r for r in pace if "pace_m_s" in r.params and abs(float(r.params["pace_m_s"]) - v) < 1e-9
            and r.config.startswith(style)]
    if not recs:
        return Target(f"{style} at {v:g} m/s: mean region IoU", f">= {want:.2f}", "not run", None)
    m = method_stats(recs, method, "region_iou")
    return Target(f"{style} at {v:g} m/s: mean region IoU", f">= {want:.2f}",
                  f"{_fmt(m.mean)} ({len(recs)} trials)", bool(math.isfinite(m.mean) and m.mean >= want))


def cost_targets(main: Sequence[TrialRecord], wall_s: float | None, n_styles: int) -> list[Target]:
    rtf = real_time_factor(main)
    out = [Target("simulator speed (per worker)", f">= {TARGET_REAL_TIME_FACTOR:.0f}x real time", f"{rtf:.1f}x",
                  bool(math.isfinite(rtf) and rtf >= TARGET_REAL_TIME_FACTOR))]
    if n_styles >= 3:
        shown = "—" if wall_s is None else f"{wall_s:.0f} s"
        out.append(Target(f"wall time of the {len(main)} main trials", f"<= {TARGET_WALL_TIME_S:.0f} s (aim "
                          f"{AIM_WALL_TIME_S:.0f} s)", shown, None if wall_s is None else wall_s <= TARGET_WALL_TIME_S))
    return out
