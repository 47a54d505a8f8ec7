"""Running evaluation trials in worker processes and scoring every method on each of them.

A ``TrialTask`` is one dataset map, one trial (start pose and seed) and optional scenario
overrides (noise, teacher, camera: for the sensitivity sweep and the noise-source ablation). A
worker runs the simulator on it and reduces the ``TrialResult`` to a small, picklable
``TrialRecord``: the trial's outcome and, for each ``Method`` (border source x keep-off method),
the scores of the border that method makes from the *same* recording against the same ground
truth. A failed trial (collision, time limit, a teaching that failed or raised) is a record with
``success`` False and every method failed; nothing is dropped.

Failure is strict: a trial fails unless it ends ``done`` with the learned side equal to the true
one (``sim.metrics.TrialCause``); a method fails on a trial when the trial failed, when it made no
border, or when its border keeps off the wrong side. A failed method is scored with the unchanged
map (the prior), so it counts in every mean and min instead of being left out.

The *localization floor* of a trial is the teacher's true cube path while the teacher walked the
border (its blue phase), each position moved onto the nearest point of the true border (so that
the teacher's own habits, a guide's swings past corners, a novice's overshoots, the placement
noise, are not counted) and put through the same localization error the session saw at that
frame (the estimated pose composed with the inverse true pose), made into a polygon the way the
session makes one, with the true side: what perfect following and perfect perception would have
learned under that localization error.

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
from typing import Any, ClassVar

import numpy as np

from ..core.geometry import FloatArray, simplify
from ..teaching.config import BorderSource, KeepOffMethod, TeachingConfig
from .dataset import DatasetMap


@dataclass(frozen=True)
class Method:
    """A border source with a keep-off method; ``value`` is the label used in files. Every
    combination the teaching layer offers is one (``Method.all()``), so a new border source is
    scored without a change here."""

    source: BorderSource
    keep_off: KeepOffMethod

    PAPER: ClassVar[Method]
    PATH_EXACT: ClassVar[Method]
    TRAIL_PAPER: ClassVar[Method]
    TRAIL_EXACT: ClassVar[Method]

    @property
    def value(self) -> str:
        return f"{self.source.value}+{self.keep_off.value}"

    @property
    def title(self) -> str:
        border = self.source.value.replace("_", " ")
        side = "paper's keep-off" if self.keep_off is KeepOffMethod.PAPER else "exact keep-off"
        return f"{border} + {side}"

    @classmethod
    def of(cls, source: BorderSource, keep_off: KeepOffMethod) -> Method:
        return cls(source, keep_off)

    @classmethod
    def parse(cls, label: str) -> Method:
        for m in cls.all():
            if m.value == label:
                return m
        raise ValueError(f"no method {label!r}")

    @classmethod
    def all(cls) -> tuple[Method, ...]:
        return tuple(cls(s, k) for s in BorderSource for k in KeepOffMethod)


Method.PAPER = Method(BorderSource.ROBOT_PATH, KeepOffMethod.PAPER)
Method.PATH_EXACT = Method(BorderSource.ROBOT_PATH, KeepOffMethod.EXACT)
Method.TRAIL_PAPER = Method(BorderSource.MARKER_TRAIL, KeepOffMethod.PAPER)
Method.TRAIL_EXACT = Method(BorderSource.MARKER_TRAIL, KeepOffMethod.EXACT)

# The paper's method, and the teaching's default (what a user gets): the one the targets are for.
PAPER_METHOD = Method.PAPER
_DEFAULTS = TeachingConfig()
OUR_METHOD = Method(_DEFAULTS.border_source, _DEFAULTS.keep_off_method)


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
    region_iou: float = math.nan
    cause: str = "done"
    deviation_mean_m: float = math.nan
    deviation_max_m: float = math.nan
    side_correct: bool | None = None
    learned_length_m: float = math.nan
    vertices: int = 0
    polygon: FloatArray | None = None


@dataclass(frozen=True)
class TrialRecord:
    """The reduced outcome of one task (see the module docstring). Paths (N, 2) metres, thinned
    to ~1 cm for pictures. ``cause``: how the trial ended (``TrialCause`` value); ``floor``: the
    localization floor scored like a method (``ok`` False when it could not be made)."""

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
    cause: str = "done"
    floor: MethodScore | None = None
    real_time_factor: float = math.nan
    cpu_time_s: float = math.nan

    def score(self, method: Method) -> MethodScore:
        for s in self.scores:
            if s.method == method:
                return s
        return MethodScore(method, False, "not scored")


def _thin(points: FloatArray, tolerance: float = 0.01) -> FloatArray:
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) < 4:
        return p
    return np.asarray(simplify(p, tolerance, closed=False), dtype=np.float64)


def _failed_score(method: Method, reason: str, cause: str, unchanged: tuple[float, float, float]) -> MethodScore:
    j, i, r = unchanged
    return MethodScore(method, False, reason, jaccard=j, iou=i, iou_map=math.nan, region_iou=r, cause=cause)


def _score_border(made: Any, method: Method, result: Any, unchanged: tuple[float, float, float],
                  deviations: dict[bytes, Any] | None = None) -> MethodScore:
    """A method's border (or the floor's) scored against the trial's ground truth; a wrong side
    is a failure scored with the unchanged map. ``deviations``: the trial's deviations so far by
    polygon (the keep-off methods of one border source share their polygon)."""
    from ..core.fusion import apply_border
    from ..core.metrics import border_deviation, iou, jaccard
    from ..sim.metrics import region_iou

    truth, prior, keep_off = result.ground_truth, result.prior, result.scenario.keep_off
    if getattr(made, "kind", "polygon") != "polygon":
        # A closed border learned as a line (its recording ended 1 m or more from its start) keeps
        # off the wrong region: a wrong side, never an error that drops the trial.
        return _failed_score(method, f"wrong side: learned a {made.kind}, not a closed border", "wrong_side",
                             unchanged)
    side_correct = made.side is keep_off
    posterior = apply_border(prior, made)
    poly = np.ascontiguousarray(made.polygon, dtype=np.float64)
    key = poly.tobytes() + bytes(str(poly.shape), "ascii")
    dev = None if deviations is None else deviations.get(key)
    if dev is None:
        dev = border_deviation(made.polygon, result.scenario.border)
        if deviations is not None:
            deviations[key] = dev
    common = dict(
        deviation_mean_m=dev.mean_m,
        deviation_max_m=dev.max_m,
        side_correct=side_correct,
        learned_length_m=made.length,
        vertices=len(made.polygon),
        polygon=np.asarray(made.polygon, dtype=np.float64).copy(),
    )
    if not side_correct:
        j, i, r = unchanged
        return MethodScore(method, False, f"wrong side: kept off the {made.side.value}", jaccard=j, iou=i,
                           iou_map=math.nan, region_iou=r, cause="wrong_side", **common)
    return MethodScore(
        method,
        True,
        "",
        jaccard=jaccard(posterior, truth),
        iou=iou(posterior, truth, exclude=prior),
        iou_map=iou(posterior, truth),
        region_iou=region_iou(prior, posterior, truth, keep_off),
        **common,
    )


def nearest_on_polygon(points: FloatArray, polygon: FloatArray) -> FloatArray:
    """The nearest point (N, 2) of the closed polygon's outline to each point (N, 2); NaN rows
    stay NaN."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    a = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
    b = np.roll(a, -1, axis=0)
    ab = b - a
    denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
    t = np.clip(np.einsum("nij,ij->ni", p[:, None, :] - a[None], ab) / denom, 0.0, 1.0)
    q = a[None] + t[:, :, None] * ab[None]
    d = np.einsum("nij,nij->ni", q - p[:, None, :], q - p[:, None, :])
    k = np.argmin(np.where(np.isfinite(d), d, np.inf), axis=1)
    out: FloatArray = q[np.arange(len(p)), k]
    out[~np.all(np.isfinite(p), axis=1)] = np.nan
    return out


