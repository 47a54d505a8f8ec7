"""Running evaluation trials in worker processes and scoring every method on each of them.

A ``TrialTask`` is one dataset map, one trial (start pose and seed) and optional scenario
overrides (noise, teacher, camera: for the sensitivity sweep and the noise-source ablation). A
worker runs the simulator on it and reduces the ``TrialResult`` to a small, picklable
``TrialRecord``: the trial's outcome and, for each ``Method`` (border source x keep-off method),
the scores of the border that method makes from the *same* recording against the same ground
truth. A failed trial (collision, time limit, a teaching that failed or raised) is a record with
``success`` False and every method failed; nothing is dropped.

Determinism: everything random in a trial derives from its scenario seed, so a record depends on
the task only, not on the worker count or the order in which workers finish; ``run_tasks``
returns the records in task order.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np

from ..core.geometry import FloatArray, simplify
from ..teaching.config import BorderSource, KeepOffMethod
from .dataset import DatasetMap


class Method(Enum):
    """A border source with a keep-off method; the value is the label used in files."""

    PAPER = "robot_path+paper"
    PATH_EXACT = "robot_path+exact"
    TRAIL_PAPER = "marker_trail+paper"
    TRAIL_EXACT = "marker_trail+exact"

    @property
    def source(self) -> BorderSource:
        return BorderSource.ROBOT_PATH if self.value.startswith("robot_path") else BorderSource.MARKER_TRAIL

    @property
    def keep_off(self) -> KeepOffMethod:
        return KeepOffMethod.PAPER if self.value.endswith("paper") else KeepOffMethod.EXACT

    @property
    def title(self) -> str:
        border = "robot path" if self.source is BorderSource.ROBOT_PATH else "marker trail"
        side = "paper's keep-off" if self.keep_off is KeepOffMethod.PAPER else "exact keep-off"
        return f"{border} + {side}"

    @classmethod
    def of(cls, source: BorderSource, keep_off: KeepOffMethod) -> Method:
        return cls(f"{source.value}+{keep_off.value}")


# The paper's method, and the improved one this project proposes (marker trail as the border,
# the marker's 3-D position as the keep-off point). The report shows all four combinations.
PAPER_METHOD = Method.PAPER
OUR_METHOD = Method.TRAIL_EXACT


@dataclass(frozen=True)
class TrialTask:
    """One run: ``experiment`` ("main", "sweep", "ablation"), a ``config`` label within it, the map,
    the 1-based trial and scenario overrides (as in a scenario file). ``params`` are numbers that
    describe the config for tables and plots (e.g. ``{"sigma_xy_m": 0.06}``)."""

    experiment: str
    config: str
    map: DatasetMap
    trial: int
    overrides: Mapping[str, Any] = field(default_factory=dict)
    params: Mapping[str, float] = field(default_factory=dict)

    @property
    def key(self) -> str:
        """What determines the outcome: two tasks with the same key give the same record."""
        return json.dumps([self.map.name, self.trial, self.overrides], sort_keys=True, default=str)


@dataclass(frozen=True)
class MethodScore:
    """One method's border on one trial: ``ok`` False with ``reason`` when it gave none.
    Fractions in [0, 1], deviations in metres."""

    method: Method
    ok: bool
    reason: str = ""
    jaccard: float = math.nan
    iou: float = math.nan
    iou_map: float = math.nan
    deviation_mean_m: float = math.nan
    deviation_max_m: float = math.nan
    side_correct: bool | None = None
    learned_length_m: float = math.nan
    vertices: int = 0
    polygon: FloatArray | None = None


@dataclass(frozen=True)
class TrialRecord:
    """The reduced outcome of one task (see the module docstring). Paths (N, 2) metres, thinned
    to ~1 cm for pictures."""

    experiment: str
    config: str
    params: Mapping[str, float]
    map_name: str
    trial: int
    seed: int
    border_length_m: float
    keep_off: str
    convex: bool
    success: bool
    reason: str
    teaching_time_s: float
    sim_time_s: float
    wall_time_s: float
    frames: int
    scores: tuple[MethodScore, ...]
    recorded_path: FloatArray
    marker_trail: FloatArray
    true_path: FloatArray

    def score(self, method: Method) -> MethodScore:
        for s in self.scores:
            if s.method is method:
                return s
        return MethodScore(method, False, "not scored")


def _thin(points: FloatArray, tolerance: float = 0.01) -> FloatArray:
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) < 4:
        return p
    return np.asarray(simplify(p, tolerance, closed=False), dtype=np.float64)


def score_result(result: Any, task: TrialTask) -> TrialRecord:
    """Reduce a simulator ``TrialResult`` to a ``TrialRecord``: every method's border scored
    against the trial's ground truth (the prior with the true border merged)."""
    from ..core.fusion import apply_border
    from ..core.metrics import border_deviation, iou, jaccard

    truth = result.ground_truth
    prior = result.prior
    true_polygon = result.scenario.border
    scores = []
    for method in Method:
        if not result.success:
            scores.append(MethodScore(method, False, result.reason))
            continue
        made = result.variants.get((method.source, method.keep_off), "not made by the session")
        if isinstance(made, str):
            scores.append(MethodScore(method, False, made))
            continue
        posterior = apply_border(prior, made)
        dev = border_deviation(made.polygon, true_polygon)
        scores.append(
            MethodScore(
                method,
                True,
                "",
                jaccard=jaccard(posterior, truth),
                iou=iou(posterior, truth, exclude=prior),
                iou_map=iou(posterior, truth),
                deviation_mean_m=dev.mean_m,
                deviation_max_m=dev.max_m,
                side_correct=made.side is result.scenario.keep_off,
                learned_length_m=made.length,
                vertices=len(made.polygon),
                polygon=np.asarray(made.polygon, dtype=np.float64).copy(),
            )
        )
    tt = result.teaching_time_s
    return TrialRecord(
        experiment=task.experiment,
        config=task.config,
        params=dict(task.params),
        map_name=task.map.name,
        trial=task.trial,
        seed=int(result.scenario.seed),
        border_length_m=float(result.border_length_m),
        keep_off=result.scenario.keep_off.value,
        convex=task.map.convex,
        success=bool(result.success),
        reason=str(result.reason),
        teaching_time_s=math.nan if tt is None else float(tt),
        sim_time_s=float(result.sim_time_s),
        wall_time_s=float(result.wall_time_s),
        frames=int(result.timing.frames),
        scores=tuple(scores),
        recorded_path=_thin(result.recorded_path),
        marker_trail=_thin(result.marker_trail),
        true_path=_thin(np.asarray(result.true_path)[:, 1:3]),
    )


