"""The simulator advanced one physics tick at a time: world, base, odometry, localizer, camera
and teacher of one scenario, without the teaching session.

Whoever drives it closes the loop: ``sim.runner.run_scenario`` with an in-process
``TeachingSession``, the ROS bridge (``ros.bridge``) with a teaching node in another process that
answers with cmd_vel. Both are loops of the same shape over this class::

    while ...:
        if sim.camera_due():
            frame = sim.frame()            # teacher reacts, camera renders
            ... hand frame.image and frame.estimate to the teaching, get a command (cmd_t = sim.t)
        sim.tick(v, omega, sim.fresh(cmd_t))   # localizer, base, collision, odometry

Order within a tick: the camera frame (when due: the teacher moves the cube for the robot's true
pose, then the camera renders it from the true pose), then the localizer (at its rate), then the
base under the last fresh command, the collision check and odometry.

The frame holds what the scenario's interface (``interface:``, by name through
``interfaces.registry``) takes: an ``ImageObservation`` of the rendered image for a camera
interface, or the ``GroundTruthObservation`` (no rendering at all) for ``ideal``.
An injected localization fault (``noise.localization.jump``) shifts map->odom, and with it the
estimate, in the map frame while it lasts.

Seeds: ``SeedSequence(seed).spawn(6)`` gives, in this order, the generators of odometry,
localizer, teacher, camera and floor texture (the sixth is spare). A restarted trial draws new
ones from ``SeedSequence([seed, trial])``; the floor texture stays (it is part of the world).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..core.border import Border
from ..core.camera import CameraIntrinsics, CameraMount
from ..core.fusion import apply_border
from ..core.geometry import FloatArray, Pose2D
from ..core.grid import OccupancyGrid
from ..core.kinds import TaughtBorder
from ..core.kinds.split import make_split
from ..core.kinds.wall import make_wall
from ..errors import BorderError, ConfigError
from ..interfaces.ideal import GroundTruthObservation
from ..interfaces.registry import InterfaceSpec, interface_spec
from ..teaching.hri import ImageObservation
from .camera import CameraRenderer, CubePose, Occluder, build_floor_texture, cube_model_from_layout
from .noise import Localizer, Odometry
from .robot import DiffDriveRobot
from .scenario import Scenario, marker_config
from .teacher import Colour, TeacherPhase, ViewCone, make_teacher
from .world import CollisionChecker, FreeCells, World, lab_world, map_world

# Tolerance when comparing tick times with the camera and localizer schedules (s).
_EPS = 1e-9


@dataclass(frozen=True, eq=False)
class CameraFrame:
    """One rendered frame and the robot's state when it was taken.

    ``t``: simulated seconds; ``image``: uint8 (H, W) grey, None when the interface needs none
    (``ideal``); ``observation``: what the interface takes (``ImageObservation`` or
    ``GroundTruthObservation``). Poses: ``true_pose`` (map frame),
    ``odom_pose`` (odom_from_base), ``map_from_odom`` (the localizer's correction) and
    ``estimate`` = map_from_odom ∘ odom_from_base (what amcl + odometry give a robot; the teaching
    gets this, never the truth). ``v`` (m/s), ``omega`` (rad/s): the base's true velocity.
    ``phase``, ``colour``, ``cube``: what the teacher was doing and showing (``cube`` None when
    the cube is hidden)."""

    t: float
    image: NDArray[np.uint8] | None
    observation: object
    true_pose: Pose2D
    odom_pose: Pose2D
    map_from_odom: Pose2D
    estimate: Pose2D
    v: float
    omega: float
    phase: TeacherPhase
    colour: Colour
    cube: CubePose | None

    @property
    def rendered_image(self) -> NDArray[np.uint8]:
        """The image, for a consumer that needs one (a simulation built with ``render=True``)."""
        if self.image is None:
            raise ConfigError("simulator: this frame has no image (the interface needs none); build the "
                              "simulation with render=True")
        return self.image


@dataclass(frozen=True)
class Collision:
    """The base's disc met an obstacle during the tick that ended at ``t`` (s), at ``pose`` (the
    pose it would have reached; the base was stopped where it was before the tick)."""

    t: float
    pose: Pose2D

    @property
    def message(self) -> str:
        return f"collision at ({self.pose.x:.2f}, {self.pose.y:.2f}) m, t = {self.t:.2f} s"


def load_world(scenario: Scenario) -> World:
    """The scenario's world: the built-in lab or its map file."""
    return lab_world() if scenario.map_path is None else map_world(scenario.map_path)


