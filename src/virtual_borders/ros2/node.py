"""``vborders ros2 teach``: the rclpy node ``virtual_borders``, an adapter on the teaching service.

Topics (relative names, remappable with ``--ros-args -r``):

* subscribes ``camera/image_raw`` (sensor_msgs/Image: mono8, bgr8, rgb8) and
  ``camera/camera_info`` (the first valid one gives the intrinsics), both best effort (matches
  any camera driver); ``map`` (nav_msgs/OccupancyGrid, the prior, reliable + transient local as
  Nav2's map_server publishes it; not when ``prior_map_yaml`` is set); ``amcl_pose`` and
  ``odom`` (the pose, see ``ros2.pose``); ``~/remove`` (std_msgs/String: a border id to remove);
* publishes ``cmd_vel`` (geometry_msgs/Twist, or TwistStamped with ``cmd_vel_stamped``; only while
  a teaching is under way plus the zero that stops it, so a navigation stack sharing the topic is
  not overridden), and reliable + transient local, so late subscribers get the latest:
  ``~/map`` (the posterior), ``~/keepout_mask`` (100 = kept off; a Nav2 costmap_filter_info_server
  may name it as its mask_topic), ``~/speed_mask`` (only once a speed zone exists: the Nav2 speed
  filter mask of io/speedmask.py, all zero once the last zone is gone, see ``SpeedMaskOutput``),
  ``~/speed_filter_params`` (std_msgs/String: its filter info as the YAML parameters of a Nav2
  costmap_filter_info_server), ``~/speed_filter_info`` and ``~/keepout_filter_info``
  (nav2_msgs/CostmapFilterInfo, only where nav2_msgs is importable: there is no wheel of it),
  ``~/state``, ``~/outcome`` (std_msgs/String), ``~/markers``
  (visualization_msgs/MarkerArray); volatile: ``~/remove_result`` (std_msgs/String) and
  ``~/frame_done`` (std_msgs/Header: each camera frame's stamp once handled; the simulator
  bridge's lock-step waits for it);
* services ``~/cancel``, ``~/undo``, ``~/save`` (std_srvs/Trigger).

Time is the node's ROS clock (``/clock`` with ``use_sim_time``): the session steps at each
image's stamp and reads no clock itself. The watchdog runs on the steady clock, so a stopped
``/clock`` cannot stop it: when images or odometry have not arrived for ``stale_timeout`` of wall
time, the robot gets a zero twist (within ``stale_timeout``: the check allows for its own period and
the delivery).
"""

from __future__ import annotations

import contextlib
import importlib
import math
import os
import signal
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Callable, Sequence
from typing import Any

from ..app.params import ServiceResult, TeachCore
from ..app.rosmsg import (
    FilterInfo,
    MessageError,
    SpeedMaskOutput,
    fill_filter_info,
    fill_marker_array,
    fill_twist,
    grid_from_msg,
    image_from_msg,
    intrinsics_from_camera_info,
    keepout_filter_info,
    speed_filter_info,
)
from ..app.service import LogLevel
from ..errors import ConfigError, VirtualBordersError
from ..teaching.controller import VelocityCommand
from .env import import_rclpy
from .messages import fill_grid_msg2, is_zero, seconds
from .params import NODE_NAME, Ros2Params, declare_and_read
from .pose import AmclOdomPose, PoseSource, subscribe_amcl_odom
from .rclog import log_at

# Warnings about bad or stale inputs repeat at most this often (s).
_WARN_PERIOD_S = 5.0
# What the watchdog allows for getting a zero twist to the base (publish, middleware, scheduling).
_DELIVERY_S = 0.05
# After the shutdown zero twist, wait at most this long for its delivery (s).
_FLUSH_S = 1.0