def failed_record(task: TrialTask, reason: str, wall_time_s: float = 0.0) -> TrialRecord:
    """The record of a task that could not run (its scenario was rejected or the run raised)."""
    try:
        seed = task.map.trial(task.trial).seed
    except Exception:
        seed = -1
    empty = np.zeros((0, 2))
    return TrialRecord(
        experiment=task.experiment,
        config=task.config,
        params=dict(task.params),
        map_name=task.map.name,
        trial=task.trial,
        seed=seed,
        border_length_m=task.map.length_m,
        keep_off=task.map.keep_off.value,
        convex=task.map.convex,
        success=False,
        reason=reason,
        teaching_time_s=math.nan,
        sim_time_s=math.nan,
        wall_time_s=wall_time_s,
        frames=0,
        scores=tuple(MethodScore(m, False, reason) for m in Method),
        recorded_path=empty,
        marker_trail=empty,
        true_path=empty,
    )


def run_task(task: TrialTask) -> TrialRecord:
    """Run one task in this process. Never raises for a trial's own failure: a scenario the
    simulator rejects or an exception in the run becomes a failed record naming the error."""
    from ..sim.runner import run_scenario

    t0 = time.perf_counter()
    try:
        scenario = task.map.scenario(task.trial, task.overrides)
        result = run_scenario(scenario)
        return score_result(result, task)
    except Exception as exc:  # a crashed trial is a failed trial, shown with its reason
        return failed_record(task, f"error: {type(exc).__name__}: {exc}", time.perf_counter() - t0)