def floor_trail(result: Any) -> FloatArray:
    """The teacher's true cube positions (M, 2) while walking the border, moved onto the true
    border and put through the localization error of its frame: estimate ∘ truth⁻¹ (see the
    module docstring)."""
    from ..core.geometry import Pose2D

    cube = np.asarray(result.cube_path, dtype=np.float64).reshape(-1, 4)
    true = np.asarray(result.true_path, dtype=np.float64)
    est = np.asarray(result.estimated_path, dtype=np.float64)
    keep = (cube[:, 3] > 0.5) & np.isfinite(cube[:, 1]) & np.isfinite(cube[:, 2])
    on_border = nearest_on_polygon(cube[:, 1:3], np.asarray(result.scenario.border, dtype=np.float64))
    out = []
    rows = np.nonzero(keep)[0]
    # Python floats, one frame at a time: Pose2D.transform_points's arithmetic without a numpy
    # array per point (thousands of frames per trial).
    for (tx, ty, tth), (ex, ey, eth), (px, py) in zip(
        true[rows, 1:4].tolist(), est[rows, 1:4].tolist(), on_border[rows].tolist()
    ):
        err = Pose2D(ex, ey, eth).compose(Pose2D(tx, ty, tth).inverse())
        c, s = math.cos(err.theta), math.sin(err.theta)
        out.append((err.x + c * px - s * py, err.y + s * px + c * py))
    return np.asarray(out, dtype=np.float64).reshape(-1, 2)


