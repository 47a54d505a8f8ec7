"""``vborders ros teach``: the rospy node ``virtual_borders`` that runs the teaching session.

Topics (relative names; remap them, e.g. ``camera/image_raw:=/camera/rgb/image_raw``):

* subscribes ``camera/image_raw`` (sensor_msgs/Image: mono8, bgr8, rgb8), ``camera/camera_info``
  (the first valid one gives the intrinsics), ``map`` (nav_msgs/OccupancyGrid, the prior; not
  when ~prior_map_yaml is set) and tf (``~map_frame`` -> ``~base_frame``; with ``~camera_frame``
  also ``~base_frame`` -> ``~camera_frame`` for the camera mount);
* publishes ``cmd_vel`` (geometry_msgs/Twist; only while a teaching is under way, plus the zero
  that stops it, so a navigation stack sharing the topic is not overridden), and, under the
  node's name: ``~map`` (the posterior, latched), ``~keepout_mask`` (latched, 100 = kept off),
  ``~speed_mask`` (latched; only once a speed zone exists: the Nav2 speed filter mask of
  io/speedmask.py, all zero once the last zone is gone, see ``SpeedMaskOutput``), ``~state``
  (std_msgs/String, latched), ``~outcome`` (std_msgs/String, latched), ``~markers``
  (visualization_msgs/MarkerArray) and ``~frame_done`` (std_msgs/Header: the stamp of each camera
  frame once it has been handled; the simulator bridge's lock-step waits for it);
* sets the parameter ``~speed_filter_info`` (type, base, multiplier, mask_topic: what a Nav2
  costmap_filter_info_server would announce for ``~speed_mask``; ROS 1 has no CostmapFilterInfo
  message) while a speed mask is out, and deletes it on exit;
* services ``~cancel``, ``~undo``, ``~save`` (std_srvs/Trigger), and the topic ``~remove``
  (std_msgs/String: a border id), since a Trigger request cannot carry the id.

Time is ROS time (``/clock`` under use_sim_time): the session steps at each image's stamp and
reads no clock itself. The watchdog that stops the robot on stale inputs runs on the steady
clock instead (a thread, not a rospy.Timer, which only knows ROS time): when ``/clock`` stops, ROS
time stops with it, and a watchdog on ROS time would hold the last command for good.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..app.service import LogLevel
from ..errors import ConfigError, VirtualBordersError
from ..teaching.controller import VelocityCommand
from .convert import (
    FilterInfo,
    MarkerSpec,
    MessageError,
    SpeedMaskOutput,
    fill_grid_msg,
    fill_marker_array,
    fill_twist,
    grid_from_msg,
    image_from_msg,
    intrinsics_from_camera_info,
    matrix_from_transform,
    mount_from_base_camera,
    pose2d_from_transform,
    speed_filter_info,
)
from .teach import NODE_NAME, ServiceResult, TeachCore, TeachParams, teach_params

# Warnings about bad or stale inputs repeat at most this often, per kind of warning (s).
_WARN_PERIOD_S = 5.0
# Under /use_sim_time, ROS time standing still this long on the steady clock means /clock has
# stopped (s). Longer than any pause of a lock-step simulator between two ticks.
CLOCK_SILENT_S = 1.0
# After publishing the shutdown zero Twist, give rospy's publisher thread this long to send it
# before the connections close (s).
_SHUTDOWN_FLUSH_S = 0.2
# The private parameter holding the speed mask's filter info (the node owns it: set while a speed
# mask is out, deleted at start and on exit).
SPEED_FILTER_INFO_PARAM = "~speed_filter_info"


def warning_kind(site: str, text: str) -> str:
    """The throttle key of a warning: where it comes from and what it is about, i.e. ``text`` up to
    its first ``:`` (``image encoding: expected …`` and ``image step: expected …`` are two kinds;
    two bad encodings are one)."""
    head = text.split(":", 1)[0].strip()
    return f"{site}|{head}"


class KindThrottle:
    """Lets a message through at most once per ``period_s`` for each kind, so a second,
    different error is not hidden behind the throttle of the first (rospy's throttle is keyed by
    the calling line). The caller passes the time (steady clock, s)."""

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self._last: dict[str, float] = {}

    def allow(self, kind: str, now: float) -> bool:
        last = self._last.get(kind)
        if last is not None and now - last < self.period_s:
            return False
        self._last[kind] = now
        return True


class SteadyWatch:
    """When each input last arrived or advanced, on the steady clock (``time.monotonic``), so
    staleness is found whatever ROS time does. The caller passes the time; nothing here reads a
    clock or needs ROS."""

    def __init__(self, stale_timeout: float, clock_silent_s: float = CLOCK_SILENT_S) -> None:
        self.stale_timeout = stale_timeout
        self.clock_silent_s = clock_silent_s
        self.image_at: float | None = None
        self._tf_stamp: float | None = None
        self._tf_at: float | None = None
        self._ros_now: float | None = None
        self._ros_at: float | None = None
        self._started: float | None = None

    def image(self, now: float) -> None:
        """A usable camera image arrived."""
        self.image_at = now

    def tf(self, stamp_s: float, now: float) -> None:
        """The newest map -> base transform seen at ``now`` has stamp ``stamp_s`` (0: static)."""
        if stamp_s != self._tf_stamp:
            self._tf_stamp, self._tf_at = stamp_s, now

    def stale(self, now: float) -> str:
        """Why the inputs are stale on the steady clock ("" when they are not)."""
        if self.image_at is None or now - self.image_at > self.stale_timeout:
            return "no camera image"
        if self._tf_stamp is not None and self._tf_stamp != 0.0 and self._tf_at is not None:
            age = now - self._tf_at
            if age > self.stale_timeout:
                return f"tf stalled: no newer transform for {age:.2f} s"
        return ""

    def next_deadline(self, now: float) -> float | None:
        """When the image goes stale if nothing arrives (steady clock), None when it already is."""
        if self.image_at is None:
            return None
        due = self.image_at + self.stale_timeout
        return due if due > now else None

    def clock(self, ros_now_s: float, now: float) -> str:
        """Under /use_sim_time: ROS time read at ``now``. Returns why /clock looks stopped ("" when
        ROS time moves)."""
        if self._started is None:
            self._started = now
        if ros_now_s != self._ros_now:
            first = self._ros_now is None
            self._ros_now = ros_now_s
            if not (first and ros_now_s == 0.0):
                self._ros_at = now
        if self._ros_at is None:
            silent = now - self._started
            return f"no /clock message in {silent:.1f} s" if silent > self.clock_silent_s else ""
        silent = now - self._ros_at
        return f"no /clock message for {silent:.1f} s" if silent > self.clock_silent_s else ""


# rospy's logging function for each LogLevel.
ROSPY_LOG: dict[LogLevel, str] = {"debug": "logdebug", "info": "loginfo", "warn": "logwarn", "error": "logerr"}


def import_rospy() -> Any:
    """rospy, or a ConfigError saying how to install it."""
    try:
        import rospy
    except ImportError:
        raise ConfigError(
            "rospy is not importable: install Debian's ROS 1 packages (python3-rospy python3-tf2-ros "
            "python3-std-srvs …, see the README's ROS 1 section) and use a venv made with --system-site-packages"
        ) from None
    return rospy


class TeachNode:
    """The rospy side of the teaching node; all logic is in ``TeachCore``."""

    def __init__(self, params: TeachParams, web: Any = None) -> None:
        # Once shutdown began, only zero Twists go out: a frame still in the callback queue must
        # not move the robot again after the stop.
        self._shutting_down = False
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
        self._steady = SteadyWatch(params.stale_timeout)
        self._throttle = KindThrottle(_WARN_PERIOD_S)
        # rospy follows /clock when /use_sim_time was true at init_node, as it reads it there.
        self._sim_time = bool(rospy.get_param("/use_sim_time", False))
        self._clock_problem = ""
        self._web: Any = None  # the live web page (~web_port)

        self._tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(30.0))
        self._tf_listener = tf2_ros.TransformListener(self._tf_buffer)

        self._cmd_pub = rospy.Publisher("cmd_vel", Twist, queue_size=1)
        self._map_pub = rospy.Publisher("~map", GridMsg, queue_size=1, latch=True)
        self._mask_pub = rospy.Publisher("~keepout_mask", GridMsg, queue_size=1, latch=True)
        self._speed_pub = rospy.Publisher("~speed_mask", GridMsg, queue_size=1, latch=True)
        self._speed = SpeedMaskOutput()
        self._speed_info: FilterInfo | None = None  # the last info set on ~speed_filter_info
        # An earlier run's info would describe a mask this node has not published.
        with contextlib.suppress(KeyError):
            rospy.delete_param(SPEED_FILTER_INFO_PARAM)
        self._state_pub = rospy.Publisher("~state", String, queue_size=10, latch=True)
        self._outcome_pub = rospy.Publisher("~outcome", String, queue_size=10, latch=True)
        self._markers_pub = rospy.Publisher("~markers", MarkerArray, queue_size=1, latch=True)
        self._done_pub = rospy.Publisher("~frame_done", Header, queue_size=10)
        self._state_pub.publish(String(data=self._state_text()))

        if params.prior_map_yaml is not None:
            from ..io.mapfile import load_map

            grid = load_map(params.prior_map_yaml)
            with self._lock:
                self.core.set_prior(grid, params.prior_map_yaml)
                self.publish_maps()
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
            rospy.Service("~cancel", Trigger, lambda _req: self._answer(self.core.cancel, "~cancel")),
            rospy.Service("~undo", Trigger, lambda _req: self._answer(self.core.undo, "~undo")),
            rospy.Service("~save", Trigger, lambda _req: self._answer(self._save, "~save")),
        ]
        self._remove_sub = rospy.Subscriber("~remove", String, self._on_remove, queue_size=10)
        # The watchdog: a plain thread on the steady clock (see the module docstring).
        self._wake = threading.Event()
        self._watchdog = threading.Thread(target=self._watch_loop, name="vb-watchdog", daemon=True)
        rospy.on_shutdown(self._on_shutdown)
        self._watchdog.start()
        if params.web_port:  # the live web page, on the same service and lock (its starter comes from the CLI)
            if web is None:
                raise ConfigError("parameter ~web_port: no web page in this process (start the node with vborders)")
            # After each edit on the page: the maps again, and a removal on the latched ~outcome.
            self._web = web(self.core, self._lock, params.web_port,
                            on_change=lambda: self.core.edited("the web page", self), log=rospy.loginfo)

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
            self.publish_maps()
            self.publish_state()
        self._rospy.loginfo("prior map from topic (%d x %d cells, %.3f m)", grid.width, grid.height, grid.resolution)

    def _on_camera_info(self, msg: Any) -> None:
        try:
            intrinsics = intrinsics_from_camera_info(msg)
        except MessageError as exc:
            self._warn("ignoring camera_info", str(exc))
            return
        with self._lock:
            if self.core.set_intrinsics(intrinsics):
                self._rospy.loginfo(
                    "camera intrinsics: %d x %d, fx %.1f fy %.1f", intrinsics.width, intrinsics.height,
                    intrinsics.fx, intrinsics.fy,
                )
                self.publish_state()
            elif self.core.intrinsics != intrinsics:
                self._warn("camera_info", "changed; keeping the first one")

    def _on_image(self, msg: Any) -> None:
        rospy = self._rospy
        try:
            with self._lock:
                self._handle_image(msg)
        except VirtualBordersError as exc:
            self._warn("frame not handled", str(exc), rospy.logerr)
        finally:
            header = self._Header(seq=self._frames, stamp=msg.header.stamp, frame_id=msg.header.frame_id)
            self._frames += 1
            self._done_pub.publish(header)

    def _handle_image(self, msg: Any) -> None:
        rospy = self._rospy
        try:
            image = image_from_msg(msg)
        except MessageError as exc:
            self._warn("dropping frames", str(exc))
            return
        why = self.core.check_frame_size(image.shape[1], image.shape[0])
        if why:
            self._warn("dropping frames", why)
            return
        arrival = rospy.get_rostime()
        self._image_arrival = arrival
        self._steady.image(time.monotonic())
        if not self.core.ready:
            self._try_mount()
            if not self.core.ready:
                self._warn("waiting for", ", ".join(self.core.waiting_for()))
                return
            self.publish_state()
        stamp = msg.header.stamp if not msg.header.stamp.is_zero() else arrival
        pose = self._pose_at(stamp)
        result = self.core.on_frame(stamp.to_sec(), image, pose)
        self.core.deliver(result, self)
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
                self._warn("no pose", f"tf {p.map_frame} -> {p.base_frame} missing: {exc}")
                return None
            if not tf.header.stamp.is_zero():
                age = (stamp - tf.header.stamp).to_sec()
                if age > p.stale_timeout:
                    self._warn("no pose", f"tf {p.map_frame} -> {p.base_frame} old: {age:.2f} s")
                    return None
        try:
            return pose2d_from_transform(tf.transform)
        except MessageError as exc:
            self._warn("no pose", str(exc))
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
            self._warn("camera mount from tf", str(exc))
            return
        self.core.set_mount(mount)
        rospy.loginfo(
            "camera mount from tf: x %.3f y %.3f z %.3f pitch %.3f yaw %.3f roll %.3f",
            mount.x, mount.y, mount.z, mount.pitch, mount.yaw, mount.roll,
        )

    def _watch_loop(self) -> None:
        """The watchdog thread: checks staleness ~rate times a second on the steady clock, and
        wakes exactly when the newest image goes stale, so the zero Twist is not a period late."""
        rospy = self._rospy
        period = 1.0 / self.params.rate
        while not rospy.is_shutdown():
            try:
                self._watch_once()
            except Exception as exc:  # the thread must survive anything: it is what stops the robot
                self._warn("watchdog", f"{type(exc).__name__}: {exc}", rospy.logerr)
            now = time.monotonic()
            due = self._steady.next_deadline(now)
            wait = period if due is None else min(period, max(0.0, due - now) + 1e-3)
            self._wake.wait(wait)

    def _watch_once(self) -> None:
        rospy = self._rospy
        steady = time.monotonic()
        now = rospy.get_rostime()
        p = self.params
        if self._sim_time:
            self._check_clock(now.to_sec(), steady)
        errors = (self._tf2.LookupException, self._tf2.ConnectivityException, self._tf2.ExtrapolationException)
        with self._lock:
            if not self.core.ready:
                return
            try:
                tf = self._tf_buffer.lookup_transform(p.map_frame, p.base_frame, rospy.Time(0))
            except errors:
                tf = None
            if tf is not None:
                self._steady.tf(tf.header.stamp.to_sec(), steady)
            why = self._steady.stale(steady)
            if not why and tf is None:
                why = f"no tf: {p.map_frame} -> {p.base_frame}"
            # On ROS time too: a faster-than-real-time simulator's stall is short on the wall.
            if not why and (self._image_arrival is None or (now - self._image_arrival).to_sec() > p.stale_timeout):
                why = "no camera image (ROS time)"
            if not why and tf is not None and not tf.header.stamp.is_zero():
                age = (now - tf.header.stamp).to_sec()
                if age > p.stale_timeout:
                    why = f"tf old: {p.map_frame} -> {p.base_frame} is {age:.2f} s old (ROS time)"
            if not why:
                return
            command = self.core.stop_for_stale()
            if command is not None:
                self.send(command)
                self._warn("stopping the robot", f"{why} (stale_timeout {p.stale_timeout} s)")

    def _check_clock(self, ros_now_s: float, steady: float) -> None:
        """Under /use_sim_time, report (log and ~state) when /clock stops, and when it is back."""
        problem = self._steady.clock(ros_now_s, steady)
        if problem:
            self._warn("/use_sim_time is true", f"no /clock: {problem}; ROS time stands still, stale "
                       "inputs still stop the robot (steady clock); is the simulator or rosbag running?")
        if bool(problem) != bool(self._clock_problem):
            if not problem:
                self._rospy.loginfo("/clock is running again")
            self._clock_problem = problem
            with self._lock:
                self.publish_state()
        self._clock_problem = problem

    def _on_shutdown(self) -> None:
        self._wake.set()
        with self._lock:
            self._shutting_down = True
            command = self.core.shutdown_command()
        if command is not None:
            # The publisher may already be closed this late; there is nothing else to try then.
            with contextlib.suppress(Exception):
                self.send(command)
                # The publisher's thread sends it; closing the connections now could drop it.
                time.sleep(_SHUTDOWN_FLUSH_S)

    def _warn(self, site: str, text: str, log: Any = None) -> None:
        """Log ``site: text`` (a warning unless ``log`` says otherwise), at most once per
        _WARN_PERIOD_S for each kind of message (see ``warning_kind``)."""
        if self._throttle.allow(warning_kind(site, text), time.monotonic()):
            (log or self._rospy.logwarn)(f"{site}: {text}")

    # ------------------------------------------------------------- services

    def _save(self) -> ServiceResult:
        try:
            written = self.core.save()
        except VirtualBordersError as exc:
            return ServiceResult(False, str(exc))
        return ServiceResult(True, "wrote " + ", ".join(str(w) for w in written))

    def _answer(self, call: Any, name: str) -> Any:
        from std_srvs.srv import TriggerResponse

        result = self._apply(call, name)
        return TriggerResponse(success=result.success, message=result.message)

    def _on_remove(self, msg: Any) -> None:
        """``~remove``: a border id, e.g. ``rostopic pub -1 /virtual_borders/remove std_msgs/String b2``."""
        border_id = str(msg.data).strip()
        self._apply(lambda: self.core.remove(border_id), "~remove")

    def _apply(self, call: Any, name: str) -> ServiceResult:
        """Run one command of TeachCore under the lock and publish what it changed."""
        with self._lock:
            result: ServiceResult = self.core.request(call, name, self)
        return result

    # ------------------------------------------------------------- outputs

    def send(self, command: VelocityCommand) -> None:
        if self._shutting_down and not command.is_zero:
            return
        self._cmd_pub.publish(fill_twist(self._Twist(), command.v, command.omega))

    def log(self, level: LogLevel, message: str) -> None:
        getattr(self._rospy, ROSPY_LOG[level])(message)

    def publish_outcome(self, text: str) -> None:
        """``done b3: …``, ``cancelled: …``, ``failed: …`` or ``removed …`` on ~outcome."""
        self._outcome_pub.publish(self._String(data=text))

    def _state_text(self) -> str:
        """The ~state text; `` (no /clock)`` is appended while /use_sim_time is true and ROS time
        stands still."""
        return self.core.state_text() + (" (no /clock)" if self._clock_problem else "")

    def publish_state(self) -> None:
        self._state_pub.publish(self._String(data=self._state_text()))

    def publish_maps(self) -> None:
        stamp = self._rospy.get_rostime()
        frame = self.params.map_frame
        if self.core.posterior is not None:
            self._map_pub.publish(fill_grid_msg(self._GridMsg(), self.core.posterior, frame, stamp))
        mask = self.core.keepout()
        if mask is not None:
            self._mask_pub.publish(fill_grid_msg(self._GridMsg(), mask, frame, stamp))
        self._publish_speed_mask(stamp)
        self.publish_markers()

    def _publish_speed_mask(self, stamp: Any) -> None:
        """``~speed_mask`` and ``~speed_filter_info`` (see ``SpeedMaskOutput``). The info goes up
        before the mask, so a reader of both never sees a mask with the previous encoding."""
        prior = self.core.base_prior
        if prior is None:
            return
        try:
            out = self._speed.update(prior, self.core.borders)
        except VirtualBordersError as exc:
            # The last mask stays out: a limit kept is safer than a limit dropped.
            self._rospy.logerr("speed mask not updated: %s", exc)
            return
        if out is None:
            return
        grid, encoding = out
        info = speed_filter_info(encoding, self._speed_pub.resolved_name) if encoding is not None else None
        if info is not None and info != self._speed_info:
            self._speed_info = info
            self._rospy.set_param(SPEED_FILTER_INFO_PARAM, info.params())
        self._speed_pub.publish(fill_grid_msg(self._GridMsg(), grid, self.params.map_frame, stamp))

    def publish_markers(self) -> None:
        self._markers_pub.publish(
            marker_array(self.core.marker_specs(), self.params.map_frame, self._rospy.get_rostime())
        )


def marker_array(specs: Sequence[MarkerSpec], frame_id: str, stamp: Any) -> Any:
    """A visualization_msgs/MarkerArray: DELETEALL first (so removed borders vanish), then ``specs``."""
    from geometry_msgs.msg import Point
    from visualization_msgs.msg import Marker, MarkerArray

    return fill_marker_array(MarkerArray(), Marker, Point, specs, frame_id, stamp)


def check_output_writable(out: Path, what: str = "parameter ~output_yaml") -> None:
    """ConfigError (one line naming ``what``) when ``~save`` could not write ``out`` and the files
    it writes beside it, found before the node starts rather than at the first taught border.

    A write probe in the nearest existing folder, since permission bits say nothing for root or
    on a read-only file system; existing outputs must be files."""
    from ..io.registry import registry_path_for

    out = Path(out).expanduser()
    beside = [out, registry_path_for(out), out.with_name(out.stem + "_keepout.yaml"),
              out.with_name(out.stem + "_keepout_params.yaml")]
    for f in beside:
        if f.is_dir():
            raise ConfigError(f"{what}: cannot write {f}: it is a folder")
    folder = out.absolute().parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir():
        raise ConfigError(f"{what}: cannot create {out}: {folder} is not a folder")
    try:
        fd, probe = tempfile.mkstemp(prefix=".vborders-probe-", dir=folder)
    except OSError as exc:
        raise ConfigError(f"{what}: cannot write {out}: {folder} is not writable ({exc.strerror})") from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(probe)


def private_param_names(ros_args: Sequence[str]) -> list[str]:
    """The private parameters named on the command line (``_name:=value``; not ``__name:=``)."""
    names = []
    for arg in ros_args:
        name = arg.split(":=", 1)[0]
        if ":=" in arg and name.startswith("_") and not name.startswith("__") and len(name) > 1:
            names.append(name[1:])
    return names


def run_teach_node(ros_args: Sequence[str], web: Any = None) -> int:
    """Start the node (``ros_args``: remappings and ``_param:=value``) and spin until shutdown.

    The effective parameters (defaults included) are written back to the parameter server, so
    ``rosparam get`` shows what the node uses. On exit the node deletes the private parameters it
    set itself (its ``_name:=value`` arguments and those defaults), so that a bad value in one
    run does not break the next; parameters set by others (a launch file) stay. ``web``: what
    starts the live page for ``~web_port`` (the CLI passes ``web.server.serve_service``)."""
    from .teach import teach_param_specs

    rospy = import_rospy()
    rospy.init_node(NODE_NAME, argv=["vborders", *ros_args])
    specs = teach_param_specs()
    introduced = set(private_param_names(ros_args))
    try:
        params = teach_params(lambda name, default: rospy.get_param("~" + name, default))
        if params.output_yaml is not None:
            check_output_writable(params.output_yaml)
        for spec in specs:
            if not rospy.has_param("~" + spec.name):
                rospy.set_param("~" + spec.name, spec.default)
                introduced.add(spec.name)
        TeachNode(params, web)
        rospy.loginfo("virtual_borders teaching node up")
        rospy.spin()
    finally:
        for name in [*("~" + n for n in sorted(introduced)), SPEED_FILTER_INFO_PARAM]:
            # The master may be gone already (the parameters go with it then), or the name unset.
            with contextlib.suppress(Exception):
                rospy.delete_param(name)
    return 0