def _init_worker() -> None:
    # One worker per core: libraries must not start their own thread pools on top.
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"
    try:
        import cv2

        cv2.setNumThreads(1)
    except ImportError:  # pragma: no cover - cv2 is a dependency
        pass


ProgressHook = Callable[[TrialRecord], None]


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


def run_tasks(
    tasks: Sequence[TrialTask],
    workers: int | None = None,
    progress: bool = False,
    description: str = "trials",
    on_record: ProgressHook | None = None,
    known: Mapping[str, TrialRecord] | None = None,
) -> list[TrialRecord]:
    """Run every task, ``workers`` processes at a time (default: one per CPU; 1 runs in this
    process), with a tqdm progress bar when ``progress``. Tasks with equal ``key`` run once, and
    not at all when ``known`` (key -> record, e.g. from ``records_by_key`` of an earlier run) has
    them. Returns the records in task order (each relabelled with its task's experiment and config)."""
    n = default_workers() if workers is None else max(1, int(workers))
    done: dict[str, TrialRecord] = dict(known or {})
    unique: dict[str, TrialTask] = {}
    for t in tasks:
        if t.key not in done:
            unique.setdefault(t.key, t)
    todo = list(unique.values())
    bar = _bar(len(todo), description) if progress else None

    def finished(task: TrialTask, rec: TrialRecord) -> None:
        done[task.key] = rec
        if bar is not None:
            bar.update(1)
            failed = sum(1 for k in unique if k in done and not done[k].success)
            bar.set_postfix_str(f"{failed} failed" if failed else "", refresh=False)
        if on_record is not None:
            on_record(rec)

    try:
        if n == 1 or len(todo) <= 1:
            for task in todo:
                finished(task, run_task(task))
        else:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor, as_completed

            # spawn, not fork: a forked child inherits OpenCV's and tqdm's threads and locks.
            ctx = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(max_workers=min(n, len(todo)), mp_context=ctx, initializer=_init_worker) as pool:
                futures = {pool.submit(run_task, task): task for task in todo}
                for fut in as_completed(futures):
                    task = futures[fut]
                    try:
                        rec = fut.result()
                    except Exception as exc:  # the worker process itself died
                        rec = failed_record(task, f"error: worker failed: {type(exc).__name__}: {exc}")
                    finished(task, rec)
    finally:
        if bar is not None:
            bar.close()
    out = []
    for t in tasks:
        rec = done[t.key]
        if rec.experiment != t.experiment or rec.config != t.config or dict(rec.params) != dict(t.params):
            rec = _relabel(rec, t)
        out.append(rec)
    return out


def records_by_key(tasks: Sequence[TrialTask], records: Sequence[TrialRecord]) -> dict[str, TrialRecord]:
    """key -> record of tasks run together (``run_tasks`` returns records in task order)."""
    return {t.key: r for t, r in zip(tasks, records)}


def _relabel(rec: TrialRecord, task: TrialTask) -> TrialRecord:
    import dataclasses

    return dataclasses.replace(rec, experiment=task.experiment, config=task.config, params=dict(task.params))


def _bar(total: int, description: str) -> Any:
    import sys

    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return None
    return tqdm(total=total, desc=description, unit="trial", file=sys.stderr, dynamic_ncols=True)


# ----------------------------------------------------------------------------- experiments


def main_tasks(maps: Sequence[DatasetMap], trials: int) -> list[TrialTask]:
    """The paper's protocol: ``trials`` trials per map under the default noise."""
    return [
        TrialTask("main", "default", m, t.index)
        for m in maps
        for t in m.trials[: max(0, trials)]
    ]
