"""``vborders ros2 sim``: the simulator acting as the robot on ROS 2 topics (node ``virtual_borders_sim``).

Publishes, on simulated time: ``/clock`` (every physics tick), ``odom`` (nav_msgs/Odometry, every
tick), ``amcl_pose`` (geometry_msgs/PoseWithCovarianceStamped, reliable + transient local, at each
localizer update, as Nav2's amcl does), ``camera/image_raw`` (mono8 or bgr8) and
``camera/camera_info`` at the camera rate, the prior on ``map`` and the ground-truth posterior on
``~/ground_truth`` (both reliable + transient local), the teacher's phase on ``~/teacher``.
``--localization-jump`` shifts the published ``amcl_pose`` (a localizer gone wrong).
Subscribes ``cmd_vel`` (geometry_msgs/Twist; commands older than the base's timeout stop it, as
a Kobuki's watchdog does). Service ``~/restart`` (std_srvs/Trigger) begins a new trial.

The world is ``sim.stepper.SteppedSimulation`` and the loop ``app.simbridge.advance``, as in the ROS 1
bridge. With ``--lockstep`` each camera frame waits until the teaching node reports it handled
(``/virtual_borders/frame_done``); the node reads the camera best effort (as from any driver), so
a frame it saw no answer to within a short while is sent again, same stamp (the node answers a
repeated frame without handling it twice).
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Sequence
from typing import Any

from ..app.rosmsg import Encoding, fill_pose, velocity_from_twist
from ..app.simbridge import (
    CAMERA_FRAME,
    SIM_NODE_NAME,
    STAMP_OFFSET_S,
    SimBridgeOptions,
    advance,
    as_bgr,
    jump_active,
    pace_sleep_s,
    summary,
)
from ..core.geometry import Pose2D
from ..sim.stepper import CameraFrame, SteppedSimulation
from ..sim.teacher import TeacherPhase
from .messages import fill_camera_info2, fill_grid_msg2, fill_image_msg2, seconds, time_msg
from .node import init_rclpy, latched_qos

# In lock-step, a frame without an answer after this long (wall s) is sent again.
RESEND_S = 0.25
# amcl's usual covariance on a good fix (x, y in m², yaw in rad²): informative only.
_COVARIANCE = (0.0025, 0.0025, 0.0007)


class SimBridge2:
    """The rclpy side of the simulated robot; ``run`` is the loop (in the calling thread) while
    an executor thread serves the callbacks."""

    def __init__(self, node: Any, options: SimBridgeOptions, sim: SteppedSimulation) -> None:
        from geometry_msgs.msg import PoseWithCovarianceStamped, Twist
        from nav_msgs.msg import OccupancyGrid as GridMsg
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import CameraInfo, Image
        from std_msgs.msg import Header, String
        from std_srvs.srv import Trigger

        self.node = node
        self._log = node.get_logger()
        self._Odometry, self._Clock, self._Amcl = Odometry, Clock, PoseWithCovarianceStamped
        self._Image, self._CameraInfo, self._String = Image, CameraInfo, String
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
        self._map_from_odom: Any = None
        self._warned_late = False
        self.stop = threading.Event()
        self.resent = 0  # frames sent again in lock-step (best effort lost them, or the node was slow)

        self._clock_pub = node.create_publisher(Clock, "/clock", 10)
        self._odom_pub = node.create_publisher(Odometry, "odom", 10)
        self._amcl_pub = node.create_publisher(PoseWithCovarianceStamped, "amcl_pose", latched_qos())
        self._image_pub = node.create_publisher(Image, "camera/image_raw", 2)
        self._info_pub = node.create_publisher(CameraInfo, "camera/camera_info", 2)
        self._map_pub = node.create_publisher(GridMsg, "map", latched_qos())
        self._truth_pub = node.create_publisher(GridMsg, "~/ground_truth", latched_qos())
        self._teacher_pub = node.create_publisher(String, "~/teacher", latched_qos())
        self._cmd_sub = node.create_subscription(Twist, "cmd_vel", self._on_cmd, 10)
        self._done_sub = node.create_subscription(Header, options.frame_done_topic, self._on_frame_done, 10)
        self._restart_srv = node.create_service(Trigger, "~/restart", self._on_restart)

        stamp = self._stamp(sim.t)
        self._map_pub.publish(fill_grid_msg2(GridMsg(), sim.prior, options.map_frame, stamp))
        self._truth_pub.publish(fill_grid_msg2(GridMsg(), sim.ground_truth, options.map_frame, stamp))

    # ------------------------------------------------------------- callbacks

    def _on_cmd(self, msg: Any) -> None:
        with self._lock:
            self._cmd = velocity_from_twist(msg)
            self._cmd_t = self.sim.t

    def _on_frame_done(self, msg: Any) -> None:
        with self._done:
            self._done_stamp = max(self._done_stamp, seconds(msg.stamp))
            self._done.notify_all()

    def _on_restart(self, _request: Any, response: Any) -> Any:
        with self._lock:
            self._restart = True
        self._log.info("restart requested: a new trial begins at the next tick")
        response.success, response.message = True, "a new trial begins at the next tick"
        return response

    # ------------------------------------------------------------- the loop

    def _stamp(self, t: float) -> Any:
        return time_msg(t + STAMP_OFFSET_S)

    def run(self) -> None:
        opts = self.options
        if opts.lockstep:
            self._wait_for_node()
        wall0 = time.monotonic()
        sim0 = self.sim.t
        while not self.stop.is_set():
            with self._lock:
                if self._restart:
                    self._restart = False
                    self.sim.restart()
                    self._map_from_odom = None
                    self._log.info(f"trial {self.sim.trial} started at t = {self.sim.t:.2f} s")
            sim = self.sim
            stamp = self._stamp(sim.t)
            self._clock_pub.publish(self._Clock(clock=stamp))
            self._publish_pose(stamp)
            dropped = self._dropped(sim.trial_time)
            if dropped and opts.lockstep:
                time.sleep(sim.dt)  # a stalled camera: let the other nodes' timers see time pass
            collision = advance(sim, self._send, self._command, dropped)
            if collision is not None:
                self._log.error(f"{collision.message}: the base stopped", throttle_duration_sec=5.0)
            if not opts.lockstep:
                pause = pace_sleep_s(sim.t - sim0, time.monotonic() - wall0, opts.speed)
                if pause > 0:
                    time.sleep(pause)

    def _send(self, frame: CameraFrame) -> None:
        """Publish a frame; in lock-step, return once the teaching node reported it handled."""
        stamp = self._stamp(frame.t)
        self._publish_frame(frame, stamp)
        opts = self.options
        if not opts.lockstep:
            return
        deadline = time.monotonic() + opts.lockstep_timeout_s
        while not self._wait_handled(seconds(stamp), min(RESEND_S, max(0.0, deadline - time.monotonic()))):
            if time.monotonic() >= deadline or self.stop.is_set():
                if not self._warned_late:
                    self._warned_late = True
                    self._log.warning(f"the teaching node did not report frame {seconds(stamp):.3f} within "
                                      f"{opts.lockstep_timeout_s:.1f} s (wall); going on")
                return
            self.resent += 1
            self._publish_frame(frame, stamp)

    def _command(self) -> tuple[float, float, float]:
        with self._lock:
            return self._cmd[0], self._cmd[1], self._cmd_t

    def _dropped(self, trial_time: float) -> bool:
        d = self.options.camera_dropout
        return d is not None and d[0] <= trial_time < d[0] + d[1]

    def _wait_for_node(self) -> None:
        """Lock-step needs the teaching node: wait (bounded) until it publishes frame_done and
        subscribes to the camera before simulated time starts to run."""
        opts = self.options
        deadline = time.monotonic() + opts.wait_for_node_s
        while not self.stop.is_set() and (
            self.node.count_publishers(opts.frame_done_topic) == 0 or self._image_pub.get_subscription_count() == 0
        ):
            if time.monotonic() > deadline:
                self._log.warning(f"no teaching node ({opts.frame_done_topic}, camera subscriber) after "
                                  f"{opts.wait_for_node_s:.0f} s; running anyway")
                return
            self._clock_pub.publish(self._Clock(clock=self._stamp(self.sim.t)))
            time.sleep(0.05)

    def _wait_handled(self, stamp_s: float, timeout_s: float) -> bool:
        end = time.monotonic() + timeout_s
        with self._done:
            while self._done_stamp < stamp_s - 1e-6:
                left = end - time.monotonic()
                if left <= 0 or self.stop.is_set():
                    return False
                self._done.wait(timeout=min(left, 0.05))
        return True

    def _publish_pose(self, stamp: Any) -> None:
        sim = self.sim
        opts = self.options
        odom = self._Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = opts.odom_frame
        odom.child_frame_id = opts.base_frame
        fill_pose(odom.pose.pose, sim.odometry.pose)
        odom.twist.twist.linear.x = float(sim.robot.v)
        odom.twist.twist.angular.z = float(sim.robot.omega)
        self._odom_pub.publish(odom)
        correction = sim.localizer.map_from_odom
        jump = opts.localization_jump
        if jump is not None and jump_active(jump, sim.trial_time):
            # A localizer gone wrong: the published pose jumps, the simulated robot does not.
            correction = Pose2D(correction.x + jump[1], correction.y, correction.theta)
        if correction != self._map_from_odom:
            # A localizer update (or the first tick): amcl publishes map -> base_link now.
            self._map_from_odom = correction
            amcl = self._Amcl()
            amcl.header.stamp = stamp
            amcl.header.frame_id = opts.map_frame
            fill_pose(amcl.pose.pose, correction.compose(sim.odometry.pose))
            cov = [0.0] * 36
            cov[0], cov[7], cov[35] = _COVARIANCE
            amcl.pose.covariance = cov
            self._amcl_pub.publish(amcl)

    def _publish_frame(self, frame: CameraFrame, stamp: Any) -> None:
        image = frame.rendered_image if self._encoding is Encoding.MONO8 else as_bgr(frame.rendered_image)
        self._image_pub.publish(fill_image_msg2(self._Image(), image, self._encoding, CAMERA_FRAME, stamp))
        self._info_pub.publish(fill_camera_info2(self._CameraInfo(), self.sim.intrinsics, CAMERA_FRAME, stamp))
        if frame.phase is not self._phase:
            self._phase = frame.phase
            self._teacher_pub.publish(self._String(data=f"{frame.phase.value} {frame.colour.value}"))


def run_sim_bridge(options: SimBridgeOptions, ros_args: Sequence[str]) -> int:
    """Load the scenario, start the node and simulate until SIGINT/SIGTERM."""
    import signal

    from ..sim.scenario import load_scenario

    scenario = load_scenario(options.scenario)
    sim = SteppedSimulation(scenario, seed=options.seed, render=True)
    rclpy = init_rclpy(ros_args)
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    node = Node(SIM_NODE_NAME)
    bridge = SimBridge2(node, options, sim)
    previous = {s: signal.signal(s, lambda *_: bridge.stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=_spin, args=(rclpy, executor, bridge.stop), daemon=True)
    spinner.start()
    node.get_logger().info("simulating " + json.dumps(summary(sim)))
    wall0, sim0 = time.monotonic(), sim.t
    try:
        bridge.run()
    finally:
        bridge.stop.set()
        wall = time.monotonic() - wall0
        node.get_logger().info(f"simulated {sim.t - sim0:.1f} s in {wall:.1f} s of wall time "
                               f"({(sim.t - sim0) / max(wall, 1e-9):.1f}x real time); {bridge.resent} frames resent")
        spinner.join(timeout=2.0)
        for s, handler in previous.items():
            signal.signal(s, handler)
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown()
    return 0


def _spin(rclpy: Any, executor: Any, stop: threading.Event) -> None:
    while not stop.is_set() and rclpy.ok():
        executor.spin_once(timeout_sec=0.05)