def _floor_score(result: Any, unchanged: tuple[float, float, float]) -> MethodScore:
    from ..core.border import Border
    from ..errors import TeachingError
    from ..teaching.extraction import extract_polygon

    method = OUR_METHOD
    pts = floor_trail(result)
    cfg = result.scenario.teaching
    try:
        poly = extract_polygon(
            pts,
            tolerance_m=cfg.simplify_tolerance_cells * result.prior.resolution,
            min_area_m2=cfg.min_area_m2,
            close_distance_m=cfg.close_loop_distance_m,
            what="localization floor",
        )
    except TeachingError as exc:
        return _failed_score(method, str(exc), "no_floor", unchanged)
    made = Border.with_side(poly, result.scenario.keep_off, source="localization floor")
    return _score_border(made, method, result, unchanged)


def score_result(result: Any, task: TrialTask) -> TrialRecord:
    """Reduce a simulator ``TrialResult`` to a ``TrialRecord``: every method's border scored
    against the trial's ground truth (the prior with the true border merged), and the floor."""
    from ..core.metrics import iou, jaccard
    from ..sim.metrics import TrialCause, region_iou

    truth = result.ground_truth
    prior = result.prior
    unchanged = (jaccard(prior, truth), iou(prior, truth, exclude=prior),
                 region_iou(prior, prior, truth, result.scenario.keep_off))
    cause = result.cause
    # The session's own failures fail every method: each would have met the same end.
    trial_broken = cause.failed and cause is not TrialCause.WRONG_SIDE
    scores = []
    deviations: dict[bytes, Any] = {}
    for method in Method.all():
        if trial_broken:
            scores.append(_failed_score(method, result.reason, cause.value, unchanged))
            continue
        made = result.variants.get((method.source, method.keep_off), "not made by the session")
        if isinstance(made, str):
            scores.append(_failed_score(method, made, "no_border", unchanged))
            continue
        scores.append(_score_border(made, method, result, unchanged, deviations))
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
        success=not cause.failed,
        reason=str(result.reason) if cause is not TrialCause.WRONG_SIDE else "done with the wrong side kept off",
        teaching_time_s=math.nan if tt is None else float(tt),
        sim_time_s=float(result.sim_time_s),
        wall_time_s=float(result.wall_time_s),
        frames=int(result.timing.frames),
        scores=tuple(scores),
        recorded_path=_thin(result.recorded_path),
        marker_trail=_thin(result.marker_trail),
        true_path=_thin(np.asarray(result.true_path)[:, 1:3]),
        cause=cause.value,
        floor=_floor_score(result, unchanged),
        real_time_factor=float(result.real_time_factor),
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
        scores=tuple(MethodScore(m, False, reason, cause="error") for m in Method.all()),
        recorded_path=empty,
        marker_trail=empty,
        true_path=empty,
        cause="error",
    )


def run_task(task: TrialTask) -> TrialRecord:
    """Run one task in this process. Never raises for a trial's own failure: a scenario the
    simulator rejects or an exception in the run becomes a failed record naming the error.

    The record's ``wall_time_s`` is the whole task in this process, from reading the scenario
    to the scored record (the simulation, building its world, scoring every method and the
    floor), on the wall clock; ``cpu_time_s`` the same span in this process's CPU time (what
    the work costs, whatever else the machine runs); ``real_time_factor`` simulated seconds over
    that wall time. A worker process's start-up is not in it (``evaluate`` reports the pool's
    figure beside it)."""
    import dataclasses

    from ..sim.runner import run_scenario

    t0, c0 = time.perf_counter(), time.process_time()
    try:
        scenario = task.map.scenario(task.trial, task.overrides)
        result = run_scenario(scenario)
        rec = score_result(result, task)
    except Exception as exc:  # a crashed trial is a failed trial, shown with its reason
        rec = failed_record(task, f"error: {type(exc).__name__}: {exc}")
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    rtf = rec.sim_time_s / wall if wall > 0 and math.isfinite(rec.sim_time_s) else math.nan
    return dataclasses.replace(rec, wall_time_s=wall, cpu_time_s=cpu, real_time_factor=rtf)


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
