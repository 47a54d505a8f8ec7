"""The evaluation's pictures (matplotlib, Agg backend: no display needed). Every function writes
one PNG atomically and returns nothing; failed trials are drawn, never left out."""

from __future__ import annotations

import functools
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..io.atomic import atomic_write_bytes
from .dataset import DatasetMap
from .report import (
    PAPER_JACCARD_AVG,
    PAPER_JACCARD_MAX,
    PAPER_JACCARD_MIN,
    PAPER_MAP_AVG,
    PAPER_TEACHING_TIME_S,
)
from .statistics import group_by_config, group_by_map, method_stats, teaching_time_fit
from .trials import OUR_METHOD, PAPER_METHOD, Method, TrialRecord

_PALETTE = ("#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf", "#bcbd22")


class _Colours:
    """A colour per method, stable over runs (by the method's place in ``Method.all()``)."""

    def __getitem__(self, m: Method) -> str:
        ms = Method.all()
        return _PALETTE[ms.index(m) % len(_PALETTE)] if m in ms else "#7f7f7f"


COLOURS = _Colours()


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path, dpi: int = 110) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight", metadata={"Software": None})
    _plt().close(fig)
    atomic_write_bytes(path, buf.getvalue())


def _label(m: Method) -> str:
    role = " (paper's)" if m == PAPER_METHOD else (" (default)" if m == OUR_METHOD else "")
    return f"{m.title}{role}"


@functools.lru_cache(maxsize=8)
def _load_map(path: Path) -> Any:
    """A map file's grid, read once however many borders lie on it."""
    from ..io.mapfile import load_map

    return load_map(path)


def _map_background(ax: Any, m: DatasetMap) -> None:
    """The border's map behind it: the built-in lab whole, another map around the border and
    its start poses (a warehouse's whole floor would leave the border a speck)."""
    if m.map_path is None:
        from ..sim.lab import build_lab

        g = build_lab().grid
    else:
        g = _load_map(m.map_path)
    ext = g.extent()
    img = np.where(g.data >= 65, 0.15, np.where(g.data < 0, 0.6, 1.0))
    ax.imshow(img, origin="lower", cmap="gray", vmin=0, vmax=1, interpolation="nearest",
              extent=(float(ext[0, 0]), float(ext[1, 0]), float(ext[0, 1]), float(ext[2, 1])))
    if m.map_path is not None:
        pts = np.vstack([m.border, [[t.start_pose.x, t.start_pose.y] for t in m.trials]])
        lo, hi = pts.min(axis=0) - 0.6, pts.max(axis=0) + 0.6
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])


def _closed(p: np.ndarray) -> np.ndarray:
    return np.vstack([p, p[:1]])


def plot_dataset(path: Path, maps: Sequence[DatasetMap]) -> None:
    """Every border of the dataset on its map, with its first vertex, direction and start poses."""
    plt = _plt()
    cols = 5
    rows = max(1, math.ceil(len(maps) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.8 * rows), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, m in zip(axes.ravel(), maps):
        ax.axis("on")
        _map_background(ax, m)
        b = _closed(m.border)
        ax.fill(b[:, 0], b[:, 1], color="#d62728" if m.keep_off.value == "inside" else "#2ca02c", alpha=0.15)
        ax.plot(b[:, 0], b[:, 1], "k-", lw=1.5)
        d = m.border[1] - m.border[0]
        ax.annotate("", xy=m.border[0] + 0.35 * d / np.hypot(*d), xytext=m.border[0],
                    arrowprops={"arrowstyle": "->", "color": "k", "lw": 1.5})
        ax.plot(*m.border[0], "ko", ms=4)
        for t in m.trials:
            p = t.start_pose
            ax.annotate("", xy=(p.x + 0.3 * math.cos(p.theta), p.y + 0.3 * math.sin(p.theta)), xytext=(p.x, p.y),
                        arrowprops={"arrowstyle": "->", "color": "#1f77b4", "lw": 1.2})
            ax.text(p.x, p.y - 0.22, str(t.index), fontsize=7, ha="center", color="#1f77b4")
        kind = "convex" if m.convex else "non-convex"
        ax.set_title(f"{m.name}: {m.length_m:.2f} m, {kind}, keep off {m.keep_off.value}", fontsize=8)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6)
    fig.suptitle("Evaluation borders (red fill: keep-off area, green: working area; arrows: start poses)", fontsize=10)
    _save(fig, path)


