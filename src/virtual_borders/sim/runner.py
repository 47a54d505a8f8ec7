"""Running one scenario: the real teaching stack in the loop with the simulated world.

The world is ``stepper.SteppedSimulation`` (the same one the ROS bridge drives); this module closes
the loop with an in-process ``TeachingSession`` and keeps the record. Per physics tick
(``robot.physics_hz``): the base follows the last command within its limits, odometry integrates
the motion with noise, and the robot disc is checked against the map (a collision ends the trial
FAILED). Per camera frame (``camera.rate_hz``): the teacher reacts to the robot's true pose, the
camera renders the frame from the true pose, and the teaching session steps on the frame and the
*estimated* pose (``map_from_odom ∘ odom_from_base``); its command holds until the next frame
(and for at most the base's ``command_timeout_s``). The localizer corrects ``map_from_odom`` at
its own rate.

The interface is the scenario's (``interface:``), built by name through
``interfaces.registry``; the runner hands it what the stepper produced for it and learns what it
saw (for the animation) from its typed output only.

The wall clock (``time.perf_counter``) is read here only, to report how fast the run was; the
simulation itself runs on simulated time.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.border import Border
from ..core.geometry import FloatArray, Pose2D
from ..core.grid import OccupancyGrid
from ..core.kinds import TaughtBorder, spec_of
from ..core.kinds.split import Split
from ..core.kinds.wall import Wall
from ..core.metrics import border_deviation, iou, jaccard
from ..teaching.config import BorderSource, KeepOffMethod
from ..teaching.events import OutcomeKind, TeachingState
from ..teaching.hri import HumanRobotInterface, InterfaceOutput
from .metrics import TrialCause, region_iou
from .scenario import Scenario
from .stepper import CameraFrame, SteppedSimulation, load_world
from .teacher import Colour, TeacherPhase
from .world import World

__all__ = [
    "AnimationFrame",
    "Progress",
    "ProgressCallback",
    "TimedEvent",
    "Timing",
    "TrialCause",
    "TrialResult",
    "load_world",
    "run_scenario",
]


@dataclass(frozen=True)
class TimedEvent:
    """Something that happened at simulated time ``t`` (s): ``source`` is "session" (a teaching
    event the session handled), "teacher" or "sim"."""

    t: float
    source: str
    kind: str
    detail: str = ""

    def to_json(self) -> dict[str, Any]:
        return {"t": round(self.t, 4), "source": self.source, "kind": self.kind, "detail": self.detail}


@dataclass(frozen=True)
class Progress:
    """Handed to the ``progress`` callback about once per simulated second."""

    sim_time_s: float
    state: TeachingState
    phase: TeacherPhase
    fraction: float  # of the teacher's work: leading, one loop of the border, showing the side


@dataclass(frozen=True)
class Timing:
    """Wall-clock seconds spent per part of the run, and the number of camera frames."""

    frames: int
    render_s: float
    session_s: float
    total_s: float

    @property
    def render_fps(self) -> float:
        return self.frames / self.render_s if self.render_s > 0 else math.inf

    @property
    def session_fps(self) -> float:
        """Frames per second through the teaching session (marker detection and pose estimation
        dominate it)."""
        return self.frames / self.session_s if self.session_s > 0 else math.inf


@dataclass(frozen=True, eq=False)
class AnimationFrame:
    """A snapshot for the animation: the camera image at half size (None for an interface without
    images), what the interface marked on it (corners (K, 2) in half-size pixels, label), the
    label of the chosen one, the true and estimated poses."""

    t: float
    image: NDArray[np.uint8] | None
    detections: tuple[tuple[str, FloatArray], ...]
    chosen: str | None
    true_pose: Pose2D
    estimated_pose: Pose2D
    cube_xy: FloatArray | None
    colour: Colour
    state: TeachingState


@dataclass(frozen=True, eq=False)
class TrialResult:
    """The outcome of one simulated teaching.

    ``jaccard``: the paper's figure (equal cells / all cells) of the posterior against the ground
    truth (prior + the true border with the true keep-off side). ``iou``: intersection over union
    of the cells the borders made occupied (the prior's occupied cells left out), the strict
    figure; ``iou_map`` over all occupied cells. ``border_deviation_m``: (mean, max) distance
    between the learned and the true border, None without a learned border.
    ``teaching_time_s``: from entering RECORD to DONE, as the paper measures it.
    ``region_iou``: the IoU of the border's own region (``sim.metrics``), scored with the
    unchanged map when the trial failed; ``cause``: how it ended (only DONE with the right side
    is a success). ``cube_path`` (N, 4): t, x, y of the true cube (NaN while hidden) and 1.0
    where the teacher was walking the border (its RECORD phase, blue), at every camera frame,
    aligned with ``true_path``.
    ``true_path`` (N, 6): t, x, y, theta, v, omega of the true base at every camera frame;
    ``estimated_path`` (N, 4): t, x, y, theta of the estimate the session was given.
    ``variants``: the session's ``border_variants()`` (every border source x keep-off method from
    the same recording; a str is why that combination gave no border).
    """

    scenario: Scenario
    success: bool
    reason: str
    outcome: OutcomeKind | None
    jaccard: float
    iou: float
    iou_map: float
    border_deviation_m: tuple[float, float] | None
    teaching_time_s: float | None
    border_length_m: float
    learned_length_m: float | None
    side_correct: bool | None
    region_iou: float
    cause: TrialCause
    sim_time_s: float
    wall_time_s: float
    events: tuple[TimedEvent, ...]
    border: TaughtBorder | None
    true_border: TaughtBorder
    prior: OccupancyGrid
    posterior: OccupancyGrid
    ground_truth: OccupancyGrid
    true_path: FloatArray
    estimated_path: FloatArray
    cube_path: FloatArray
    recorded_path: FloatArray
    marker_trail: FloatArray
    keep_off_point: FloatArray | None
    variants: dict[tuple[BorderSource, KeepOffMethod], TaughtBorder | str]
    timing: Timing
    world: World
    frames: tuple[AnimationFrame, ...] = field(default=())

    @property
    def real_time_factor(self) -> float:
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else math.inf

    def to_json(self) -> dict[str, Any]:
        """The result.json document."""
        dev = self.border_deviation_m

        def num(x: float | None, nd: int = 6) -> float | None:
            return None if x is None or not math.isfinite(x) else round(float(x), nd)

        return {
            "scenario": self.scenario.name,
            "success": self.success,
            "cause": self.cause.value,
            "failed": self.cause.failed,
            "reason": self.reason,
            "outcome": self.outcome.value if self.outcome else None,
            "jaccard": num(self.jaccard),
            "iou": num(self.iou),
            "iou_map": num(self.iou_map),
            "region_iou": num(self.region_iou),
            "border_deviation_m": None if dev is None else {"mean": num(dev[0]), "max": num(dev[1])},
            "teaching_time_s": num(self.teaching_time_s, 3),
            "border_length_m": num(self.border_length_m, 4),
            "learned_length_m": num(self.learned_length_m, 4),
            "interface": self.scenario.interface,
            "keep_off": self.scenario.keep_off.value,
            "learned_keep_off": spec_of(self.border).summary(self.border)["side"] if self.border else None,
            "side_correct": self.side_correct,
            "sim_time_s": num(self.sim_time_s, 3),
            "wall_time_s": num(self.wall_time_s, 3),
            "real_time_factor": num(self.real_time_factor, 2),
            "frames": self.timing.frames,
            "render_fps": num(self.timing.render_fps, 1),
            "session_fps": num(self.timing.session_fps, 1),
            "learned_border": None if self.border is None else _border_json(self.border),
            "variants": {
                f"{s.value}/{m.value}": (
                    v if isinstance(v, str) else {k: spec_of(v).summary(v)[k] for k in ("side", "vertices")}
                )
                for (s, m), v in self.variants.items()
            },
            "events": [e.to_json() for e in self.events],
            "config": self.scenario.summary(),
        }


ProgressCallback = Callable[[Progress], None]


def run_scenario(
    scenario: Scenario,
    progress: ProgressCallback | None = None,
    animation_every_s: float | None = None,
) -> TrialResult:
    """Run one scenario to its end (DONE, CANCELLED, FAILED, collision or time limit).

    ``animation_every_s``: keep an ``AnimationFrame`` every so many simulated seconds (for the
    demo's GIF); None keeps none.
    """
    wall0 = time.perf_counter()
    sim = SteppedSimulation(scenario)
    prior = sim.prior

    from ..interfaces.registry import InterfaceContext
    from ..teaching.session import TeachingSession

    context = InterfaceContext(sim.intrinsics, sim.mount, markers=sim.marker_config, seed=sim.seed)
    interface = _Tap(sim.interface_spec.factory(context))
    session = TeachingSession(interface, sim.mount, scenario.teaching, prior=prior)
    teacher = sim.teacher

    events: list[TimedEvent] = []
    true_rows: list[tuple[float, ...]] = []
    est_rows: list[tuple[float, ...]] = []
    cube_rows: list[tuple[float, ...]] = []
    frames: list[AnimationFrame] = []
    next_anim = 0.0
    next_progress = 0.0
    v_cmd = w_cmd = 0.0
    cmd_t = -math.inf
    render_s = session_s = 0.0
    n_frames = 0
    failure: str | None = None
    teacher_logged = 0
    eps = 1e-9
    while True:
        t = sim.t
        if sim.camera_due():
            w0 = time.perf_counter()
            frame = sim.frame()
            w1 = time.perf_counter()
            step = session.step(t, frame.estimate, frame.observation)
            w2 = time.perf_counter()
            render_s += w1 - w0
            session_s += w2 - w1
            n_frames += 1
            v_cmd, w_cmd, cmd_t = step.command.v, step.command.omega, t
            true_rows.append((t, frame.true_pose.x, frame.true_pose.y, frame.true_pose.theta, frame.v, frame.omega))
            est = frame.estimate
            est_rows.append((t, est.x, est.y, est.theta))
            cx, cy = (math.nan, math.nan) if frame.cube is None else (frame.cube.x, frame.cube.y)
            cube_rows.append((t, cx, cy, 1.0 if frame.phase is TeacherPhase.RECORD else 0.0))
            for ev in step.events:
                events.append(TimedEvent(ev.t, "session", ev.kind.value, ev.detail))
            for tt, what in teacher.log[teacher_logged:]:
                events.append(TimedEvent(tt, "teacher", "phase", what))
            teacher_logged = len(teacher.log)
            if animation_every_s is not None and t >= next_anim - eps:
                next_anim += animation_every_s
                frames.append(_snapshot(frame, interface.last, step.state))
            if progress is not None and t >= next_progress - eps:
                next_progress += 1.0
                progress(Progress(t, step.state, teacher.phase, teacher.progress_fraction()))
            if session.outcome is not None:
                break
        if t >= scenario.time_limit_s:
            failure = f"time limit of {scenario.time_limit_s:g} s reached in state {session.state.name}"
            events.append(TimedEvent(t, "sim", "time_limit", failure))
            break
        collision = sim.tick(v_cmd, w_cmd, sim.fresh(cmd_t))
        if collision is not None:
            failure = collision.message
            events.append(TimedEvent(collision.t, "sim", "collision", failure))
            break
    sim_time = sim.t

    outcome = session.outcome
    border = session.border if outcome is not None and outcome.kind is OutcomeKind.DONE else None
    posterior = session.posterior if (border is not None and session.posterior is not None) else prior
    ground_truth = sim.ground_truth
    dev = None
    if isinstance(border, Border):
        d = border_deviation(border.polygon, scenario.border)
        dev = (d.mean_m, d.max_m)
    elif isinstance(border, (Wall, Split)):
        # The line as taught (its ends not extended) against the true line.
        d = border_deviation(border.drawn, scenario.border, closed=False)
        dev = (d.mean_m, d.max_m)
    teaching_time = None
    if outcome is not None and outcome.kind is OutcomeKind.DONE and session.record_started_t is not None:
        teaching_time = outcome.t - session.record_started_t
    side_correct = None if border is None else _side_correct(border, sim.true_border, prior)
    if failure is not None:
        success, reason = False, failure
        cause = TrialCause.COLLISION if failure.startswith("collision") else TrialCause.TIME_LIMIT
    elif outcome is None:
        success, reason, cause = False, "the teaching did not end", TrialCause.TIME_LIMIT
    else:
        success = outcome.kind is OutcomeKind.DONE
        reason = f"{outcome.kind.value}: {outcome.reason}"
        cause = {
            OutcomeKind.DONE: TrialCause.DONE,
            OutcomeKind.CANCELLED: TrialCause.CANCELLED,
            OutcomeKind.FAILED: TrialCause.SESSION_FAILED,
        }[outcome.kind]
        if cause is TrialCause.DONE and side_correct is False:
            cause = TrialCause.WRONG_SIDE
    # A failed trial is scored as if the map had stayed as it was (a wrong side included: the
    # system should have refused); the whole-map figures keep the posterior as learned.
    scored = posterior if not cause.failed else prior
    events.sort(key=lambda e: e.t)
    wall = time.perf_counter() - wall0
    return TrialResult(
        scenario=scenario,
        success=success,
        reason=reason,
        outcome=outcome.kind if outcome is not None else None,
        jaccard=jaccard(posterior, ground_truth),
        iou=iou(posterior, ground_truth, exclude=prior),
        iou_map=iou(posterior, ground_truth),
        border_deviation_m=dev,
        teaching_time_s=teaching_time,
        border_length_m=scenario.border_length_m,
        learned_length_m=_length(border) if border is not None else None,
        side_correct=side_correct,
        region_iou=region_iou(prior, scored, ground_truth, scenario.keep_off),
        cause=cause,
        sim_time_s=sim_time,
        wall_time_s=wall,
        events=tuple(events),
        border=border,
        true_border=sim.true_border,
        prior=prior,
        posterior=posterior,
        ground_truth=ground_truth,
        true_path=np.asarray(true_rows, dtype=np.float64).reshape(-1, 6),
        estimated_path=np.asarray(est_rows, dtype=np.float64).reshape(-1, 4),
        cube_path=np.asarray(cube_rows, dtype=np.float64).reshape(-1, 4),
        recorded_path=np.asarray(session.recorded_path, dtype=np.float64).reshape(-1, 2),
        marker_trail=np.asarray(session.marker_trail, dtype=np.float64).reshape(-1, 2),
        keep_off_point=teacher.keep_off_point,
        variants=session.border_variants(),
        timing=Timing(n_frames, render_s, session_s, wall),
        world=sim.world,
        frames=tuple(frames),
    )


class _Tap:
    """The interface, with its last output kept (for the animation): the runner learns what the
    interface saw from what it returned, never from its internals."""

    def __init__(self, inner: HumanRobotInterface) -> None:
        self.inner = inner
        self.last = InterfaceOutput()

    def observe(self, t: float, observation: object) -> InterfaceOutput:
        self.last = self.inner.observe(t, observation)
        return self.last

    def reset(self) -> None:
        self.inner.reset()


def _snapshot(frame: CameraFrame, seen: InterfaceOutput, state: TeachingState) -> AnimationFrame:
    small = None
    if frame.image is not None:
        import cv2

        image = frame.image
        small = np.asarray(
            cv2.resize(image, (image.shape[1] // 2, image.shape[0] // 2), interpolation=cv2.INTER_AREA),
            dtype=np.uint8,
        )
    dets = tuple((m.label, np.asarray(m.corners, dtype=np.float64) * 0.5) for m in seen.marks)
    chosen = next((m.label for m in seen.marks if m.chosen), None)
    return AnimationFrame(
        t=frame.t,
        image=small,
        detections=dets,
        chosen=chosen,
        true_pose=frame.true_pose,
        estimated_pose=frame.estimate,
        cube_xy=None if frame.cube is None else frame.cube.xy,
        colour=frame.colour,
        state=state,
    )


def _border_json(b: TaughtBorder) -> dict[str, Any]:
    """A learned border for result.json: a polygon's vertices and seed (the long-standing keys),
    other kinds as their registry entry."""
    if isinstance(b, Border):
        return {
            "polygon": [[round(float(x), 4), round(float(y), 4)] for x, y in b.polygon],
            "seed": [round(float(v), 4) for v in b.seed],
        }
    return {"kind": b.kind, **spec_of(b).to_json(b)}


def _side_correct(learned: TaughtBorder, truth: TaughtBorder, prior: OccupancyGrid) -> bool:
    """Whether the learned border keeps off the true side: a polygon's side; a line's kind, and
    for a split, its seed inside the true kept-off region."""
    if isinstance(learned, Border) and isinstance(truth, Border):
        return learned.side is truth.side
    if learned.kind != truth.kind:
        return False
    if isinstance(learned, Split) and isinstance(truth, Split):
        cx, cy = prior.cell_from_world(np.asarray(learned.seed).reshape(1, 2))[0]
        region = truth.region(prior)
        return bool(0 <= cx < prior.width and 0 <= cy < prior.height and region[cy, cx])
    return True


def _length(b: TaughtBorder) -> float:
    """The learned border's length (m): a polygon's perimeter, a line's length."""
    if isinstance(b, (Border, Wall, Split)):
        return float(b.length)
    return 0.0