def check_fits(scenario: Scenario, grid: OccupancyGrid) -> None:
    """The border and the start must lie on the map (ConfigError naming the key otherwise)."""
    pts = np.vstack([scenario.border, scenario.start_pose.xy.reshape(1, 2)])
    ok = grid.in_bounds(grid.cell_from_world(pts))
    if not ok[:-1].all():
        bad = scenario.border[~ok[:-1]][0]
        raise ConfigError(
            f"{scenario.where('border')}: expected points on the map, got ({bad[0]}, {bad[1]}) outside it"
        )
    if not ok[-1]:
        raise ConfigError(f"{scenario.where('start_pose')}: expected a pose on the map, got one outside it")


def check_start(scenario: Scenario, checker: CollisionChecker) -> None:
    """The robot must start clear of the prior's obstacles (ConfigError naming the key)."""
    start = scenario.start_pose
    if checker.collides(start.x, start.y):
        raise ConfigError(
            f"{scenario.where('start_pose')}: expected a free start, got the robot (radius "
            f"{checker.radius} m) overlapping an obstacle at ({start.x}, {start.y})"
        )


class SteppedSimulation:
    """World, base, odometry, localizer, camera and teacher of one scenario.

    ``tick(v, omega, fresh)`` advances one physics step (``dt`` s); before it, ``camera_due()``
    says whether a frame is to be taken at the current time ``t`` (``frame()`` renders it).
    ``restart()`` begins a new trial from the start pose with a fresh teacher while time runs on.
    ``seed`` overrides the scenario's. ``render``: whether to render camera images (None: when
    the scenario's interface takes them; the ROS bridge always needs them). Raises ConfigError
    when the border or the start is off the map or the robot would start overlapping an obstacle.
    """

    def __init__(self, scenario: Scenario, seed: int | None = None, render: bool | None = None) -> None:
        from ..interfaces.cube import cube_face_markers

        self.scenario = scenario
        self.seed = scenario.seed if seed is None else int(seed)
        self.world = load_world(scenario)
        self.prior: OccupancyGrid = self.world.prior
        check_fits(scenario, self.prior)
        rc = scenario.robot
        self.dt = 1.0 / rc.physics_hz
        self.checker = CollisionChecker(self.prior, rc.radius_m)
        check_start(scenario, self.checker)
        self.marker_config = marker_config(scenario)
        self.interface_spec: InterfaceSpec = interface_spec(scenario.interface, scenario.where("interface"))
        # Only a camera interface gets rendered frames; the others get the ground truth.
        self.renders = self.interface_spec.needs is ImageObservation if render is None else bool(render)
        self.occluder = Occluder(self.prior, scenario.camera.occlusion_height_m)
        self.cube = cube_model_from_layout(cube_face_markers(self.marker_config))
        cam = scenario.camera
        self.camera_period = 1.0 / cam.rate_hz
        self._loc_period = 1.0 / scenario.noise.localization.rate_hz
        seeds = np.random.SeedSequence(self.seed).spawn(6)
        rng_tex = np.random.default_rng(seeds[4])
        focus = np.vstack([scenario.border, scenario.start_pose.xy.reshape(1, 2)])
        self._floor = build_floor_texture(self.prior, self.world.carpet, focus, cam, rng_tex)
        self.true_border: TaughtBorder = true_border(scenario, self.prior)
        self.ground_truth: OccupancyGrid = apply_border(self.prior, self.true_border)
        self.trial = 0
        self.t = 0.0
        self._k = 0
        self._t0 = 0.0
        self._start_trial(seeds)

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return self.scenario.camera.intrinsics

    @property
    def mount(self) -> CameraMount:
        return self.scenario.camera.mount

    @property
    def command_timeout_s(self) -> float:
        return float(self.scenario.robot.command_timeout_s)

    def _start_trial(self, seeds: list[np.random.SeedSequence]) -> None:
        sc = self.scenario
        rng_odom, rng_loc, rng_teacher, rng_cam = (np.random.default_rng(s) for s in seeds[:4])
        self.robot = DiffDriveRobot(sc.start_pose, sc.robot)
        self.odometry = Odometry(sc.noise.odometry, rng_odom, self.dt)
        self.localizer = Localizer(sc.noise.localization, rng_loc, self.robot.pose, self.odometry.pose)
        self.renderer = CameraRenderer(sc.camera, self._floor, self.cube, rng_cam, self.occluder)
        mcfg = self.marker_config
        ids = {Colour.GREEN: mcfg.green_id, Colour.BLUE: mcfg.blue_id, Colour.RED: mcfg.red_id}
        view = ViewCone.from_camera(sc.camera, self.cube.size_m, sc.teacher.view_margin_deg, sc.teacher.max_range_m)
        free_at = FreeCells(self.prior)
        eye, half = sc.camera.mount.z, 0.5 * self.cube.size_m
        # The cube's corners, as the renderer judges a face: hidden if any corner is.
        corners = np.array([[dx, dy, z] for dx in (-half, half) for dy in (-half, half) for z in (0.0, 2 * half)])

        def sees(robot: FloatArray, points: FloatArray) -> NDArray[np.bool_]:
            pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
            ends = (np.column_stack([pts, np.zeros(len(pts))])[:, None, :] + corners[None]).reshape(-1, 3)
            hidden = self.occluder.blocked(np.array([robot[0], robot[1], eye]), ends)
            return np.asarray(~hidden.reshape(len(pts), len(corners)).any(axis=1), dtype=bool)

        self.teacher = make_teacher(
            sc.teacher,
            sc.border,
            sc.keep_off,
            self.cube,
            ids,
            view,
            rng_teacher,
            robot_stop_m=sc.teaching.controller.stop_distance_m,
            robot_keep_off_m=sc.teaching.controller.keep_off_range_m,
            robot_radius_m=sc.robot.radius_m,
            cancel_at_s=sc.cancel_at_s,
            free_at=free_at,
            sees=sees,
            kind=sc.kind,
            line_side=sc.line_side,
        )
        # Schedules run on the trial's own clock, so a restarted trial behaves like the first.
        self._t0 = self.t
        self._next_cam = self.t
        self._next_loc = self.t + self._loc_period

    def restart(self) -> None:
        """A new trial: the robot back at the start pose, new noise, the teacher from the start."""
        self.trial += 1
        seeds = np.random.SeedSequence([self.seed, self.trial]).spawn(6)
        self._start_trial(seeds)

    @property
    def trial_time(self) -> float:
        """Seconds since the current trial began (what the teacher's script runs on)."""
        return self.t - self._t0

    def camera_due(self) -> bool:
        """Whether a camera frame is to be taken at the current time (call ``frame()`` then)."""
        return self.t >= self._next_cam - _EPS

    def frame(self) -> CameraFrame:
        """Render the frame due now (the teacher reacts to the true pose first)."""
        self._next_cam += self.camera_period
        tt = self.trial_time
        pose = self.robot.pose
        shown = self.teacher.update(tt, pose)
        image: NDArray[np.uint8] | None = None
        observation: object
        if self.renders:
            image = self.renderer.render(tt, pose, shown.cube)
            observation = ImageObservation(image)
        else:
            seen = shown.cube is not None and self.renderer.sees_cube(pose, shown.cube)
            centre = None if not seen or shown.cube is None else self.renderer.cube_in_camera(pose, shown.cube)
            observation = GroundTruthObservation(centre, shown.colour)
        return CameraFrame(
            t=self.t,
            image=image,
            observation=observation,
            true_pose=pose,
            odom_pose=self.odometry.pose,
            map_from_odom=self.map_from_odom(),
            estimate=self.estimate(),
            v=self.robot.v,
            omega=self.robot.omega,
            phase=shown.phase,
            colour=shown.colour,
            cube=shown.cube,
        )

    def fresh(self, command_t: float) -> bool:
        """Whether a command given at ``command_t`` (s) still drives the base now: older than
        the base's ``command_timeout_s`` it stops (the Kobuki's watchdog)."""
        return self.t - command_t <= self.command_timeout_s

    def tick(self, v_cmd: float, omega_cmd: float, fresh: bool) -> Collision | None:
        """One physics step under the command (m/s, rad/s; zero when not ``fresh``). Returns None
        or, when the base hit an obstacle, the collision (the base is then stopped where it was,
        as by a bumper, and odometry sees no motion)."""
        if self.t >= self._next_loc - _EPS:
            self._next_loc += self._loc_period
            self.localizer.update(self.robot.pose, self.odometry.pose)
        before = self.robot.pose
        self.robot.step(v_cmd if fresh else 0.0, omega_cmd if fresh else 0.0, self.dt)
        hit = None
        if self.checker.collides(self.robot.pose.x, self.robot.pose.y):
            hit = self.robot.pose
            self.robot.pose = before
            self.robot.stop()
        self.odometry.update(before, self.robot.pose)
        self._k += 1
        self.t = self._k * self.dt
        return None if hit is None else Collision(self.t, hit)

    def map_from_odom(self) -> Pose2D:
        """The localizer's published correction, with an injected jump while it lasts."""
        mo = self.localizer.map_from_odom
        jump = self.scenario.noise.localization.jump
        offset = None if jump is None else jump.offset(self.trial_time)
        return mo if offset is None else offset.compose(mo)

    def estimate(self) -> Pose2D:
        """The localized pose map_from_odom ∘ odom_from_base (what amcl + odometry give)."""
        return self.map_from_odom().compose(self.odometry.pose)


