"""``vborders ros sim``: the simulator acting as the robot on ROS topics (node ``virtual_borders_sim``).

Publishes, on simulated time: ``/clock`` (every physics tick), tf ``map -> odom`` (the localizer's
correction) and ``odom -> base_link`` (odometry) every tick, ``odom`` (nav_msgs/Odometry),
``camera/image_raw`` (mono8 or bgr8) + ``camera/camera_info`` at the camera rate, a static tf
``base_link -> camera_optical_frame`` (the camera mount), the prior on ``map`` (latched) and the
ground-truth posterior on ``~ground_truth`` (latched), the teacher's phase on ``~teacher``.
Subscribes ``cmd_vel`` (geometry_msgs/Twist; commands older than the base's timeout stop it, as
the Kobuki's watchdog does). Service ``~restart`` (std_srvs/Trigger) begins a new trial.

The world itself is ``sim.stepper.SteppedSimulation``, the one ``vborders simulate`` drives with an
in-process session; ``advance`` is this loop's tick without ROS.

Why simulated time: the bridge owns the clock, so it can run faster than real time and still be
faithful. With ``--lockstep`` it waits after each camera frame until the teaching node reports it
handled (``/virtual_borders/frame_done``), so no frame is dropped however slow the machine; the node
then sees exactly the camera rate and control loop a robot gives it, at whatever speed the two
processes manage together. Without lock-step it paces itself at ``--speed`` times the wall clock.
"""

from __future__ import annotations

import importlib
import json
import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..sim.stepper import CameraFrame, Collision, SteppedSimulation
from ..sim.teacher import TeacherPhase
from .convert import (
    Encoding,
    fill_camera_info,
    fill_grid_msg,
    fill_image_msg,
    fill_pose,
    fill_transform,
    fill_transform_matrix,
    velocity_from_twist,
)
from .node import import_rospy

SIM_NODE_NAME = "virtual_borders_sim"
# ROS time 0 means "no time" (and tf's "latest"): simulated second s is published as s + this.
STAMP_OFFSET_S = 1.0
CAMERA_FRAME = "camera_optical_frame"


@dataclass(frozen=True)
class SimBridgeOptions:
    """How the bridge runs (see ``vborders ros sim --help``)."""

    scenario: Path
    lockstep: bool = False
    speed: float = 1.0
    encoding: str = "mono8"
    lockstep_timeout_s: float = 2.0
    seed: int | None = None
    frame_done_topic: str = "/virtual_borders/frame_done"
    wait_for_node_s: float = 60.0
    # (start, duration) in seconds of trial time during which no frame is published (a camera
    # that stalls): the teaching node must stop the robot and carry on afterwards.
    camera_dropout: tuple[float, float] | None = None
    map_frame: str = "map"
    odom_frame: str = "odom"
    base_frame: str = "base_link"


# What the loop reads before each tick: the latest cmd_vel (v m/s, omega rad/s) and the simulated
# time it arrived (s).
CommandSource = Callable[[], tuple[float, float, float]]


def advance(
    sim: SteppedSimulation,
    send: Callable[[CameraFrame], None],
    command: CommandSource,
    dropped: bool = False,
) -> Collision | None:
    """One tick of the bridge's loop, without ROS: the camera frame due now goes to ``send``
    (unless the camera is stalled, ``dropped``: the frame is still taken, so the world moves on as
    it would, but never sent), then the base steps under ``command()``, which stops it once older
    than the base's command timeout. In lock-step ``send`` returns after the teaching node
    answered, so its command drives this very tick, as in ``sim.runner.run_scenario``."""
    if sim.camera_due():
        frame = sim.frame()
        if not dropped:
            send(frame)
    v, omega, cmd_t = command()
    return sim.tick(v, omega, sim.fresh(cmd_t))


