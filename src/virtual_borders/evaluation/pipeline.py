"""The whole evaluation: the main protocol under each teacher style asked for (walk, guide,
novice), optionally the pace sweep, the localization/lead sweep and the noise-source ablation;
then results.csv (every style's main trials), pace.csv, sweep.csv, ablation.csv, summary.json,
report.md and the PNG plots.

The main trials of each style are the same start poses and seeds (paired across styles). The
wall time the report states is that of the main trials of all the styles together."""

from __future__ import annotations

import dataclasses
import functools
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
from .markdown import render_report
from .report import summarize, write_csv, write_summary
from .statistics import real_time_factor
from .sweep import ablation_tasks, pace_tasks, sweep_tasks
from .trials import TrialRecord, TrialTask, default_workers, main_tasks, records_by_key, run_tasks

ALL_STYLES: tuple[TeacherStyle, ...] = (TeacherStyle.WALK, TeacherStyle.GUIDE, TeacherStyle.NOVICE)


@dataclass(frozen=True)
class EvaluationOptions:
    """What to run. ``styles``: the teacher styles of the main trials (the first one is also the
    style of the sweep and the ablation); ``pace``: the pace sweep (walk and novice); ``maps``:
    names (``border_04m``) or lengths (``4``) to restrict to, empty for all; ``overrides``:
    scenario overrides applied to every trial (e.g. ``{"interface": "ideal"}``); ``seed_offset``:
    added to every trial's seed (the same borders and start poses with other noise and other
    draws of the teacher: a held-out check of the defaults); ``command``: the command line,
    echoed in the report."""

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
    styles: tuple[TeacherStyle, ...] = (TeacherStyle.WALK,)
    pace: bool = False
    pace_trials: int = 1
    seed_offset: int = 0

    def __post_init__(self) -> None:
        if self.trials < 1:
            raise ConfigError(f"argument --trials: expected an integer >= 1, got {self.trials}")
        if self.workers is not None and self.workers < 1:
            raise ConfigError(f"argument --workers: expected an integer >= 1, got {self.workers}")
        if self.sweep_trials < 1 or self.ablation_trials < 1 or self.pace_trials < 1:
            raise ConfigError("arguments --sweep-trials/--ablation-trials/--pace-trials: expected integers >= 1")
        if not self.styles:
            raise ConfigError("argument --teacher: expected at least one teacher style")


@dataclass(frozen=True)
class EvaluationOutput:
    """``by_style``: the main records per teacher style (value); ``main``: all of them."""

    by_style: dict[str, tuple[TrialRecord, ...]]
    pace: tuple[TrialRecord, ...]
    sweep: tuple[TrialRecord, ...]
    ablation: tuple[TrialRecord, ...]
    summary: dict[str, Any]
    files: dict[str, Path]
    main_wall_time_s: float

    @property
    def main(self) -> tuple[TrialRecord, ...]:
        return tuple(r for recs in self.by_style.values() for r in recs)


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


def _reseeded(tasks: list[TrialTask], offset: int) -> list[TrialTask]:
    """``tasks`` with each trial's seed shifted by ``offset`` (none when 0)."""
    if not offset:
        return tasks
    return [dataclasses.replace(t, overrides=deep_merge(t.overrides, {"seed": t.map.trial(t.trial).seed + offset}))
            for t in tasks]


def _with_overrides(tasks: list[TrialTask], overrides: Mapping[str, Any]) -> list[TrialTask]:
    if not overrides:
        return tasks
    return [dataclasses.replace(t, overrides=deep_merge(overrides, t.overrides)) for t in tasks]


