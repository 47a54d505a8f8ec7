"""Running one scenario: the real teaching stack in the loop with the simulated world.

Per physics tick (``robot.physics_hz``): the base follows the last command within its limits,
odometry integrates the motion with noise, and the robot disc is checked against the map (a
collision ends the trial FAILED). Per camera frame (``camera.rate_hz``): the teacher reacts to the
robot's true pose, the camera renders the frame from the true pose, and the teaching session
steps on the frame and the *estimated* pose (``map_from_odom ∘ odom_from_base``); its command
holds until the next frame. The localizer corrects ``map_from_odom`` at its own rate.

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
from ..core.fusion import apply_border
from ..core.geometry import FloatArray, Pose2D, perimeter
from ..core.grid import OccupancyGrid
from ..core.metrics import border_deviation, iou, jaccard
from ..errors import ConfigError
from ..teaching.config import BorderSource, KeepOffMethod
from ..teaching.events import OutcomeKind, TeachingState
from .camera import CameraRenderer, CubePose, build_floor_texture, cube_model_from_layout
from .noise import Localizer, Odometry
from .robot import DiffDriveRobot
from .scenario import Scenario, marker_config
from .teacher import Colour, Teacher, TeacherPhase, ViewCone
from .world import CollisionChecker, World, lab_world, map_world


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
    """A snapshot for the animation: the camera image at half size, the detections on it (corners
    (4, 2) in half-size pixels, marker id), the one chosen, the true and estimated poses."""

    t: float
    image: NDArray[np.uint8]
    detections: tuple[tuple[int, FloatArray], ...]
    chosen: int | None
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
    sim_time_s: float
    wall_time_s: float
    events: tuple[TimedEvent, ...]
    border: Border | None
    true_border: Border
    prior: OccupancyGrid
    posterior: OccupancyGrid
    ground_truth: OccupancyGrid
    true_path: FloatArray
    estimated_path: FloatArray
    recorded_path: FloatArray
    marker_trail: FloatArray
    keep_off_point: FloatArray | None
    variants: dict[tuple[BorderSource, KeepOffMethod], Border | str]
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
            "reason": self.reason,
            "outcome": self.outcome.value if self.outcome else None,
            "jaccard": num(self.jaccard),
            "iou": num(self.iou),
            "iou_map": num(self.iou_map),
            "border_deviation_m": None if dev is None else {"mean": num(dev[0]), "max": num(dev[1])},
            "teaching_time_s": num(self.teaching_time_s, 3),
            "border_length_m": num(self.border_length_m, 4),
            "learned_length_m": num(self.learned_length_m, 4),
            "keep_off": self.scenario.keep_off.value,
            "learned_keep_off": self.border.side.value if self.border else None,
            "side_correct": self.side_correct,
            "sim_time_s": num(self.sim_time_s, 3),
            "wall_time_s": num(self.wall_time_s, 3),
            "real_time_factor": num(self.real_time_factor, 2),
            "frames": self.timing.frames,
            "render_fps": num(self.timing.render_fps, 1),
            "session_fps": num(self.timing.session_fps, 1),
            "learned_border": None
            if self.border is None
            else {
                "polygon": [[round(float(x), 4), round(float(y), 4)] for x, y in self.border.polygon],
                "seed": [round(float(v), 4) for v in self.border.seed],
            },
            "variants": {
                f"{s.value}/{m.value}": (
                    v if isinstance(v, str) else {"side": v.side.value, "vertices": len(v.polygon)}
                )
                for (s, m), v in self.variants.items()
            },
            "events": [e.to_json() for e in self.events],
            "config": self.scenario.summary(),
        }


ProgressCallback = Callable[[Progress], None]


def load_world(scenario: Scenario) -> World:
    return lab_world() if scenario.map_path is None else map_world(scenario.map_path)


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
    world = load_world(scenario)
    prior = world.prior
    _check_fits(scenario, world)

    from ..interfaces.cube import cube_face_markers
    from ..interfaces.markers import MarkerInterface
    from ..teaching.session import TeachingSession

    seeds = np.random.SeedSequence(scenario.seed).spawn(6)
    rng_odom, rng_loc, rng_teacher, rng_cam, rng_tex, _spare = (np.random.default_rng(s) for s in seeds)

    rc = scenario.robot
    checker = CollisionChecker(prior, rc.radius_m)
    if checker.collides(scenario.start_pose.x, scenario.start_pose.y):
        raise ConfigError(
            f"{scenario.where('start_pose')}: expected a free start, got the robot (radius "
            f"{rc.radius_m} m) overlapping an obstacle at ({scenario.start_pose.x}, {scenario.start_pose.y})"
        )
    dt = 1.0 / rc.physics_hz
    robot = DiffDriveRobot(scenario.start_pose, rc)
    odom = Odometry(scenario.noise.odometry, rng_odom, dt)
    loc_cfg = scenario.noise.localization
    localizer = Localizer(loc_cfg, rng_loc, robot.pose, odom.pose)

    mcfg = marker_config(scenario)
    layout = cube_face_markers(mcfg)
    cube = cube_model_from_layout(layout)
    cam = scenario.camera
    focus = np.vstack([scenario.border, scenario.start_pose.xy.reshape(1, 2)])
    floor = build_floor_texture(prior, world.carpet, focus, cam, rng_tex)
    renderer = CameraRenderer(cam, floor, cube, rng_cam)
    interface = MarkerInterface(cam.intrinsics, cam.mount, mcfg)
    session = TeachingSession(interface, cam.mount, scenario.teaching, prior=prior)
    ids = {Colour.GREEN: mcfg.green_id, Colour.BLUE: mcfg.blue_id, Colour.RED: mcfg.red_id}
    view = ViewCone.from_camera(cam, cube.size_m, scenario.teacher.view_margin_deg, scenario.teacher.max_range_m)

    def free_at(p: FloatArray) -> bool:
        return bool(prior.values_at(p.reshape(1, 2), outside=100)[0] == 0)

    teacher = Teacher(
        scenario.teacher,
        scenario.border,
        scenario.keep_off,
        cube,
        ids,
        view,
        rng_teacher,
        robot_stop_m=scenario.teaching.controller.stop_distance_m,
        cancel_at_s=scenario.cancel_at_s,
        free_at=free_at,
    )

    events: list[TimedEvent] = []
    true_rows: list[tuple[float, ...]] = []
    est_rows: list[tuple[float, ...]] = []
    frames: list[AnimationFrame] = []
    cam_period = 1.0 / cam.rate_hz
    loc_period = 1.0 / loc_cfg.rate_hz
    next_cam = 0.0
    next_loc = loc_period
    next_anim = 0.0
    next_progress = 0.0
    v_cmd = w_cmd = 0.0
    cmd_t = -math.inf
    render_s = session_s = 0.0
    n_frames = 0
    failure: str | None = None
    teacher_logged = 0
    k = 0
    t = 0.0
    eps = 1e-9
    while True:
        t = k * dt
        if t >= next_cam - eps:
            next_cam += cam_period
            shown = teacher.update(t, robot.pose)
            w0 = time.perf_counter()
            image = renderer.render(t, robot.pose, shown.cube)
            w1 = time.perf_counter()
            estimate = localizer.estimate(odom.pose)
            step = session.step(t, estimate, image)
            w2 = time.perf_counter()
            render_s += w1 - w0
            session_s += w2 - w1
            n_frames += 1
            v_cmd, w_cmd, cmd_t = step.command.v, step.command.omega, t
            true_rows.append((t, robot.pose.x, robot.pose.y, robot.pose.theta, robot.v, robot.omega))
            est_rows.append((t, estimate.x, estimate.y, estimate.theta))
            for ev in step.events:
                events.append(TimedEvent(ev.t, "session", ev.kind.value, ev.detail))
            for tt, what in teacher.log[teacher_logged:]:
                events.append(TimedEvent(tt, "teacher", "phase", what))
            teacher_logged = len(teacher.log)
            if animation_every_s is not None and t >= next_anim - eps:
                next_anim += animation_every_s
                frames.append(
                    _snapshot(t, image, interface, robot.pose, estimate, shown.cube, shown.colour, step.state)
                )
            if progress is not None and t >= next_progress - eps:
                next_progress += 1.0
                progress(Progress(t, step.state, teacher.phase, teacher.progress_fraction()))
            if session.outcome is not None:
                break
        if t >= scenario.time_limit_s:
            failure = f"time limit of {scenario.time_limit_s:g} s reached in state {session.state.name}"
            events.append(TimedEvent(t, "sim", "time_limit", failure))
            break
        if t >= next_loc - eps:
            next_loc += loc_period
            localizer.update(robot.pose, odom.pose)
        fresh = t - cmd_t <= rc.command_timeout_s
        before = robot.pose
        robot.step(v_cmd if fresh else 0.0, w_cmd if fresh else 0.0, dt)
        odom.update(before, robot.pose)
        k += 1
        if checker.collides(robot.pose.x, robot.pose.y):
            p = robot.pose
            failure = f"collision at ({p.x:.2f}, {p.y:.2f}) m, t = {k * dt:.2f} s"
            events.append(TimedEvent(k * dt, "sim", "collision", failure))
            t = k * dt
            break
    sim_time = t

    outcome = session.outcome
    border = session.border if outcome is not None and outcome.kind is OutcomeKind.DONE else None
    posterior = session.posterior if (border is not None and session.posterior is not None) else prior
    true_border = Border.with_side(scenario.border, scenario.keep_off, source="ground truth")
    ground_truth = apply_border(prior, true_border)
    dev = None
    if border is not None:
        d = border_deviation(border.polygon, scenario.border)
        dev = (d.mean_m, d.max_m)
    teaching_time = None
    if outcome is not None and outcome.kind is OutcomeKind.DONE and session.record_started_t is not None:
        teaching_time = outcome.t - session.record_started_t
    if failure is not None:
        success, reason = False, failure
    elif outcome is None:
        success, reason = False, "the teaching did not end"
    else:
        success = outcome.kind is OutcomeKind.DONE
        reason = f"{outcome.kind.value}: {outcome.reason}"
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
        border_length_m=perimeter(scenario.border),
        learned_length_m=border.length if border is not None else None,
        side_correct=None if border is None else border.side is scenario.keep_off,
        sim_time_s=sim_time,
        wall_time_s=wall,
        events=tuple(events),
        border=border,
        true_border=true_border,
        prior=prior,
        posterior=posterior,
        ground_truth=ground_truth,
        true_path=np.asarray(true_rows, dtype=np.float64).reshape(-1, 6),
        estimated_path=np.asarray(est_rows, dtype=np.float64).reshape(-1, 4),
        recorded_path=np.asarray(session.recorded_path, dtype=np.float64).reshape(-1, 2),
        marker_trail=np.asarray(session.marker_trail, dtype=np.float64).reshape(-1, 2),
        keep_off_point=teacher.keep_off_point,
        variants=session.border_variants(),
        timing=Timing(n_frames, render_s, session_s, wall),
        world=world,
        frames=tuple(frames),
    )


def _check_fits(scenario: Scenario, world: World) -> None:
    """The border and the start must lie on the map."""
    grid = world.prior
    pts = np.vstack([scenario.border, scenario.start_pose.xy.reshape(1, 2)])
    ok = grid.in_bounds(grid.cell_from_world(pts))
    if not ok[:-1].all():
        bad = scenario.border[~ok[:-1]][0]
        raise ConfigError(
            f"{scenario.where('border')}: expected points on the map, got ({bad[0]}, {bad[1]}) outside it"
        )
    if not ok[-1]:
        raise ConfigError(f"{scenario.where('start_pose')}: expected a pose on the map, got one outside it")


def _snapshot(
    t: float,
    image: NDArray[np.uint8],
    interface: Any,
    true_pose: Pose2D,
    estimate: Pose2D,
    cube: CubePose | None,
    colour: Colour,
    state: TeachingState,
) -> AnimationFrame:
    import cv2

    small = cv2.resize(image, (image.shape[1] // 2, image.shape[0] // 2), interpolation=cv2.INTER_AREA)
    dets = tuple(
        (int(d.marker_id), np.asarray(d.corners, dtype=np.float64) * 0.5)
        for d in getattr(interface, "last_detections", ())
    )
    chosen = getattr(interface, "last_chosen", None)
    return AnimationFrame(
        t=t,
        image=np.asarray(small, dtype=np.uint8),
        detections=dets,
        chosen=None if chosen is None else int(chosen.marker_id),
        true_pose=true_pose,
        estimated_pose=estimate,
        cube_xy=None if cube is None else cube.xy,
        colour=colour,
        state=state,
    )
