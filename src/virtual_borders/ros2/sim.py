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
from ..app.service import LogLevel
from ..app.simbridge import (
    CAMERA_FRAME,
    LOG_THROTTLE_S,
    SIM_NODE_NAME,
    STAMP_OFFSET_S,
    BridgeCore,
    SimBridgeOptions,
    summary,
)
from ..sim.stepper import CameraFrame, SteppedSimulation
from .messages import fill_camera_info2, fill_grid_msg2, fill_image_msg2, seconds, time_msg
from .node import init_rclpy, latched_qos
from .rclog import log_at

# In lock-step, a frame without an answer after this long (wall s) is sent again.
RESEND_S = 0.25
# amcl's usual covariance on a good fix (x, y in m², yaw in rad²): informative only.
_COVARIANCE = (0.0025, 0.0025, 0.0007)


class SimBridge2(BridgeCore):
    """The rclpy side of the simulated robot; ``run`` is the loop (in the calling thread, its
    rules in ``app.simbridge.BridgeCore``) while an executor thread serves the callbacks."""

    def __init__(self, node: Any, options: SimBridgeOptions, sim: SteppedSimulation) -> None:
        from geometry_msgs.msg import PoseWithCovarianceStamped, Twist
        from nav_msgs.msg import OccupancyGrid as GridMsg
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import CameraInfo, Image
        from std_msgs.msg import Header, String
        from std_srvs.srv import Trigger

        super().__init__(options, sim)
        self.node = node
        self._logger = node.get_logger()
        self._Odometry, self._Clock, self._Amcl = Odometry, Clock, PoseWithCovarianceStamped
        self._Image, self._CameraInfo, self._String = Image, CameraInfo, String
        self._encoding = Encoding(options.encoding)
        self._map_from_odom: Any = None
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
        self._cmd_sub = node.create_subscription(Twist, "cmd_vel", lambda m: self.on_cmd(*velocity_from_twist(m)), 10)
        self._done_sub = node.create_subscription(
            Header, options.frame_done_topic, lambda m: self.on_frame_done(seconds(m.stamp)), 10
        )
        self._restart_srv = node.create_service(Trigger, "~/restart", self._on_restart)

        stamp = self._stamp(sim.t)
        self._map_pub.publish(fill_grid_msg2(GridMsg(), sim.prior, options.map_frame, stamp))
        self._truth_pub.publish(fill_grid_msg2(GridMsg(), sim.ground_truth, options.map_frame, stamp))

    def _on_restart(self, _request: Any, response: Any) -> Any:
        response.success, response.message = True, self.request_restart()
        return response

    # ------------------------------------------------------------- BridgeCore's hooks

    def _stopped(self) -> bool:
        return self.stop.is_set()

    def _stamp(self, t: float) -> Any:
        return time_msg(t + STAMP_OFFSET_S)

    def _restarted(self) -> None:
        self._map_from_odom = None  # amcl_pose again at the new trial's first tick

    def _log(self, level: LogLevel, message: str, throttled: bool = False) -> None:
        log_at(self._logger, level, message, LOG_THROTTLE_S if throttled else None)

    def _send(self, frame: CameraFrame) -> None:
        stamp = self._stamp(frame.t)
        self._publish_frame(frame, stamp)
        opts = self.options
        if not opts.lockstep:
            return
        # The node reads the camera best effort: a frame it saw no answer to is sent again.
        deadline = time.monotonic() + opts.lockstep_timeout_s
        while not self.wait_handled(seconds(stamp), min(RESEND_S, max(0.0, deadline - time.monotonic()))):
            if time.monotonic() >= deadline or self.stop.is_set():
                self.warn_late_once(seconds(stamp))
                return
            self.resent += 1
            self._publish_frame(frame, stamp)

    def _wait_for_node(self) -> None:
        """Lock-step needs the teaching node: wait (bounded) until it publishes frame_done and
        subscribes to the camera before simulated time starts to run."""
        opts = self.options
        deadline = time.monotonic() + opts.wait_for_node_s
        while not self.stop.is_set() and (
            self.node.count_publishers(opts.frame_done_topic) == 0 or self._image_pub.get_subscription_count() == 0
        ):
            if time.monotonic() > deadline:
                self._logger.warning(f"no teaching node ({opts.frame_done_topic}, camera subscriber) after "
                                  f"{opts.wait_for_node_s:.0f} s; running anyway")
                return
            self._clock_pub.publish(self._Clock(clock=self._stamp(self.sim.t)))
            time.sleep(0.05)

    def _publish_tick(self, stamp: Any) -> None:
        self._clock_pub.publish(self._Clock(clock=stamp))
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
        correction = self.published_correction()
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
        image = self.frame_image(frame, bgr=self._encoding is not Encoding.MONO8)
        self._image_pub.publish(fill_image_msg2(self._Image(), image, self._encoding, CAMERA_FRAME, stamp))
        self._info_pub.publish(fill_camera_info2(self._CameraInfo(), self.sim.intrinsics, CAMERA_FRAME, stamp))
        text = self.teacher_text(frame)
        if text is not None:
            self._teacher_pub.publish(self._String(data=text))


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
        code = bridge.run()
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
    return code


def _spin(rclpy: Any, executor: Any, stop: threading.Event) -> None:
    while not stop.is_set() and rclpy.ok():
        executor.spin_once(timeout_sec=0.05)