def _load_average() -> float | None:
    """The 1-minute load average (None where the system has none)."""
    try:
        return round(os.getloadavg()[0], 1)
    except (AttributeError, OSError):
        return None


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

    # All styles' main trials in one pool: the wall time is that of the whole main protocol.
    tasks: list[TrialTask] = []
    for style in options.styles:
        base = deep_merge({"teacher": {"style": style.value}}, options.overrides)
        tasks += [dataclasses.replace(t, config=style.value)
                  for t in _with_overrides(main_tasks(chosen, options.trials), base)]
    tasks = _reseeded(tasks, options.seed_offset)
    load0 = _load_average()
    t0 = clock()
    records = run_tasks(tasks, workers=workers, progress=options.progress, description="main trials")
    main_wall = clock() - t0
    load1 = _load_average()
    known = records_by_key(tasks, records)
    by_style: dict[str, list[TrialRecord]] = {s.value: [] for s in options.styles}
    for rec in records:
        by_style[rec.config].append(rec)

    extra_wall = 0.0
    pace: list[TrialRecord] = []
    if options.pace:
        pt = [dataclasses.replace(t, overrides=deep_merge(t.overrides, options.overrides))
              for t in pace_tasks(chosen, options.pace_trials)]
        pt = _reseeded(pt, options.seed_offset)
        t1 = clock()
        pace = run_tasks(pt, workers=workers, progress=options.progress, description="pace sweep", known=known)
        extra_wall += clock() - t1
        known.update(records_by_key(pt, pace))
    first = deep_merge({"teacher": {"style": options.styles[0].value}}, options.overrides)
    ablation: list[TrialRecord] = []
    if options.ablation:
        at = _reseeded(_with_overrides(ablation_tasks(chosen, options.ablation_trials), first), options.seed_offset)
        t2 = clock()
        ablation = run_tasks(at, workers=workers, progress=options.progress, description="noise sources",
                             known=known)
        extra_wall += clock() - t2
        known.update(records_by_key(at, ablation))
    sweep: list[TrialRecord] = []
    if options.sweep:
        st = _reseeded(_with_overrides(sweep_tasks(chosen, options.sweep_trials), first), options.seed_offset)
        t3 = clock()
        sweep = run_tasks(st, workers=workers, progress=options.progress, description="sweep", known=known)
        extra_wall += clock() - t3

    simulated = sum(r.sim_time_s for r in records if math.isfinite(r.sim_time_s))
    cpu = sum(r.cpu_time_s for r in records if math.isfinite(r.cpu_time_s))
    run: dict[str, Any] = {
        "command": options.command,
        "seed_offset": options.seed_offset,
        "main_wall_time_s": round(main_wall, 1),
        "extra_wall_time_s": round(extra_wall, 1),
        "workers": workers,
        "cpu_count": os.cpu_count(),
        # Other processes' load changes every wall time and speed figure: it is recorded.
        "load_average": [load0, load1],
        "interface": str(options.overrides.get("interface", "markers")),
        "teacher_styles": [s.value for s in options.styles],
        # The borders' maps: "lab" (the built-in room) or a map_server file's name.
        "maps": sorted({"lab" if m.map_path is None else m.map_path.name for m in chosen}),
        "simulated_s": round(simulated, 1),
        # Per worker: simulated seconds over the wall seconds of the trials in their own worker
        # processes (each from reading its scenario to its scored record, trials.run_task).
        "real_time_factor": round(real_time_factor(records), 2),
        # The same over the trials' CPU seconds: the cost of the work without the machine's load.
        "real_time_factor_cpu": round(simulated / cpu, 2) if cpu > 0 else None,
        # Simulated seconds over the main trials' wall time times the workers: with the workers'
        # start-up and their idle time at the end.
        "real_time_factor_pool": (round(simulated / (main_wall * min(workers, len(tasks))), 2)
                                  if main_wall > 0 and tasks else None),
        "environment": _environment(),
    }
    files: dict[str, Path] = {}
    pictures: dict[str, str] = {}
    first_recs = by_style[options.styles[0].value]
    if options.plots:
        from . import plots

        named: dict[str, tuple[str, Callable[[Path], None]]] = {
            "teaching_time": ("teaching_time.png", lambda p: plots.plot_teaching_time(p, first_recs)),
            "accuracy": ("accuracy.png", lambda p: plots.plot_accuracy(p, first_recs)),
            "gallery": ("borders.png", lambda p: plots.plot_gallery(p, first_recs, chosen)),
            "dataset": ("dataset.png", lambda p: plots.plot_dataset(p, chosen)),
        }
        for style in options.styles[1:]:
            recs = by_style[style.value]
            named[f"accuracy_{style.value}"] = (f"accuracy_{style.value}.png",
                                                functools.partial(plots.plot_accuracy, main=recs))
        if pace:
            named["pace"] = ("pace.png", lambda p: plots.plot_pace(p, pace))
        if ablation:
            named["ablation"] = ("noise_sources.png", lambda p: plots.plot_ablation(p, ablation))
        if sweep:
            named["sweep"] = ("sweep.png", lambda p: plots.plot_sweep(p, sweep))
        for role, (name, draw) in named.items():
            draw(out / name)
            files[role] = out / name
            pictures[role] = name
    write_csv(out / "results.csv", records)
    files["results"] = out / "results.csv"
    for name, recs in (("pace", pace), ("ablation", ablation), ("sweep", sweep)):
        if recs:
            write_csv(out / f"{name}.csv", recs)
            files[f"{name}_csv"] = out / f"{name}.csv"
    summary = summarize(by_style, pace, sweep, ablation, run)
    write_summary(out / "summary.json", summary)
    files["summary"] = out / "summary.json"
    report = render_report(by_style, pace, sweep, ablation, run, pictures)
    atomic_write_text(out / "report.md", report)
    files["report"] = out / "report.md"
    return EvaluationOutput({k: tuple(v) for k, v in by_style.items()}, tuple(pace), tuple(sweep), tuple(ablation),
                            summary, files, main_wall)


def command_line(argv: Sequence[str] | None = None) -> str:
    args = list(sys.argv[1:] if argv is None else argv)
    return "vborders " + " ".join(args)
