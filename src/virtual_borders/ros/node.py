"""``vborders ros teach``: the rospy node ``virtual_borders`` that runs the teaching session.

Topics (relative names; remap them, e.g. ``camera/image_raw:=/camera/rgb/image_raw``):

* subscribes ``camera/image_raw`` (sensor_msgs/Image: mono8, bgr8, rgb8), ``camera/camera_info``
  (the first valid one gives the intrinsics), ``map`` (nav_msgs/OccupancyGrid, the prior; not
  when ~prior_map_yaml is set) and tf (``~map_frame`` -> ``~base_frame``; with ``~camera_frame``
  also ``~base_frame`` -> ``~camera_frame`` for the camera mount);
* publishes ``cmd_vel`` (geometry_msgs/Twist; only while a teaching is under way, plus the zero
  that stops it, so a navigation stack sharing the topic is not overridden), and, under the
  node's name: ``~map`` (the posterior, latched), ``~keepout_mask`` (latched, 100 = kept off),
  ``~state`` (std_msgs/String, latched), ``~outcome`` (std_msgs/String, latched), ``~markers``
  (visualization_msgs/MarkerArray) and ``~frame_done`` (std_msgs/Header: the stamp of each camera
  frame once it has been handled; the simulator bridge's lock-step waits for it);
* services ``~cancel``, ``~undo``, ``~save`` (std_srvs/Trigger).

Time is ROS time (``/clock`` under use_sim_time): the session steps at each image's stamp and
reads no clock itself.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Sequence
from typing import Any

from ..errors import ConfigError, VirtualBordersError
from ..teaching.controller import VelocityCommand
from ..teaching.events import Outcome, OutcomeKind
from .convert import (
    MarkerShape,
    MarkerSpec,
    MessageError,
    fill_grid_msg,
    fill_twist,
    grid_from_msg,
    image_from_msg,
    intrinsics_from_camera_info,
    matrix_from_transform,
    mount_from_base_camera,
    pose2d_from_transform,
)
from .teach import NODE_NAME, FrameResult, ServiceResult, TeachCore, TeachParams, teach_params

# Warnings about bad or stale inputs repeat at most this often (s).
_WARN_PERIOD_S = 5.0


def import_rospy() -> Any:
    """rospy, or a ConfigError saying how to install it."""
    try:
        import rospy
    except ImportError:
        raise ConfigError(
            "rospy is not importable: install Debian's ROS 1 packages (python3-rospy python3-tf2-ros "
            "python3-std-srvs …, see DESIGN 3.6) and use a venv made with --system-site-packages"
        ) from None
    return rospy


class TeachNode:
    """The rospy side of the teaching node; all logic is in ``TeachCore``."""

    def __init__(self, params: TeachParams) -> None:
        import rospy
        import tf2_ros
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import OccupancyGrid as GridMsg
        from sensor_msgs.msg import CameraInfo, Image
        from std_msgs.msg import Header, String
        from std_srvs.srv import Trigger
        from visualization_msgs.msg import MarkerArray

        self._rospy = rospy
        self._tf2 = tf2_ros
        self._Twist, self._GridMsg, self._String, self._Header = Twist, GridMsg, String, Header
        self.params = params
        self.core = TeachCore(params)
        self._lock = threading.Lock()
        self._image_arrival: Any = None  # rospy.Time of the last usable image
        self._frames = 0
        self._web: Any = None  # the live web page (~web_port)

        self._tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(30.0))
        self._tf_listener = tf2_ros.TransformListener(self._tf_buffer)

        self._cmd_pub = rospy.Publisher("cmd_vel", Twist, queue_size=1)
        self._map_pub = rospy.Publisher("~map", GridMsg, queue_size=1, latch=True)
        self._mask_pub = rospy.Publisher("~keepout_mask", GridMsg, queue_size=1, latch=True)
        self._state_pub = rospy.Publisher("~state", String, queue_size=10, latch=True)
        self._outcome_pub = rospy.Publisher("~outcome", String, queue_size=10, latch=True)
        self._markers_pub = rospy.Publisher("~markers", MarkerArray, queue_size=1, latch=True)
        self._done_pub = rospy.Publisher("~frame_done", Header, queue_size=10)
        self._state_pub.publish(String(data=self.core.state_text()))

        if params.prior_map_yaml is not None:
            from ..io.mapfile import load_map

            grid = load_map(params.prior_map_yaml)
            with self._lock:
                self.core.set_prior(grid, params.prior_map_yaml)
                self._publish_maps()
            rospy.loginfo("prior map from %s (%d x %d cells)", params.prior_map_yaml, grid.width, grid.height)
            self._map_sub = None
        else:
            self._map_sub = rospy.Subscriber("map", GridMsg, self._on_map, queue_size=1)
        self._info_sub = rospy.Subscriber("camera/camera_info", CameraInfo, self._on_camera_info, queue_size=1)
        # A large buffer with queue_size=1: always the newest frame, no backlog of stale ones.
        self._image_sub = rospy.Subscriber(
            "camera/image_raw", Image, self._on_image, queue_size=1, buff_size=2**24
        )
        self._services = [
            rospy.Service("~cancel", Trigger, lambda _req: self._answer(self.core.cancel)),
            rospy.Service("~undo", Trigger, lambda _req: self._answer(self.core.undo)),
            rospy.Service("~save", Trigger, lambda _req: self._answer(self._save)),
        ]
        self._watchdog = rospy.Timer(
            # reset=True: without it rospy's timer thread dies when ROS time moves backwards, and
            # nothing would stop the robot on stale inputs any more.
            rospy.Duration(1.0 / params.rate),
            self._on_watchdog,
            reset=True,
        )
        rospy.on_shutdown(self._on_shutdown)
        if params.web_port:  # the live web page (virtual_borders.web), bound to the same service and lock
            from ..web.server import serve_service

            self._web = serve_service(self.core, self._lock, params.web_port, on_change=self._publish_maps,
                                      log=rospy.loginfo)

    # ------------------------------------------------------------- inputs

    def _on_map(self, msg: Any) -> None:
        try:
            grid = grid_from_msg(msg)
        except MessageError as exc:
            self._rospy.logerr("ignoring the prior map: %s", exc)
            return
        with self._lock:
            try:
                self.core.set_prior(grid, None)
            except VirtualBordersError as exc:
                self._rospy.logerr("cannot use the prior map: %s", exc)
                return
            self._publish_maps()
            self._publish_state()
        self._rospy.loginfo("prior map from topic (%d x %d cells, %.3f m)", grid.width, grid.height, grid.resolution)

    def _on_camera_info(self, msg: Any) -> None:
        try:
            intrinsics = intrinsics_from_camera_info(msg)
        except MessageError as exc:
            self._rospy.logwarn_throttle(_WARN_PERIOD_S, f"ignoring camera_info: {exc}")
            return
        with self._lock:
            if self.core.set_intrinsics(intrinsics):
                self._rospy.loginfo(
                    "camera intrinsics: %d x %d, fx %.1f fy %.1f", intrinsics.width, intrinsics.height,
                    intrinsics.fx, intrinsics.fy,
                )
                self._publish_state()
            elif self.core.intrinsics != intrinsics:
                self._rospy.logwarn_throttle(_WARN_PERIOD_S, "camera_info changed; keeping the first one")

    def _on_image(self, msg: Any) -> None:
        rospy = self._rospy
        try:
            with self._lock:
                self._handle_image(msg)
        except VirtualBordersError as exc:
            rospy.logerr_throttle(_WARN_PERIOD_S, f"frame not handled: {exc}")
        finally:
            header = self._Header(seq=self._frames, stamp=msg.header.stamp, frame_id=msg.header.frame_id)
            self._frames += 1
            self._done_pub.publish(header)

    def _handle_image(self, msg: Any) -> None:
        rospy = self._rospy
        try:
            image = image_from_msg(msg)
        except MessageError as exc:
            rospy.logwarn_throttle(_WARN_PERIOD_S, f"dropping frames: {exc}")
            return
        why = self.core.check_frame_size(image.shape[1], image.shape[0])
        if why:
            rospy.logwarn_throttle(_WARN_PERIOD_S, f"dropping frames: {why}")
            return
        arrival = rospy.get_rostime()
        self._image_arrival = arrival
        if not self.core.ready:
            self._try_mount()
            if not self.core.ready:
                rospy.logwarn_throttle(_WARN_PERIOD_S, "waiting for " + ", ".join(self.core.waiting_for()))
                return
            self._publish_state()
        stamp = msg.header.stamp if not msg.header.stamp.is_zero() else arrival
        pose = self._pose_at(stamp)
        result = self.core.on_frame(stamp.to_sec(), image, pose)
        self._publish_frame_result(result)
        if self._web is not None:
            self._web.frame(stamp.to_sec(), pose, image)

    def _pose_at(self, stamp: Any) -> Any:
        """map_from_base at ``stamp``; the newest transform when tf has none that late yet, as long
        as it is within ~stale_timeout; None otherwise."""
        rospy, tf2 = self._rospy, self._tf2
        p = self.params
        errors = (tf2.LookupException, tf2.ConnectivityException, tf2.ExtrapolationException)
        try:
            tf = self._tf_buffer.lookup_transform(p.map_frame, p.base_frame, stamp)
        except errors:
            try:
                tf = self._tf_buffer.lookup_transform(p.map_frame, p.base_frame, rospy.Time(0))
            except errors as exc:
                rospy.logwarn_throttle(_WARN_PERIOD_S, f"no pose: tf {p.map_frame} -> {p.base_frame}: {exc}")
                return None
            if not tf.header.stamp.is_zero():
                age = (stamp - tf.header.stamp).to_sec()
                if age > p.stale_timeout:
                    rospy.logwarn_throttle(
                        _WARN_PERIOD_S, f"no pose: tf {p.map_frame} -> {p.base_frame} is {age:.2f} s old"
                    )
                    return None
        try:
            return pose2d_from_transform(tf.transform)
        except MessageError as exc:
            rospy.logwarn_throttle(_WARN_PERIOD_S, f"no pose: {exc}")
            return None

    def _try_mount(self) -> None:
        p = self.params
        if self.core.mount is not None or not p.camera_frame:
            return
        rospy, tf2 = self._rospy, self._tf2
        try:
            tf = self._tf_buffer.lookup_transform(p.base_frame, p.camera_frame, rospy.Time(0))
        except (tf2.LookupException, tf2.ConnectivityException, tf2.ExtrapolationException):
            return
        try:
            mount = mount_from_base_camera(matrix_from_transform(tf.transform))
        except MessageError as exc:
            rospy.logwarn_throttle(_WARN_PERIOD_S, f"camera mount from tf: {exc}")
            return
        self.core.set_mount(mount)
        rospy.loginfo(
            "camera mount from tf: x %.3f y %.3f z %.3f pitch %.3f yaw %.3f roll %.3f",
            mount.x, mount.y, mount.z, mount.pitch, mount.yaw, mount.roll,
        )

    def _on_watchdog(self, _event: Any) -> None:
        rospy = self._rospy
        now = rospy.get_rostime()
        p = self.params
        with self._lock:
            if not self.core.ready:
                return
            why = ""
            if self._image_arrival is None or (now - self._image_arrival).to_sec() > p.stale_timeout:
                why = "no camera image"
            else:
                try:
                    tf = self._tf_buffer.lookup_transform(p.map_frame, p.base_frame, rospy.Time(0))
                    stamp = tf.header.stamp
                    if not stamp.is_zero() and (now - stamp).to_sec() > p.stale_timeout:
                        why = f"tf {p.map_frame} -> {p.base_frame} is {(now - stamp).to_sec():.2f} s old"
                except (self._tf2.LookupException, self._tf2.ConnectivityException, self._tf2.ExtrapolationException):
                    why = f"no tf {p.map_frame} -> {p.base_frame}"
            if not why:
                return
            command = self.core.stop_for_stale()
            if command is not None:
                self._send(command)
                rospy.logwarn_throttle(_WARN_PERIOD_S, f"stopping the robot: {why} within {p.stale_timeout} s")

    def _on_shutdown(self) -> None:
        with self._lock:
            command = self.core.shutdown_command()
        if command is not None:
            # The publisher may already be closed this late; there is nothing else to try then.
            with contextlib.suppress(Exception):
                self._send(command)

    # ------------------------------------------------------------- services

    def _save(self) -> ServiceResult:
        try:
            written = self.core.save()
        except VirtualBordersError as exc:
            return ServiceResult(False, str(exc))
        return ServiceResult(True, "wrote " + ", ".join(str(w) for w in written))

    def _answer(self, call: Any) -> Any:
        from std_srvs.srv import TriggerResponse

        with self._lock:
            result: ServiceResult = call()
            if result.command is not None:
                self._send(result.command)
            if result.map_changed:
                self._publish_maps()
            if result.markers_changed or result.map_changed:
                self._publish_markers()
            if result.state_changed:
                self._publish_state()
            if result.outcome is not None:
                self._publish_outcome(result.outcome)
        log = self._rospy.loginfo if result.success else self._rospy.logwarn
        log("service: %s", result.message)
        return TriggerResponse(success=result.success, message=result.message)

    # ------------------------------------------------------------- outputs

    def _send(self, command: VelocityCommand) -> None:
        self._cmd_pub.publish(fill_twist(self._Twist(), command.v, command.omega))

    def _publish_frame_result(self, result: FrameResult) -> None:
        rospy = self._rospy
        if result.command is not None:
            self._send(result.command)
        for ev in result.events:
            (rospy.logdebug if ev.ignored else rospy.loginfo)("event %s: %s", ev.kind.name, ev.detail)
        if result.outcome is not None:
            self._publish_outcome(result.outcome)
        if result.save_error:
            rospy.logerr("auto_save failed: %s", result.save_error)
        elif result.saved:
            rospy.loginfo("saved %s", ", ".join(str(p) for p in result.saved))
        if result.map_changed:
            self._publish_maps()
        if result.markers_changed:
            self._publish_markers()
        if result.state_changed:
            self._publish_state()

    def _publish_outcome(self, outcome: Outcome) -> None:
        """``done b3: …``, ``cancelled: …`` or ``failed: …`` on ~outcome, and in the log."""
        text = outcome.kind.value
        if outcome.kind is OutcomeKind.DONE and self.core.registry is not None and self.core.registry.borders:
            text += " " + self.core.registry.borders[-1].id
        if outcome.reason:
            text += ": " + outcome.reason
        (self._rospy.loginfo if outcome.kind is OutcomeKind.DONE else self._rospy.logwarn)("teaching %s", text)
        self._outcome_pub.publish(self._String(data=text))

    def _publish_state(self) -> None:
        self._state_pub.publish(self._String(data=self.core.state_text()))

    def _publish_maps(self) -> None:
        stamp = self._rospy.get_rostime()
        frame = self.params.map_frame
        if self.core.posterior is not None:
            self._map_pub.publish(fill_grid_msg(self._GridMsg(), self.core.posterior, frame, stamp))
        mask = self.core.keepout()
        if mask is not None:
            self._mask_pub.publish(fill_grid_msg(self._GridMsg(), mask, frame, stamp))
        self._publish_markers()

    def _publish_markers(self) -> None:
        self._markers_pub.publish(
            marker_array(self.core.marker_specs(), self.params.map_frame, self._rospy.get_rostime())
        )


def marker_array(specs: Sequence[MarkerSpec], frame_id: str, stamp: Any) -> Any:
    """A visualization_msgs/MarkerArray: DELETEALL first (so removed borders vanish), then ``specs``."""
    from geometry_msgs.msg import Point
    from visualization_msgs.msg import Marker, MarkerArray

    out = MarkerArray()
    clear = Marker()
    clear.header.frame_id = frame_id
    clear.header.stamp = stamp
    clear.action = Marker.DELETEALL
    out.markers.append(clear)
    for s in specs:
        m = Marker()
        m.header.frame_id = frame_id
        m.header.stamp = stamp
        m.ns, m.id, m.type, m.action = s.ns, s.id, s.shape.value, Marker.ADD
        m.pose.orientation.w = 1.0
        m.color.r, m.color.g, m.color.b, m.color.a = s.rgba
        if s.shape is MarkerShape.SPHERE:
            m.pose.position.x, m.pose.position.y, m.pose.position.z = float(s.points[0, 0]), float(s.points[0, 1]), s.z
            m.scale.x = m.scale.y = m.scale.z = s.scale
        else:
            m.scale.x = s.scale
            m.points = [Point(x=float(x), y=float(y), z=s.z) for x, y in s.points]
        out.markers.append(m)
    return out


def run_teach_node(ros_args: Sequence[str]) -> int:
    """Start the node (``ros_args``: remappings and ``_param:=value``) and spin until shutdown."""
    rospy = import_rospy()
    rospy.init_node(NODE_NAME, argv=["vborders", *ros_args])
    params = teach_params(lambda name, default: rospy.get_param("~" + name, default))
    TeachNode(params)
    rospy.loginfo("virtual_borders teaching node up")
    rospy.spin()
    return 0