def plot_teaching_time(path: Path, main: Sequence[TrialRecord]) -> None:
    """A dot per trial, the per-map averages, the linear fit and the paper's two extremes."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ok = [r for r in main if r.success and math.isfinite(r.teaching_time_s)]
    ax.scatter([r.border_length_m for r in ok], [r.teaching_time_s for r in ok], s=14, color="#1f77b4", alpha=0.6,
               label="trial (simulated)")
    avg_x, avg_y = [], []
    for recs in group_by_map(main).values():
        t = [r.teaching_time_s for r in recs if r.success and math.isfinite(r.teaching_time_s)]
        if t:
            avg_x.append(recs[0].border_length_m)
            avg_y.append(float(np.mean(t)))
    ax.scatter(avg_x, avg_y, s=60, marker="D", facecolor="none", edgecolor="#1f77b4", lw=1.5,
               label="per-border average")
    fit = teaching_time_fit(main)
    if math.isfinite(fit.slope):
        xs = np.array([3.5, 13.5])
        ax.plot(xs, fit.slope * xs + fit.intercept, "-", color="#1f77b4", lw=1,
                label=f"fit: {fit.slope:.1f} s/m · L + {fit.intercept:.1f} s, R² = {fit.r2:.3f}")
    px = sorted(PAPER_TEACHING_TIME_S)
    py = [PAPER_TEACHING_TIME_S[k] for k in px]
    ax.plot(px, py, "--", color="#d62728", lw=1, alpha=0.7, label="line through the paper's extremes")
    ax.scatter(px, py, s=120, marker="*", color="#d62728", zorder=5, label="paper: 59 s (4 m min), 176 s (13 m max)")
    for x, y in zip(px, py):
        ax.annotate(f"{y:.0f} s", (x, y), textcoords="offset points", xytext=(6, -12), color="#d62728", fontsize=8)
    failed = [r for r in main if not r.success]
    if failed:
        ax.scatter([r.border_length_m for r in failed], [0.0] * len(failed), marker="x", color="k",
                   label=f"failed trial ({len(failed)})")
    ax.set_xlabel("border length (m)")
    ax.set_ylabel("teaching time, Record → done (s)")
    ax.set_xlim(3.5, 13.5)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("Teaching time vs border length")
    _save(fig, path)


def plot_accuracy(path: Path, main: Sequence[TrialRecord], methods: Sequence[Method] | None = None) -> None:
    """Jaccard, region IoU and mean deviation per border for each method; failed trials as
    crosses (at their unchanged-map score where they have one)."""
    methods = Method.all() if methods is None else methods
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    panels = (("jaccard", 100.0, "paper's Jaccard (%)"), ("region_iou", 1.0, "region IoU"),
              ("deviation_mean_m", 100.0, "mean border deviation (cm)"))
    offsets = np.linspace(-0.25, 0.25, len(methods))
    for ax, (metric, scale, ylabel) in zip(axes, panels):
        for off, m in zip(offsets, methods):
            xs, ys, fx = [], [], []
            for r in main:
                s = r.score(m)
                if s.ok:
                    xs.append(r.border_length_m + off)
                    ys.append(scale * float(getattr(s, metric)))
                else:
                    fx.append((r.border_length_m + off, scale * float(getattr(s, metric))))
            ax.scatter(xs, ys, s=10, color=COLOURS[m], alpha=0.6)
            means = []
            for recs in group_by_map(main).values():
                st = method_stats(recs, m, metric)
                means.append((recs[0].border_length_m + off, scale * st.mean))
            if means:
                mx, my = zip(*means)
                ax.plot(mx, my, "-", color=COLOURS[m], lw=1.2, label=_label(m))
            if fx:
                lo = ax.get_ylim()[0]
                ax.scatter([x for x, _ in fx], [y if math.isfinite(y) else lo for _, y in fx], marker="x",
                           color=COLOURS[m], s=30)
        if metric == "jaccard":
            ax.axhspan(100 * PAPER_JACCARD_MIN, 100 * PAPER_JACCARD_MAX, color="#d62728", alpha=0.08,
                       label="paper's range (96.0–99.6 %)")
            ax.axhline(100 * PAPER_JACCARD_AVG, color="#d62728", ls=":", lw=1, label="paper's average (97.9 %)")
            ax.scatter(list(PAPER_MAP_AVG), [100 * v for v in PAPER_MAP_AVG.values()], marker="*", s=120,
                       color="#d62728", zorder=5, label="paper's per-border average (4 m, 13 m)")
        ax.set_xlabel("border length (m)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="lower left")
    axes[1].legend(fontsize=7, loc="lower left")
    fig.suptitle("Accuracy per border (dots: trials; lines: per-border averages; crosses: failed)", fontsize=10)
    _save(fig, path)


def plot_gallery(path: Path, main: Sequence[TrialRecord], maps: Sequence[DatasetMap],
                 methods: Sequence[Method] = (PAPER_METHOD, OUR_METHOD)) -> None:
    """Per border: the true border and every trial's learned border for each method."""
    plt = _plt()
    by_name = {m.name: m for m in maps}
    groups = group_by_map(main)
    cols = 5
    rows = max(1, math.ceil(len(groups) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.0 * rows), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, (name, recs) in zip(axes.ravel(), groups.items()):
        ax.axis("on")
        truth = by_name[name].border if name in by_name else None
        pts = [truth] if truth is not None else []
        for r in recs:
            for m in methods:
                s = r.score(m)
                if s.ok and s.polygon is not None:
                    q = _closed(s.polygon)
                    ax.plot(q[:, 0], q[:, 1], "-", color=COLOURS[m], lw=0.8, alpha=0.8)
                    pts.append(s.polygon)
        if truth is not None:
            t = _closed(truth)
            ax.plot(t[:, 0], t[:, 1], "k-", lw=2.0, alpha=0.5)
        failed = sum(1 for r in recs if not r.success)
        allp = np.vstack(pts) if pts else np.zeros((1, 2))
        lo, hi = allp.min(axis=0) - 0.15, allp.max(axis=0) + 0.15
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6)
        ax.set_title(f"{name} ({recs[0].keep_off})" + (f", {failed} failed" if failed else ""), fontsize=8)
    handles = [plt.Line2D([], [], color="k", lw=2, alpha=0.5, label="true border")]
    handles += [plt.Line2D([], [], color=COLOURS[m], lw=1, label=_label(m)) for m in methods]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8)
    fig.suptitle("Learned borders of every trial against the true border", fontsize=10)
    _save(fig, path)