def true_border(scenario: Scenario, prior: OccupancyGrid) -> TaughtBorder:
    """The border the scenario's teacher teaches: its polygon with the true side, or its line as
    a wall or a split (ends extended to the walls by the teaching's own rules; a split keeps off
    the ``line_side`` of the line, seen from a free point 0.3..1.2 m to that side of its middle)."""
    if scenario.kind == "polygon":
        return Border.with_side(scenario.border, scenario.keep_off, source="ground truth")
    rules = scenario.teaching.lines
    line = np.asarray(scenario.border, dtype=np.float64)
    try:
        if scenario.kind == "wall":
            return make_wall(prior, line, rules.wall_width_m, rules.extend_m, source="ground truth")
        k = (len(line) - 1) // 2
        a, b = line[k], line[k + 1]
        d = (b - a) / float(np.hypot(*(b - a)))
        left = np.array([-d[1], d[0]])
        sign = 1.0 if scenario.line_side == "left" else -1.0
        # The first of these offsets whose point is on a free cell (not on a pillar, say).
        for offset in (0.5, 0.8, 0.3, 1.2):
            seed = (a + b) / 2 + sign * offset * left
            cx, cy = prior.cell_from_world(seed.reshape(1, 2))[0]
            if 0 <= cx < prior.width and 0 <= cy < prior.height and 0 <= prior.data[cy, cx] < 65:
                break
        return make_split(prior, line, seed, rules.extend_m, source="ground truth")
    except BorderError as exc:
        where = scenario.where("border")
        raise ConfigError(f"{where}: the true {scenario.kind} does not work on the map: {exc}") from None
