"""The simulator advanced one physics tick at a time, for the ROS bridge (no rospy here).

It wires the simulator's parts exactly as ``sim.runner.run_scenario`` does (same seeds, same
order within a tick: camera frame first, then the localizer, then the base under the last fresh
command, then odometry and the collision check), but leaves the teaching session out: on ROS
the session runs in another process and answers with cmd_vel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.border import Border
from ..core.camera import CameraIntrinsics, CameraMount
from ..core.fusion import apply_border
from ..core.geometry import FloatArray, Pose2D
from ..core.grid import OccupancyGrid
from ..errors import ConfigError
from ..sim.scenario import Scenario, marker_config

# Tolerance when comparing tick times with the camera and localizer schedules (s).
_EPS = 1e-9


@dataclass(frozen=True, eq=False)
class CameraFrame:
    """One rendered frame and the robot's state when it was taken. ``t`` simulated seconds;
    ``image`` uint8 (H, W); poses: ``true_pose`` (map), ``odom_pose`` (odom_from_base),
    ``map_from_odom`` (the localizer's correction); ``v``, ``omega`` the base's true velocity."""

    t: float
    image: NDArray[np.uint8]
    true_pose: Pose2D
    odom_pose: Pose2D
    map_from_odom: Pose2D
    v: float
    omega: float
    teacher_phase: str
    colour: str


class SteppedSimulation:
    """World, base, odometry, localizer, camera and teacher of one scenario.

    ``tick(v, omega, fresh)`` advances one physics step (``dt`` s); before it, ``camera_due``
    says whether a frame is to be taken at the current time (``frame()`` renders it).
    ``restart()`` begins a new trial from the start pose with a fresh teacher while time runs on.
    """

    def __init__(self, scenario: Scenario, seed: int | None = None) -> None:
        from ..interfaces.cube import cube_face_markers
        from ..sim.camera import build_floor_texture, cube_model_from_layout
        from ..sim.runner import load_world
        from ..sim.world import CollisionChecker

        self.scenario = scenario
        self.seed = scenario.seed if seed is None else int(seed)
        self.world = load_world(scenario)
        self.prior: OccupancyGrid = self.world.prior
        _check_fits(scenario, self.prior)
        rc = scenario.robot
        self.dt = 1.0 / rc.physics_hz
        self.checker = CollisionChecker(self.prior, rc.radius_m)
        if self.checker.collides(scenario.start_pose.x, scenario.start_pose.y):
            raise ConfigError(
                f"{scenario.where('start_pose')}: expected a free start, got the robot (radius "
                f"{rc.radius_m} m) overlapping an obstacle"
            )
        self.marker_config = marker_config(scenario)
        self._cube = cube_model_from_layout(cube_face_markers(self.marker_config))
        cam = scenario.camera
        self.camera_period = 1.0 / cam.rate_hz
        self._loc_period = 1.0 / scenario.noise.localization.rate_hz
        # The texture is part of the world: the same for every trial of this bridge.
        seeds = np.random.SeedSequence(self.seed).spawn(6)
        rng_tex = np.random.default_rng(seeds[4])
        focus = np.vstack([scenario.border, scenario.start_pose.xy.reshape(1, 2)])
        self._floor = build_floor_texture(self.prior, self.world.carpet, focus, cam, rng_tex)
        true_border = Border.with_side(scenario.border, scenario.keep_off, source="ground truth")
        self.ground_truth: OccupancyGrid = apply_border(self.prior, true_border)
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

    def _start_trial(self, seeds: list[np.random.SeedSequence]) -> None:
        from ..sim.camera import CameraRenderer
        from ..sim.noise import Localizer, Odometry
        from ..sim.robot import DiffDriveRobot
        from ..sim.teacher import Colour, Teacher, ViewCone

        sc = self.scenario
        rng_odom, rng_loc, rng_teacher, rng_cam = (np.random.default_rng(s) for s in seeds[:4])
        self.robot = DiffDriveRobot(sc.start_pose, sc.robot)
        self.odometry = Odometry(sc.noise.odometry, rng_odom, self.dt)
        self.localizer = Localizer(sc.noise.localization, rng_loc, self.robot.pose, self.odometry.pose)
        self.renderer = CameraRenderer(sc.camera, self._floor, self._cube, rng_cam)
        mcfg = self.marker_config
        ids = {Colour.GREEN: mcfg.green_id, Colour.BLUE: mcfg.blue_id, Colour.RED: mcfg.red_id}
        view = ViewCone.from_camera(sc.camera, self._cube.size_m, sc.teacher.view_margin_deg, sc.teacher.max_range_m)
        prior = self.prior

        def free_at(p: FloatArray) -> bool:
            return bool(prior.values_at(p.reshape(1, 2), outside=100)[0] == 0)

        self.teacher = Teacher(
            sc.teacher, sc.border, sc.keep_off, self._cube, ids, view, rng_teacher,
            robot_stop_m=sc.teaching.controller.stop_distance_m,
            cancel_at_s=sc.cancel_at_s, free_at=free_at,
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
        return self.t >= self._next_cam - _EPS

    def frame(self) -> CameraFrame:
        """Render the frame due now (the teacher reacts to the true pose first)."""
        self._next_cam += self.camera_period
        tt = self.trial_time
        shown = self.teacher.update(tt, self.robot.pose)
        image = self.renderer.render(tt, self.robot.pose, shown.cube)
        return CameraFrame(
            t=self.t,
            image=image,
            true_pose=self.robot.pose,
            odom_pose=self.odometry.pose,
            map_from_odom=self.localizer.map_from_odom,
            v=self.robot.v,
            omega=self.robot.omega,
            teacher_phase=shown.phase.value,
            colour=shown.colour.value,
        )

    def tick(self, v_cmd: float, omega_cmd: float, fresh: bool) -> str:
        """One physics step under the command (m/s, rad/s; zero when not ``fresh``). Returns ""
        or, when the base hit an obstacle, what happened (the base is then stopped where it was,
        as by a bumper)."""
        if self.t >= self._next_loc - _EPS:
            self._next_loc += self._loc_period
            self.localizer.update(self.robot.pose, self.odometry.pose)
        before = self.robot.pose
        self.robot.step(v_cmd if fresh else 0.0, omega_cmd if fresh else 0.0, self.dt)
        collided = ""
        if self.checker.collides(self.robot.pose.x, self.robot.pose.y):
            p = self.robot.pose
            collided = f"collision at ({p.x:.2f}, {p.y:.2f}) m, t = {self.t:.2f} s: the base stopped"
            self.robot.pose = before
            self.robot.stop()
        self.odometry.update(before, self.robot.pose)
        self._k += 1
        self.t = self._k * self.dt
        return collided

    @property
    def command_timeout_s(self) -> float:
        return float(self.scenario.robot.command_timeout_s)

    def estimate(self) -> Pose2D:
        """The localized pose map_from_odom ∘ odom_from_base (what amcl + odometry give)."""
        return self.localizer.estimate(self.odometry.pose)


def as_bgr(image: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """A grey frame (H, W) as BGR (H, W, 3)."""
    return np.ascontiguousarray(np.repeat(image[:, :, None], 3, axis=2))


def _check_fits(scenario: Scenario, grid: OccupancyGrid) -> None:
    pts = np.vstack([scenario.border, scenario.start_pose.xy.reshape(1, 2)])
    ok = grid.in_bounds(grid.cell_from_world(pts))
    if not ok[:-1].all():
        bad = scenario.border[~ok[:-1]][0]
        where = scenario.where("border")
        raise ConfigError(f"{where}: expected points on the map, got ({bad[0]}, {bad[1]}) outside it")
    if not ok[-1]:
        raise ConfigError(f"{scenario.where('start_pose')}: expected a pose on the map, got one outside it")


def pace_sleep_s(sim_elapsed: float, wall_elapsed: float, speed: float) -> float:
    """How long to sleep (wall s) so that simulated time runs at ``speed`` x the wall clock."""
    if not (math.isfinite(speed) and speed > 0):
        return 0.0
    return max(0.0, sim_elapsed / speed - wall_elapsed)


def summary(sim: SteppedSimulation) -> dict[str, Any]:
    """A short description for the bridge's log."""
    sc = sim.scenario
    return {
        "scenario": sc.name,
        "map": "lab" if sc.map_path is None else str(sc.map_path),
        "border_m": round(sc.border_length_m, 2),
        "keep_off": sc.keep_off.value,
        "camera_hz": sc.camera.rate_hz,
        "physics_hz": sc.robot.physics_hz,
        "markers": {
            "dictionary": sim.marker_config.dictionary,
            "ids": list(sim.marker_config.ids),
            "marker_length_m": sim.marker_config.marker_length_m,
            "cube_size_m": sim.marker_config.cube_size_m,
        },
    }
