"""Markdown tables of an evaluation (built on ``statistics``). Every table that shows a mean
lists the failed trials beside it, by cause; failed trials are scored with the unchanged map and
counted in every mean and min."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from .statistics import (
    CAUSES,
    Target,
    cause_counts,
    floor_gap,
    group_by_config,
    group_by_map,
    method_stats,
    teaching_time_fit,
)
from .trials import OUR_METHOD, PAPER_METHOD, Method, TrialRecord


def pct(x: float | None, digits: int = 1) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{100 * x:.{digits}f}"


def num(x: float | None, digits: int = 2) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def cm(x: float | None, digits: int = 1) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{100 * x:.{digits}f}"


def md_table(header: Sequence[str], rows: Sequence[Sequence[str]], align: str | None = None) -> str:
    """A Markdown table; ``align`` one letter per column (l, r, c)."""
    a = align or "l" * len(header)
    rule = {"l": ":--", "r": "--:", "c": ":-:"}
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(rule[c] for c in a) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def method_label(m: Method) -> str:
    tag = " (default)" if m == OUR_METHOD else (" (paper)" if m == PAPER_METHOD else "")
    return f"`{m.value}`{tag}"


def ordered_methods() -> list[Method]:
    """The default first, the paper's second, the other combinations after."""
    rest = [m for m in Method.all() if m not in (OUR_METHOD, PAPER_METHOD)]
    return [OUR_METHOD, *([PAPER_METHOD] if PAPER_METHOD != OUR_METHOD else []), *rest]


_CAUSE_HEADER = [label for _, label in CAUSES]


def _cause_cells(records: Sequence[TrialRecord], m: Method) -> list[str]:
    c = cause_counts(records, m)
    return [str(c[k]) if c[k] else "0" for k, _ in CAUSES]


def style_table(by_style: Mapping[str, Sequence[TrialRecord]], methods: Sequence[Method] | None = None) -> str:
    """Per teacher style and method: paper-Jaccard, region IoU, the localization floor and the
    gap to it, the deviation, and the failures by cause."""
    rows = []
    for style, recs in by_style.items():
        fl = method_stats(recs, None, "region_iou")
        fj = method_stats(recs, None, "jaccard")
        for m in methods or ordered_methods():
            j = method_stats(recs, m, "jaccard")
            r = method_stats(recs, m, "region_iou")
            d = method_stats(recs, m, "deviation_mean_m")
            failed = sum(1 for x in recs if not x.score(m).ok)
            rows.append([f"`{style}`", method_label(m), f"{pct(j.mean, 2)} ({pct(j.min, 1)})",
                         num(r.mean, 3), num(r.min, 3), f"{num(floor_gap(recs, m), 3)}", cm(d.mean),
                         f"{failed}/{len(recs)}", *_cause_cells(recs, m)])
        rows.append([f"`{style}`", "*localization floor*", f"{pct(fj.mean, 2)} ({pct(fj.min, 1)})",
                     num(fl.mean, 3), num(fl.min, 3), "0", "—", f"{fl.failed}/{len(recs)}",
                     *[""] * len(CAUSES)])
    header = ["teacher", "method", "paper-Jaccard % mean (min)", "region IoU mean", "min", "gap to floor",
              "deviation cm", "failed", *_CAUSE_HEADER]
    return md_table(header, rows, "ll" + "r" * (len(header) - 2))


def per_map_table(records: Sequence[TrialRecord], method: Method) -> str:
    """Per border: region IoU (mean, min) of the method and of the floor, paper-Jaccard, failures."""
    rows = []
    for name, recs in group_by_map(records).items():
        r = method_stats(recs, method, "region_iou")
        j = method_stats(recs, method, "jaccard")
        fl = method_stats(recs, None, "region_iou")
        c = cause_counts(recs, method)
        why = ", ".join(f"{c[k]} {label}" for k, label in CAUSES if c[k]) or "—"
        rows.append([name, recs[0].keep_off, f"{recs[0].border_length_m:.2f}", num(r.mean, 3), num(r.min, 3),
                     num(fl.mean, 3), pct(j.mean, 2), why])
    return md_table(["map", "keep off", "length (m)", "region IoU mean", "min", "floor mean", "paper-Jaccard %",
                     "failed"], rows, "llrrrrrl")


def failures_table(by_style: Mapping[str, Sequence[TrialRecord]], method: Method) -> str:
    """Every trial the method failed, with its cause and reason."""
    rows = []
    for style, recs in by_style.items():
        for r in recs:
            s = r.score(method)
            if not s.ok:
                rows.append([f"`{style}`", r.map_name, str(r.trial), str(r.seed), s.cause, s.reason.replace("|", "/")])
    if not rows:
        return "None."
    return md_table(["teacher", "map", "trial", "seed", "cause", "reason"], rows, "llrrll")


def targets_table(targets: Sequence[Target]) -> str:
    def status(met: bool | None) -> str:
        return "n/a" if met is None else ("**met**" if met else "**missed**")

    return md_table(["target", "wanted", "measured", ""], [[t.name, t.wanted, t.measured, status(t.met)]
                                                            for t in targets], "llrl")


def pace_table(records: Sequence[TrialRecord], method: Method) -> str:
    """The pace sweep: per style and pace, region IoU of the method and of the floor, failures."""
    rows = []
    for config, recs in group_by_config(records).items():
        r = method_stats(recs, method, "region_iou")
        j = method_stats(recs, method, "jaccard")
        fl = method_stats(recs, None, "region_iou")
        tt = [x.teaching_time_s for x in recs if x.success and math.isfinite(x.teaching_time_s)]
        failed = sum(1 for x in recs if not x.score(method).ok)
        rows.append([config, num(r.mean, 3), num(r.min, 3), num(fl.mean, 3), pct(j.mean, 2),
                     f"{failed}/{len(recs)}", num(sum(tt) / len(tt), 0) if tt else "—"])
    return md_table(["teacher, pace", "region IoU mean", "min", "floor mean", "paper-Jaccard %", "failed",
                     "teaching time (s)"], rows, "lrrrrrr")


def config_table(records: Sequence[TrialRecord], methods: Sequence[Method]) -> str:
    """A sweep or an ablation: per configuration and method."""
    rows = []
    for config, recs in group_by_config(records).items():
        for m in methods:
            r = method_stats(recs, m, "region_iou")
            j = method_stats(recs, m, "jaccard")
            failed = sum(1 for x in recs if not x.score(m).ok)
            rows.append([config, method_label(m), pct(j.mean, 2), num(r.mean, 3), num(r.min, 3),
                         f"{failed}/{len(recs)}"])
    return md_table(["configuration", "method", "paper-Jaccard %", "region IoU mean", "min", "failed"], rows,
                    "llrrrr")


def teaching_time_table(by_style: Mapping[str, Sequence[TrialRecord]]) -> str:
    rows = []
    for style, recs in by_style.items():
        fit = teaching_time_fit(recs)
        rows.append([f"`{style}`", str(fit.n), f"{num(fit.slope, 1)} s/m · L + {num(fit.intercept, 1)} s",
                     num(fit.r2, 3)])
    return md_table(["teacher", "trials done", "teaching time fit", "R²"], rows, "lrlr")