def latched_qos(depth: int = 1) -> Any:
    """Reliable + transient local: what map_server uses and Nav2's filters expect of a mask."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def costmap_filter_info_class() -> Any:
    """nav2_msgs/msg/CostmapFilterInfo, or None where nav2_msgs is not importable (there is no
    PyPI wheel of it, so a venv of ROS 2 wheels has none; a sourced ROS 2 with Nav2 has it)."""
    try:
        # By name: nav2_msgs has no entry in mypy's list of untyped ROS modules.
        return importlib.import_module("nav2_msgs.msg").CostmapFilterInfo
    except (ImportError, AttributeError):
        return None


def sensor_qos(depth: int = 1) -> Any:
    """Best effort, keep last: receives from reliable and best-effort publishers alike."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.BEST_EFFORT)


class TeachNode2:
    """The rclpy side of the teaching node; all logic is in ``TeachCore`` (the service)."""

    def __init__(self, node: Any, params: Ros2Params, pose_source: PoseSource | None = None) -> None:
        from geometry_msgs.msg import Point, Twist, TwistStamped
        from nav_msgs.msg import OccupancyGrid as GridMsg
        from rclpy.clock import Clock, ClockType
        from sensor_msgs.msg import CameraInfo, Image
        from std_msgs.msg import Header, String
        from std_srvs.srv import Trigger
        from visualization_msgs.msg import Marker, MarkerArray

        self.node = node
        self.params = params
        p = params.teach
        self.core = TeachCore(p)
        self._log = node.get_logger()
        self._Twist, self._TwistStamped, self._GridMsg = Twist, TwistStamped, GridMsg
        self._String, self._Header = String, Header
        self._MarkerArray, self._Marker, self._Point = MarkerArray, Marker, Point
        self._lock = threading.Lock()
        self._image_arrival: float | None = None  # steady seconds of the last usable image
        self._last_stamp: Any = None  # the stamp of the last frame handled (a resent frame is skipped)
        self._steady = time.monotonic
        self._warned: dict[str, float] = {}

        self._cmd_pub = node.create_publisher(TwistStamped if params.cmd_vel_stamped else Twist, "cmd_vel", 10)
        self._map_pub = node.create_publisher(GridMsg, "~/map", latched_qos())
        self._mask_pub = node.create_publisher(GridMsg, "~/keepout_mask", latched_qos())
        self._speed_pub = node.create_publisher(GridMsg, "~/speed_mask", latched_qos())
        self._speed_params_pub = node.create_publisher(String, "~/speed_filter_params", latched_qos())
        self._speed = SpeedMaskOutput()
        self._speed_info: FilterInfo | None = None  # the last speed filter info published
        self._FilterInfo = costmap_filter_info_class()
        self._speed_info_pub: Any = None
        self._keepout_info_pub: Any = None
        if self._FilterInfo is not None:
            self._speed_info_pub = node.create_publisher(self._FilterInfo, "~/speed_filter_info", latched_qos())
            self._keepout_info_pub = node.create_publisher(self._FilterInfo, "~/keepout_filter_info", latched_qos())
            # Once: the keepout mask's encoding never changes.
            self._keepout_info_pub.publish(fill_filter_info(
                self._FilterInfo(), keepout_filter_info(self._mask_pub.topic_name), p.map_frame,
                node.get_clock().now().to_msg()))
        else:
            self._log.info("nav2_msgs is not importable: no ~/speed_filter_info or ~/keepout_filter_info "
                           "(CostmapFilterInfo); ~/speed_filter_params has the speed filter info as parameters "
                           "of a Nav2 costmap_filter_info_server")
        self._state_pub = node.create_publisher(String, "~/state", latched_qos())
        self._outcome_pub = node.create_publisher(String, "~/outcome", latched_qos())
        self._markers_pub = node.create_publisher(MarkerArray, "~/markers", latched_qos())
        self._remove_pub = node.create_publisher(String, "~/remove_result", 10)
        self._done_pub = node.create_publisher(Header, "~/frame_done", 10)
        self.publish_state()

        if pose_source is None:
            amcl = AmclOdomPose()
            self._pose_subs = subscribe_amcl_odom(node, amcl, p.map_frame, self._steady, self._warn)
            pose_source = amcl
        self.pose_source = pose_source

        self._map_sub = None
        if p.prior_map_yaml is not None:
            from ..io.mapfile import load_map

            grid = load_map(p.prior_map_yaml)
            with self._lock:
                self.core.set_prior(grid, p.prior_map_yaml)
                self.publish_maps()
            self._log.info(f"prior map from {p.prior_map_yaml} ({grid.width} x {grid.height} cells)")
        else:
            self._map_sub = node.create_subscription(GridMsg, "map", self._on_map, latched_qos())
        self._info_sub: Any = node.create_subscription(CameraInfo, "camera/camera_info", self._on_camera_info,
                                                  sensor_qos(5))
        self._image_sub = node.create_subscription(Image, "camera/image_raw", self._on_image, sensor_qos(1))
        self._remove_sub = node.create_subscription(String, "~/remove", self._on_remove, 10)
        self._services = [
            node.create_service(Trigger, "~/cancel", self._service(lambda: self.core.cancel(), "~/cancel")),
            node.create_service(Trigger, "~/undo", self._service(lambda: self.core.undo(), "~/undo")),
            node.create_service(Trigger, "~/save", self._service(self._save, "~/save")),
        ]
        # The steady clock: the watchdog must fire when /clock stops too.
        self._period = 1.0 / p.rate
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._watchdog = node.create_timer(self._period, self._on_watchdog, clock=steady)

    def _warn(self, text: str) -> None:
        """A warning, at most every _WARN_PERIOD_S per kind (the text before its first colon).

        rclpy throttles per call site, and every warning passes through this one."""
        kind = text.split(":", 1)[0]
        now = self._steady()
        if now - self._warned.get(kind, -math.inf) >= _WARN_PERIOD_S:
            self._warned[kind] = now
            self._log.warning(text)

    # ------------------------------------------------------------- inputs

    def _on_map(self, msg: Any) -> None:
        try:
            grid = grid_from_msg(msg)
        except MessageError as exc:
            self._log.error(f"ignoring the prior map: {exc}")
            return
        with self._lock:
            try:
                self.core.set_prior(grid, None)
            except VirtualBordersError as exc:
                self._log.error(f"cannot use the prior map: {exc}")
                return
            self.publish_maps()
            self.publish_state()
        self._log.info(f"prior map from topic ({grid.width} x {grid.height} cells, {grid.resolution:.3f} m)")

    def _on_camera_info(self, msg: Any) -> None:
        try:
            intrinsics = intrinsics_from_camera_info(msg)
        except MessageError as exc:
            self._warn(f"ignoring camera_info: {exc}")
            return
        with self._lock:
            if self.core.set_intrinsics(intrinsics):
                self._log.info(f"camera intrinsics: {intrinsics.width} x {intrinsics.height}, "
                               f"fx {intrinsics.fx:.1f} fy {intrinsics.fy:.1f}; later camera_info is not read")
                self.publish_state()
                # Later ones would be ignored anyway; at the camera rate they would cost the
                # executor a turn each (rclpy handles one message per turn).
                if self._info_sub is not None:
                    self.node.destroy_subscription(self._info_sub)
                    self._info_sub = None

    def _on_image(self, msg: Any) -> None:
        try:
            with self._lock:
                self._handle_image(msg)
        except VirtualBordersError as exc:
            self._warn(f"frame not handled: {exc}")
        finally:
            self._done_pub.publish(self._Header(stamp=msg.header.stamp, frame_id=msg.header.frame_id))

    def _handle_image(self, msg: Any) -> None:
        stamp = msg.header.stamp
        if self._last_stamp is not None and stamp == self._last_stamp:
            return  # the same frame again (the simulator resends a frame it saw no answer to)
        try:
            image = image_from_msg(msg)
        except MessageError as exc:
            self._warn(f"dropping frames: {exc}")
            return
        why = self.core.check_frame_size(image.shape[1], image.shape[0])
        if why:
            self._warn(f"dropping frames: {why}")
            return
        self._image_arrival = self._steady()
        self._last_stamp = stamp
        if not self.core.ready:
            self._warn("waiting for " + ", ".join(self.core.waiting_for("the camera_* parameters")))
            return
        t = seconds(self.node.get_clock().now().to_msg()) if is_zero(stamp) else seconds(stamp)
        pose, why = self.pose_source.pose_at(t, self.params.teach.stale_timeout)
        if pose is None:
            self._warn(f"no pose: {why}")
        result = self.core.on_frame(t, image, pose)
        self.core.deliver(result, self)

    def _on_remove(self, msg: Any) -> None:
        result = self._apply(lambda: self.core.remove(str(msg.data)), "~/remove")
        self._remove_pub.publish(self._String(data=("ok: " if result.success else "refused: ") + result.message))

    def _on_watchdog(self) -> None:
        p = self.params.teach
        now = self._steady()
        # Fire when the next check would come too late, with time left for the delivery, so the
        # zero reaches the base within stale_timeout of the last input.
        limit = max(0.0, p.stale_timeout - self._period - _DELIVERY_S)
        with self._lock:
            if not self.core.ready:
                return
            if self._image_arrival is None or now - self._image_arrival > limit:
                why = "no camera image"
            else:
                why = self.pose_source.stale(now, limit)
            if not why:
                return
            command = self.core.stop_for_stale()
            if command is not None:
                self.send(command)
                self._warn(f"stopping the robot: {why} within {p.stale_timeout} s")

    def shutdown(self) -> None:
        """Stop the robot if a teaching was under way or it moved (called before rclpy shuts down)."""
        with self._lock:
            command = self.core.shutdown_command()
            if command is not None:
                self.send(command)
                # Reliable delivery is asynchronous: wait (bounded) until every subscriber has
                # the zero before the middleware goes away with it.
                from rclpy.duration import Duration

                acked = self._cmd_pub.wait_for_all_acked(Duration(seconds=_FLUSH_S))
                self._log.info("shutdown: sent a zero twist" + ("" if acked else " (not acknowledged yet)"))

    # ------------------------------------------------------------- services

    def _save(self) -> ServiceResult:
        try:
            written = self.core.save()
        except VirtualBordersError as exc:
            return ServiceResult(False, str(exc))
        return ServiceResult(True, "wrote " + ", ".join(str(w) for w in written))

    def _apply(self, call: Callable[[], ServiceResult], name: str) -> ServiceResult:
        with self._lock:
            result: ServiceResult = self.core.request(call, name, self)
        return result

    def _service(self, call: Callable[[], ServiceResult], name: str) -> Callable[[Any, Any], Any]:
        def answer(_request: Any, response: Any) -> Any:
            result = self._apply(call, name)
            response.success, response.message = result.success, result.message
            return response

        return answer

    # ------------------------------------------------------------- outputs

    def send(self, command: VelocityCommand) -> None:
        if self.params.cmd_vel_stamped:
            msg = self._TwistStamped()
            msg.header.stamp = self.node.get_clock().now().to_msg()
            msg.header.frame_id = self.params.teach.base_frame
            fill_twist(msg.twist, command.v, command.omega)
        else:
            msg = fill_twist(self._Twist(), command.v, command.omega)
        self._cmd_pub.publish(msg)

    def log(self, level: LogLevel, message: str) -> None:
        log_at(self._log, level, message)

    def publish_outcome(self, text: str) -> None:
        self._outcome_pub.publish(self._String(data=text))

    def publish_state(self) -> None:
        self._state_pub.publish(self._String(data=self.core.state_text()))

    def publish_maps(self) -> None:
        """The mask first: Nav2 acts on it, the posterior is for people and planners."""
        stamp = self.node.get_clock().now().to_msg()
        frame = self.params.teach.map_frame
        mask = self.core.keepout()
        if mask is not None:
            self._mask_pub.publish(fill_grid_msg2(self._GridMsg(), mask, frame, stamp))
        self._publish_speed_mask(stamp)
        if self.core.posterior is not None:
            self._map_pub.publish(fill_grid_msg2(self._GridMsg(), self.core.posterior, frame, stamp))
        self.publish_markers()

    def _publish_speed_mask(self, stamp: Any) -> None:
        """``~/speed_mask`` and its filter info (see ``SpeedMaskOutput``). The info goes out only
        when it changes (Nav2's SpeedFilter resubscribes to the mask on every info it gets) and
        before the mask, so the filter reads the new mask with the new encoding."""
        prior = self.core.base_prior
        if prior is None:
            return
        try:
            out = self._speed.update(prior, self.core.borders)
        except VirtualBordersError as exc:
            # The last mask stays out: a limit kept is safer than a limit dropped.
            self._log.error(f"speed mask not updated: {exc}")
            return
        if out is None:
            return
        grid, encoding = out
        frame = self.params.teach.map_frame
        info = speed_filter_info(encoding, self._speed_pub.topic_name) if encoding is not None else None
        if info is not None and info != self._speed_info:
            self._speed_info = info
            if self._speed_info_pub is not None:
                self._speed_info_pub.publish(fill_filter_info(self._FilterInfo(), info, frame, stamp))
            self._speed_params_pub.publish(self._String(data=info.params_yaml()))
        self._speed_pub.publish(fill_grid_msg2(self._GridMsg(), grid, frame, stamp))

    def publish_markers(self) -> None:
        stamp = self.node.get_clock().now().to_msg()
        msg = fill_marker_array(self._MarkerArray(), self._Marker, self._Point, self.core.marker_specs(),
                                self.params.teach.map_frame, stamp)
        self._markers_pub.publish(msg)


