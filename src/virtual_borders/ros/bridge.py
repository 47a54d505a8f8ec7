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
handled (``virtual_borders/frame_done``, relative: in the bridge's namespace, so a namespaced pair
of nodes finds each other; remap it otherwise), so no frame is dropped however slow the machine; the node
then sees exactly the camera rate and control loop a robot gives it, at whatever speed the two
processes manage together. Without lock-step it paces itself at ``--speed`` times the wall clock.

A trial that reaches the scenario's ``time_limit_s`` (trial time) ends the bridge with exit code 1,
as it fails the trial in ``vborders simulate``.
"""

from __future__ import annotations

import importlib
import json
import time
from collections.abc import Sequence
from typing import Any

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
from .node import ROSPY_LOG, import_rospy


class SimBridge(BridgeCore):
    """The rospy side of the simulated robot (the loop and its rules: ``app.simbridge.BridgeCore``)."""

    def __init__(self, options: SimBridgeOptions, sim: SteppedSimulation) -> None:
        import rospy
        import tf2_ros
        from geometry_msgs.msg import TransformStamped, Twist
        from nav_msgs.msg import OccupancyGrid as GridMsg
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import CameraInfo, Image
        from std_msgs.msg import Header, String
        from std_srvs.srv import Trigger, TriggerResponse

        super().__init__(options, sim)
        # rosgraph_msgs has no entry in mypy's list of untyped ROS modules: import it by name.
        Clock = importlib.import_module("rosgraph_msgs.msg").Clock
        self._rospy = rospy
        self._TransformStamped, self._Odometry, self._Clock = TransformStamped, Odometry, Clock
        self._Image, self._CameraInfo, self._String = Image, CameraInfo, String
        self._encoding = Encoding(options.encoding)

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
        self._cmd_sub = rospy.Subscriber(
            "cmd_vel", Twist, lambda msg: self.on_cmd(*velocity_from_twist(msg)), queue_size=10, tcp_nodelay=True
        )
        self._done_sub = rospy.Subscriber(
            options.frame_done_topic, Header, lambda msg: self.on_frame_done(msg.stamp.to_sec()),
            queue_size=10, tcp_nodelay=True,
        )
        self._restart_srv = rospy.Service(
            "~restart", Trigger, lambda _req: TriggerResponse(success=True, message=self.request_restart())
        )

        stamp = self._stamp(sim.t)
        self._map_pub.publish(fill_grid_msg(GridMsg(), sim.prior, options.map_frame, stamp))
        self._truth_pub.publish(fill_grid_msg(GridMsg(), sim.ground_truth, options.map_frame, stamp))
        cam = TransformStamped()
        cam.header.stamp = stamp
        cam.header.frame_id = options.base_frame
        cam.child_frame_id = CAMERA_FRAME
        fill_transform_matrix(cam.transform, sim.mount.base_from_camera())
        self._static_tf.sendTransform(cam)

    # ------------------------------------------------------------- BridgeCore's hooks

    def _stopped(self) -> bool:
        return bool(self._rospy.is_shutdown())

    def _stamp(self, t: float) -> Any:
        return self._rospy.Time.from_sec(t + STAMP_OFFSET_S)

    def _log(self, level: LogLevel, message: str, throttled: bool = False) -> None:
        name = ROSPY_LOG[level]
        if throttled:
            getattr(self._rospy, name + "_throttle")(LOG_THROTTLE_S, message)
        else:
            getattr(self._rospy, name)(message)

    def _send(self, frame: CameraFrame) -> None:
        stamp = self._stamp(frame.t)
        self._publish_frame(frame, stamp)
        opts = self.options
        # TCPROS delivers every frame: wait once, without sending again.
        if opts.lockstep and not self.wait_handled(stamp.to_sec(), opts.lockstep_timeout_s):
            self.warn_late_once(stamp.to_sec())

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

    def _publish_tick(self, stamp: Any) -> None:
        self._clock_pub.publish(self._Clock(clock=stamp))
        sim = self.sim
        opts = self.options
        transforms = []
        for parent, child, pose in (
            (opts.map_frame, opts.odom_frame, self.published_correction()),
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
        image = self.frame_image(frame, bgr=self._encoding is not Encoding.MONO8)
        self._image_pub.publish(fill_image_msg(self._Image(), image, self._encoding, CAMERA_FRAME, stamp))
        self._info_pub.publish(fill_camera_info(self._CameraInfo(), self.sim.intrinsics, CAMERA_FRAME, stamp))
        text = self.teacher_text(frame)
        if text is not None:
            self._teacher_pub.publish(self._String(data=text))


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
    return bridge.run()