def plot_sweep(path: Path, sweep: Sequence[TrialRecord], methods: Sequence[Method] | None = None) -> None:
    """Accuracy against the localization error and against the teacher's lead distance."""
    methods = Method.all() if methods is None else methods
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    groups = group_by_config(sweep)
    for col, (param, xlabel, scale_x) in enumerate((("sigma_xy_m", "localization error σ per axis (cm)", 100.0),
                                                     ("lead_m", "teacher's lead distance (m)", 1.0))):
        configs = [(recs[0].params[param], recs) for recs in groups.values() if param in recs[0].params]
        configs.sort(key=lambda c: c[0])
        for row, (metric, scale, ylabel) in enumerate((("jaccard", 100.0, "paper's Jaccard (%)"),
                                                        ("deviation_mean_m", 100.0, "mean deviation (cm)"))):
            ax = axes[row, col]
            for m in methods:
                xs, ys, fails = [], [], []
                for x, recs in configs:
                    st = method_stats(recs, m, metric)
                    xs.append(scale_x * x)
                    ys.append(scale * st.mean)
                    fails.append(st.failed)
                ax.plot(xs, ys, "o-", color=COLOURS[m], lw=1.2, ms=4, label=_label(m))
                for x, y, f in zip(xs, ys, fails):
                    if f:
                        ax.annotate(f"{f}✗", (x, y), textcoords="offset points", xytext=(3, 3), fontsize=7,
                                    color=COLOURS[m])
            if metric == "jaccard":
                ax.axhspan(100 * PAPER_JACCARD_MIN, 100 * PAPER_JACCARD_MAX, color="#d62728", alpha=0.08)
            ax.set_xlabel(xlabel)
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Sensitivity (averages over the sweep's trials; n✗ = failed trials at that point)", fontsize=10)
    _save(fig, path)


def plot_ablation(path: Path, ablation: Sequence[TrialRecord],
                  methods: Sequence[Method] = (PAPER_METHOD, Method.PATH_EXACT, OUR_METHOD)) -> None:
    """Mean deviation and Jaccard loss per noise configuration."""
    plt = _plt()
    groups = list(group_by_config(ablation).items())
    fig, axes = plt.subplots(1, 2, figsize=(12, 0.5 * len(groups) + 1.8), sharey=True)
    y = np.arange(len(groups))
    h = 0.8 / len(methods)
    for k, m in enumerate(methods):
        dev = [100 * method_stats(recs, m, "deviation_mean_m").mean for _, recs in groups]
        loss = [100 * (1 - method_stats(recs, m, "jaccard").mean) for _, recs in groups]
        axes[0].barh(y + (k - (len(methods) - 1) / 2) * h, dev, height=h, color=COLOURS[m], label=_label(m))
        axes[1].barh(y + (k - (len(methods) - 1) / 2) * h, loss, height=h, color=COLOURS[m])
    axes[0].set_yticks(y, [c for c, _ in groups], fontsize=8)
    axes[0].invert_yaxis()
    axes[0].set_xlabel("mean border deviation (cm)")
    axes[1].set_xlabel("100 % − paper's Jaccard (points)")
    for ax in axes:
        ax.grid(alpha=0.3, axis="x")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(methods), fontsize=8, bbox_to_anchor=(0.5, -0.02))
    fig.subplots_adjust(bottom=0.18)
    fig.suptitle("Error by noise source (first trial of every border)", fontsize=10)
    _save(fig, path)


