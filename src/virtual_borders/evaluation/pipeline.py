"""The whole evaluation: run the main protocol (and optionally the ablation, the sweep and the
same trials with the other teacher style), then write results.csv, sweep.csv, ablation.csv,
guide.csv, summary.json, report.md and the PNG plots.

The protocol's teacher walks along the border (``TeacherStyle.WALK``, as a person teaching with
the cube does); ``--guide`` reruns the main trials with the GUIDE teacher (a person who leads the
robot round every corner), paired with the main run by start pose and seed."""

from __future__ import annotations

import dataclasses
import math
import os
import platform
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..io.atomic import atomic_write_text, ensure_dir
from ..sim.teacher import TeacherStyle
from .dataset import DatasetMap, deep_merge, load_dataset
from .report import corner_deviation, render_report, summarize, write_csv, write_summary
from .sweep import ablation_tasks, sweep_tasks
from .trials import Method, TrialRecord, TrialTask, default_workers, main_tasks, records_by_key, run_tasks


@dataclass(frozen=True)
class EvaluationOptions:
    """What to run. ``maps``: names (``border_04m``) or lengths (``4``) to restrict to, empty for
    all; ``overrides``: scenario overrides applied to every trial (e.g. ``{"perception":
    "ideal"}``); ``command``: the command line, echoed in the report."""

    out: Path
    trials: int = 5
    workers: int | None = None
    maps: tuple[str, ...] = ()
    sweep: bool = False
    ablation: bool = False
    sweep_trials: int = 1
    ablation_trials: int = 1
    dataset_dir: Path | None = None
    progress: bool = True
    plots: bool = True
    overrides: Mapping[str, Any] = field(default_factory=dict)
    command: str = "vborders evaluate"
    teacher: TeacherStyle = TeacherStyle.WALK
    # Also run the main trials with the other teacher style; None: with --full (sweep and ablation).
    compare_styles: bool | None = None

    def __post_init__(self) -> None:
        if self.trials < 1:
            raise ConfigError(f"argument --trials: expected an integer >= 1, got {self.trials}")
        if self.workers is not None and self.workers < 1:
            raise ConfigError(f"argument --workers: expected an integer >= 1, got {self.workers}")
        if self.sweep_trials < 1 or self.ablation_trials < 1:
            raise ConfigError("arguments --sweep-trials/--ablation-trials: expected integers >= 1")


@dataclass(frozen=True)
class EvaluationOutput:
    main: tuple[TrialRecord, ...]
    sweep: tuple[TrialRecord, ...]
    ablation: tuple[TrialRecord, ...]
    other_style: tuple[TrialRecord, ...]
    summary: dict[str, Any]
    files: dict[str, Path]
    main_wall_time_s: float


def select_maps(maps: Sequence[DatasetMap], wanted: Sequence[str]) -> list[DatasetMap]:
    """The maps named in ``wanted`` (a name like ``border_04m`` or a length like ``4``)."""
    if not wanted:
        return list(maps)
    out = []
    for w in wanted:
        hit = [m for m in maps if m.name == w or _is_length(w, m)]
        if not hit:
            names = ", ".join(m.name for m in maps)
            raise ConfigError(f"argument --maps: expected a map name or length, got {w!r}; maps: {names}")
        out += [m for m in hit if m not in out]
    return out


def _is_length(w: str, m: DatasetMap) -> bool:
    try:
        return abs(float(w.rstrip("m")) - m.target_length_m) < 1e-6
    except ValueError:
        return False


def _with_overrides(tasks: list[TrialTask], overrides: Mapping[str, Any]) -> list[TrialTask]:
    if not overrides:
        return tasks
    return [dataclasses.replace(t, overrides=deep_merge(overrides, t.overrides)) for t in tasks]


def _environment() -> dict[str, str]:
    import cv2
    import numpy as np

    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "opencv": cv2.__version__,
        "machine": platform.machine(),
        "system": platform.system(),
    }