def init_rclpy(args: Sequence[str]) -> Any:
    """rclpy initialised with ``args`` (``--ros-args …``) and without its signal handlers (this
    process shuts down itself, after stopping the robot); returns the rclpy module."""
    rclpy = import_rclpy()
    from rclpy.signals import SignalHandlerOptions

    # rcl logs its own line about malformed arguments to stderr before rclpy raises; hold stderr
    # back during init, so that the refusal is one line (ours, with rcl's reason in it).
    with tempfile.TemporaryFile() as held:
        saved = os.dup(2)
        sys.stderr.flush()
        os.dup2(held.fileno(), 2)
        try:
            rclpy.init(args=["vborders", *args], signal_handler_options=SignalHandlerOptions.NO)
            failure: Exception | None = None
        except Exception as exc:  # rclpy raises its C layer's RCLError for a malformed --ros-args
            failure = exc
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        if failure is not None:
            raise ConfigError(f"ROS arguments {' '.join(args)!r}: {str(failure).splitlines()[0]}") from None
        held.seek(0)
        sys.stderr.write(held.read().decode(errors="replace"))
    return rclpy


def spin_until_signal(rclpy: Any, node: Any, before_shutdown: Callable[[], None]) -> None:
    """Spin ``node`` until SIGINT or SIGTERM, then run ``before_shutdown`` (still able to
    publish) and shut down."""
    from rclpy.executors import SingleThreadedExecutor

    stop = threading.Event()
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while not stop.is_set() and rclpy.ok():
            try:
                executor.spin_once(timeout_sec=0.1)
            except Exception:
                # rclpy re-raises a callback's exception here: report it and keep serving, so
                # that the watchdog still stops the robot.
                node.get_logger().error("callback failed:\n" + traceback.format_exc())
        before_shutdown()
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        executor.shutdown()
        node.destroy_node()
        with contextlib.suppress(Exception):
            rclpy.shutdown()


def run_teach_node(ros_args: Sequence[str]) -> int:
    """Start the node (``ros_args``: ``--ros-args -p name:=value -r from:=to …``) and spin until
    SIGINT/SIGTERM. Bad parameters raise ConfigError (one line) before anything is published."""
    rclpy = init_rclpy(ros_args)
    from rclpy.node import Node

    node = Node(NODE_NAME)
    try:
        params = declare_and_read(node)
        teach = TeachNode2(node, params)
    except BaseException:
        node.destroy_node()
        rclpy.shutdown()
        raise
    node.get_logger().info("virtual_borders teaching node up")
    spin_until_signal(rclpy, node, teach.shutdown)
    return 0