def plot_pace(path: Path, pace: Sequence[TrialRecord], method: Method = OUR_METHOD) -> None:
    """Region IoU (mean and min) of the default method and of the localization floor against the
    teacher's pace, one line per style."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    styles: dict[str, list[tuple[float, list[TrialRecord]]]] = {}
    for config, recs in group_by_config(pace).items():
        styles.setdefault(config.split(" ")[0], []).append((float(recs[0].params["pace_m_s"]), recs))
    for k, (style, levels) in enumerate(styles.items()):
        levels.sort(key=lambda c: c[0])
        xs = [v for v, _ in levels]
        colour = _PALETTE[k % len(_PALETTE)]
        ax.plot(xs, [method_stats(r, method, "region_iou").mean for _, r in levels], "o-", color=colour,
                label=f"{style}: mean")
        ax.plot(xs, [method_stats(r, method, "region_iou").min for _, r in levels], "v:", color=colour,
                label=f"{style}: min")
        ax.plot(xs, [method_stats(r, None, "region_iou").mean for _, r in levels], "s--", color=colour, alpha=0.5,
                label=f"{style}: localization floor (mean)")
    ax.set_xlabel("teacher pace (m/s)")
    ax.set_ylabel("region IoU")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.suptitle(f"Region IoU against the teacher's pace ({method.value})", fontsize=10)
    _save(fig, path)