def evaluate(
    options: EvaluationOptions,
    maps: Sequence[DatasetMap] | None = None,
    clock: Callable[[], float] = time.perf_counter,
) -> EvaluationOutput:
    """Run what ``options`` asks for on ``maps`` (default: the committed dataset) and write every
    output into ``options.out``. ``clock`` measures the wall time that the report states."""
    all_maps = list(maps) if maps is not None else list(load_dataset(options.dataset_dir))
    chosen = select_maps(all_maps, options.maps)
    for m in chosen:
        if len(m.trials) < options.trials:
            raise ConfigError(f"argument --trials: {m.name} has {len(m.trials)} trials, expected >= {options.trials}")
    workers = options.workers or default_workers()
    out = options.out
    ensure_dir(out)

    # The teacher's style is part of the protocol: every run (main, ablation, sweep) uses it.
    base = deep_merge({"teacher": {"style": options.teacher.value}}, options.overrides)
    tasks = _with_overrides(main_tasks(chosen, options.trials), base)
    t0 = clock()
    main = run_tasks(tasks, workers=workers, progress=options.progress, description="evaluation")
    main_wall = clock() - t0
    known = records_by_key(tasks, main)

    ablation: list[TrialRecord] = []
    extra_wall = 0.0
    if options.ablation:
        at = _with_overrides(ablation_tasks(chosen, options.ablation_trials), base)
        t1 = clock()
        ablation = run_tasks(at, workers=workers, progress=options.progress, description="noise sources",
                             known=known)
        extra_wall += clock() - t1
        known.update(records_by_key(at, ablation))
    sweep: list[TrialRecord] = []
    if options.sweep:
        st = _with_overrides(sweep_tasks(chosen, options.sweep_trials), base)
        t2 = clock()
        sweep = run_tasks(st, workers=workers, progress=options.progress, description="sweep", known=known)
        extra_wall += clock() - t2
    other: list[TrialRecord] = []
    other_style = TeacherStyle.GUIDE if options.teacher is TeacherStyle.WALK else TeacherStyle.WALK
    compare = options.compare_styles if options.compare_styles is not None else options.sweep and options.ablation
    if compare:
        ot = [
            dataclasses.replace(t, experiment=other_style.value, config=f"teacher {other_style.value}")
            for t in _with_overrides(main_tasks(chosen, options.trials),
                                     deep_merge(base, {"teacher": {"style": other_style.value}}))
        ]
        t3 = clock()
        other = run_tasks(ot, workers=workers, progress=options.progress,
                          description=f"{other_style.value} teacher")
        extra_wall += clock() - t3

    simulated = sum(r.sim_time_s for r in main if math.isfinite(r.sim_time_s))
    trial_wall = sum(r.wall_time_s for r in main if math.isfinite(r.wall_time_s))
    perception = str(options.overrides.get("perception", "rendered"))
    run: dict[str, Any] = {
        "command": options.command,
        "main_wall_time_s": round(main_wall, 1),
        "extra_wall_time_s": round(extra_wall, 1),
        "workers": workers,
        "cpu_count": os.cpu_count(),
        "perception": perception,
        "teacher_style": options.teacher.value,
        "other_style": other_style.value if other else None,
        "simulated_s": round(simulated, 1),
        "real_time_factor": round(simulated / trial_wall, 2) if trial_wall > 0 else None,
        "environment": _environment(),
    }
    files: dict[str, Path] = {}
    pictures: dict[str, str] = {}
    if options.plots:
        from . import plots

        named = {
            "teaching_time": ("teaching_time.png", lambda p: plots.plot_teaching_time(p, main)),
            "accuracy": ("accuracy.png", lambda p: plots.plot_accuracy(p, main)),
            "gallery": ("borders.png", lambda p: plots.plot_gallery(p, main, chosen)),
            "dataset": ("dataset.png", lambda p: plots.plot_dataset(p, chosen)),
        }
        if ablation:
            named["ablation"] = ("noise_sources.png", lambda p: plots.plot_ablation(p, ablation))
        if sweep:
            named["sweep"] = ("sweep.png", lambda p: plots.plot_sweep(p, sweep))
        for role, (name, draw) in named.items():
            draw(out / name)
            files[role] = out / name
            pictures[role] = name
    write_csv(out / "results.csv", main)
    files["results"] = out / "results.csv"
    if other:
        write_csv(out / f"{other_style.value}.csv", other)
        files["other_style_csv"] = out / f"{other_style.value}.csv"
    if ablation:
        write_csv(out / "ablation.csv", ablation)
        files["ablation_csv"] = out / "ablation.csv"
    if sweep:
        write_csv(out / "sweep.csv", sweep)
        files["sweep_csv"] = out / "sweep.csv"
    summary = summarize(main, sweep, ablation, run, other)
    write_summary(out / "summary.json", summary)
    files["summary"] = out / "summary.json"
    borders = {m.name: m.border for m in chosen}
    corners = {m: corner_deviation(main, borders, m) for m in Method}
    other_corners = {m: corner_deviation(other, borders, m) for m in Method} if other else None
    report = render_report(main, sweep, ablation, run, pictures, corners=corners, other=other,
                           other_corners=other_corners)
    atomic_write_text(out / "report.md", report)
    files["report"] = out / "report.md"
    return EvaluationOutput(tuple(main), tuple(sweep), tuple(ablation), tuple(other), summary, files, main_wall)


def command_line(argv: Sequence[str] | None = None) -> str:
    args = list(sys.argv[1:] if argv is None else argv)
    return "vborders " + " ".join(args)