def as_bgr(image: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """A grey frame (H, W) as BGR (H, W, 3)."""
    return np.ascontiguousarray(np.repeat(image[:, :, None], 3, axis=2))


def pace_sleep_s(sim_elapsed: float, wall_elapsed: float, speed: float) -> float:
    """How long to sleep (wall s) so that simulated time runs at ``speed`` x the wall clock."""
    if not (math.isfinite(speed) and speed > 0):
        return 0.0
    return max(0.0, sim_elapsed / speed - wall_elapsed)


def summary(sim: SteppedSimulation) -> dict[str, Any]:
    """A short description for the bridge's log."""
    sc = sim.scenario
    mc = sim.marker_config
    return {
        "scenario": sc.name,
        "map": "lab" if sc.map_path is None else str(sc.map_path),
        "border_m": round(sc.border_length_m, 2),
        "keep_off": sc.keep_off.value,
        "camera_hz": sc.camera.rate_hz,
        "physics_hz": sc.robot.physics_hz,
        "markers": {
            "dictionary": mc.dictionary,
            "ids": list(mc.ids),
            "marker_length_m": mc.marker_length_m,
            "cube_size_m": mc.cube_size_m,
        },
    }


class SimBridge:
    """The rospy side of the simulated robot."""

    def __init__(self, options: SimBridgeOptions, sim: SteppedSimulation) -> None:
        import rospy
        import tf2_ros
        from geometry_msgs.msg import TransformStamped, Twist
        from nav_msgs.msg import OccupancyGrid as GridMsg
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import CameraInfo, Image
        from std_msgs.msg import Header, String
        from std_srvs.srv import Trigger, TriggerResponse

        # rosgraph_msgs has no entry in mypy's list of untyped ROS modules: import it by name.
        Clock = importlib.import_module("rosgraph_msgs.msg").Clock
        self._rospy = rospy
        self._TransformStamped, self._Odometry, self._Clock = TransformStamped, Odometry, Clock
        self._Image, self._CameraInfo, self._String = Image, CameraInfo, String
        self._TriggerResponse = TriggerResponse
        self.options = options
        self.sim = sim
        self._encoding = Encoding(options.encoding)
        self._lock = threading.Lock()
        self._cmd = (0.0, 0.0)
        self._cmd_t = -1e9
        self._done = threading.Condition()
        self._done_stamp = -1.0
        self._restart = False
        self._phase: TeacherPhase | None = None
        self._warned_late = False

        self._clock_pub = rospy.Publisher("/clock", Clock, queue_size=10)
        self._tf = tf2_ros.TransformBroadcaster()
        self._static_tf = tf2_ros.StaticTransformBroadcaster()
        self._odom_pub = rospy.Publisher("odom", Odometry, queue_size=10)
        self._image_pub = rospy.Publisher("camera/image_raw", Image, queue_size=2)
        self._info_pub = rospy.Publisher("camera/camera_info", CameraInfo, queue_size=2)
        self._map_pub = rospy.Publisher("map", GridMsg, queue_size=1, latch=True)
        self._truth_pub = rospy.Publisher("~ground_truth", GridMsg, queue_size=1, latch=True)
        self._teacher_pub = rospy.Publisher("~teacher", String, queue_size=10, latch=True)
        # Small messages that gate the loop: no Nagle delay (tens of ms per frame otherwise).
        self._cmd_sub = rospy.Subscriber("cmd_vel", Twist, self._on_cmd, queue_size=10, tcp_nodelay=True)
        self._done_sub = rospy.Subscriber(
            options.frame_done_topic, Header, self._on_frame_done, queue_size=10, tcp_nodelay=True
        )
        self._restart_srv = rospy.Service("~restart", Trigger, self._on_restart)

        stamp = self._stamp(sim.t)
        self._map_pub.publish(fill_grid_msg(GridMsg(), sim.prior, options.map_frame, stamp))
        self._truth_pub.publish(fill_grid_msg(GridMsg(), sim.ground_truth, options.map_frame, stamp))
        cam = TransformStamped()
        cam.header.stamp = stamp
        cam.header.frame_id = options.base_frame
        cam.child_frame_id = CAMERA_FRAME
        fill_transform_matrix(cam.transform, sim.mount.base_from_camera())
        self._static_tf.sendTransform(cam)

    # ------------------------------------------------------------- callbacks

    def _on_cmd(self, msg: Any) -> None:
        with self._lock:
            self._cmd = velocity_from_twist(msg)
            self._cmd_t = self.sim.t

    def _on_frame_done(self, msg: Any) -> None:
        with self._done:
            self._done_stamp = max(self._done_stamp, msg.stamp.to_sec())
            self._done.notify_all()

    def _on_restart(self, _req: Any) -> Any:
        with self._lock:
            self._restart = True
        self._rospy.loginfo("restart requested: a new trial begins at the next tick")
        return self._TriggerResponse(success=True, message="a new trial begins at the next tick")

    # ------------------------------------------------------------- the loop

    def _stamp(self, t: float) -> Any:
        return self._rospy.Time.from_sec(t + STAMP_OFFSET_S)

    def run(self) -> None:
        rospy = self._rospy
        opts = self.options
        if opts.lockstep:
            self._wait_for_node()
        wall0 = time.monotonic()
        sim0 = self.sim.t
        while not rospy.is_shutdown():
            with self._lock:
                if self._restart:
                    self._restart = False
                    self.sim.restart()
                    rospy.loginfo("trial %d started at t = %.2f s", self.sim.trial, self.sim.t)
            sim = self.sim
            stamp = self._stamp(sim.t)
            self._clock_pub.publish(self._Clock(clock=stamp))
            self._publish_tf(stamp)
            dropped = self._dropped(sim.trial_time)
            if dropped and opts.lockstep:
                # Nothing to wait for: run at the wall clock's pace, as the stall would on a robot,
                # so the other nodes' timers see the time pass.
                time.sleep(sim.dt)
            collision = advance(sim, self._send, self._command, dropped)
            if collision is not None:
                rospy.logerr_throttle(5.0, f"{collision.message}: the base stopped")
            if not opts.lockstep:
                pause = pace_sleep_s(sim.t - sim0, time.monotonic() - wall0, opts.speed)
                if pause > 0:
                    time.sleep(pause)

    def _send(self, frame: CameraFrame) -> None:
        """Publish a frame; in lock-step, return once the teaching node reported it handled."""
        stamp = self._stamp(frame.t)
        self._publish_frame(frame, stamp)
        opts = self.options
        if opts.lockstep and not self._wait_handled(stamp.to_sec()) and not self._warned_late:
            self._warned_late = True
            self._rospy.logwarn(
                "the teaching node did not report frame %.3f within %.1f s (wall); going on",
                stamp.to_sec(),
                opts.lockstep_timeout_s,
            )

    def _command(self) -> tuple[float, float, float]:
        with self._lock:
            return self._cmd[0], self._cmd[1], self._cmd_t

    def _dropped(self, trial_time: float) -> bool:
        d = self.options.camera_dropout
        if d is None:
            return False
        if d[0] <= trial_time < d[0] + d[1]:
            self._rospy.logwarn_throttle(5.0, f"camera dropout from {d[0]:g} s for {d[1]:g} s (trial time)")
            return True
        return False

    def _wait_for_node(self) -> None:
        """Lock-step needs the teaching node: wait (bounded) until it publishes frame_done and
        subscribes to the camera, i.e. until it is up, before simulated time starts to run."""
        rospy = self._rospy
        deadline = time.monotonic() + self.options.wait_for_node_s
        while not rospy.is_shutdown() and (
            self._done_sub.get_num_connections() == 0 or self._image_pub.get_num_connections() == 0
        ):
            if time.monotonic() > deadline:
                rospy.logwarn(
                    "no teaching node (%s, camera subscriber) after %.0f s; running anyway",
                    self.options.frame_done_topic,
                    self.options.wait_for_node_s,
                )
                return
            # Keep the clock visible while waiting (the latched map is already out).
            self._clock_pub.publish(self._Clock(clock=self._stamp(self.sim.t)))
            time.sleep(0.05)

    def _wait_handled(self, stamp_s: float) -> bool:
        deadline = time.monotonic() + self.options.lockstep_timeout_s
        with self._done:
            while self._done_stamp < stamp_s - 1e-6:
                left = deadline - time.monotonic()
                if left <= 0 or self._rospy.is_shutdown():
                    return False
                self._done.wait(timeout=min(left, 0.1))
        return True

    def _publish_tf(self, stamp: Any) -> None:
        sim = self.sim
        opts = self.options
        transforms = []
        for parent, child, pose in (
            (opts.map_frame, opts.odom_frame, sim.localizer.map_from_odom),
            (opts.odom_frame, opts.base_frame, sim.odometry.pose),
        ):
            tf = self._TransformStamped()
            tf.header.stamp = stamp
            tf.header.frame_id = parent
            tf.child_frame_id = child
            fill_transform(tf.transform, pose)
            transforms.append(tf)
        self._tf.sendTransform(transforms)
        odom = self._Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = opts.odom_frame
        odom.child_frame_id = opts.base_frame
        fill_pose(odom.pose.pose, sim.odometry.pose)
        odom.twist.twist.linear.x = sim.robot.v
        odom.twist.twist.angular.z = sim.robot.omega
        self._odom_pub.publish(odom)

    def _publish_frame(self, frame: CameraFrame, stamp: Any) -> None:
        image = frame.rendered_image if self._encoding is Encoding.MONO8 else as_bgr(frame.rendered_image)
        self._image_pub.publish(fill_image_msg(self._Image(), image, self._encoding, CAMERA_FRAME, stamp))
        self._info_pub.publish(fill_camera_info(self._CameraInfo(), self.sim.intrinsics, CAMERA_FRAME, stamp))
        if frame.phase is not self._phase:
            self._phase = frame.phase
            self._teacher_pub.publish(self._String(data=f"{frame.phase.value} {frame.colour.value}"))


def run_sim_bridge(options: SimBridgeOptions, ros_args: Sequence[str]) -> int:
    """Load the scenario, start the node and simulate until shutdown."""
    from ..sim.scenario import load_scenario

    scenario = load_scenario(options.scenario)
    sim = SteppedSimulation(scenario, seed=options.seed, render=True)
    rospy = import_rospy()
    rospy.init_node(SIM_NODE_NAME, argv=["vborders", *ros_args], disable_rostime=True)
    if rospy.get_param("/use_sim_time", False) is not True:
        # The clock is ours: every node must follow it. Nodes started before this keep wall time.
        rospy.set_param("/use_sim_time", True)
        rospy.logwarn("set /use_sim_time true; start the other nodes after this one, or set it first")
    bridge = SimBridge(options, sim)
    rospy.loginfo("simulating %s", json.dumps(summary(sim)))
    bridge.run()
    return 0
