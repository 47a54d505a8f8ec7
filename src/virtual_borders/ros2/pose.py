"""The robot pose in the map frame: the seam between the teaching node and localization.

There are no tf2 wheels on PyPI (nor tf2_msgs, so ``/tf`` cannot even be subscribed to with the
wheels alone). The pose therefore comes from what Nav2 publishes as plain messages:

* ``amcl_pose`` (geometry_msgs/PoseWithCovarianceStamped, map -> base_link at a localizer
  update; Nav2's amcl publishes it transient-local and only when it updates, a few Hz or less),
* ``odom`` (nav_msgs/Odometry, odom -> base_link at the odometry rate).

Each ``amcl_pose`` fixes ``map_from_odom = amcl_pose ∘ odom(stamp)⁻¹`` (odometry interpolated at
the amcl stamp); between updates the pose is carried forward with odometry,
``map_from_odom ∘ odom(t)``: exactly what tf's map -> odom -> base_link chain gives, at the odom
rate instead of amcl's. Where tf2 is installed (a system ROS 2), a tf2-based ``PoseSource``
would implement the same two methods; the node uses nothing else.

``AmclOdomPose`` is message-free (poses and stamps in seconds) so it is tested without ROS;
``subscribe_amcl_odom`` wires it to rclpy.
"""

from __future__ import annotations

import bisect
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from ..core.geometry import Pose2D, wrap_angle

# Odometry kept to interpolate at amcl's stamps (s): amcl answers within a fraction of a second.
ODOM_HISTORY_S = 10.0
# An odom stamp this much older than the newest is a clock jump (simulator restart, bag loop).
TIME_JUMP_BACK_S = 1.0


class PoseSource(Protocol):
    """Where the teaching node gets map_from_base."""

    def pose_at(self, stamp_s: float, max_age_s: float) -> tuple[Pose2D | None, str]:
        """The pose at ``stamp_s`` (s, the camera frame's stamp), or (None, why) when none is known
        or the newest input is more than ``max_age_s`` older than ``stamp_s``."""
        ...

    def stale(self, now_steady_s: float, timeout_s: float) -> str:
        """Why the pose inputs are stale at the steady time ``now_steady_s`` (s), "" when fresh."""
        ...


@dataclass(frozen=True)
class _Sample:
    t: float
    pose: Pose2D


def interpolate(a: _Sample, b: _Sample, t: float) -> Pose2D:
    """The pose between two samples at ``t`` (linear in x, y and the wrapped heading change)."""
    if b.t <= a.t:
        return b.pose
    f = min(1.0, max(0.0, (t - a.t) / (b.t - a.t)))
    dth = wrap_angle(b.pose.theta - a.pose.theta)
    return Pose2D(
        a.pose.x + f * (b.pose.x - a.pose.x),
        a.pose.y + f * (b.pose.y - a.pose.y),
        wrap_angle(a.pose.theta + f * dth),
    )


class AmclOdomPose:
    """``amcl_pose`` carried forward with ``odom`` (see the module docstring). Thread-safe."""

    def __init__(self, amcl_name: str = "amcl_pose", odom_name: str = "odom") -> None:
        self.amcl_name, self.odom_name = amcl_name, odom_name
        self._lock = threading.Lock()
        self._odom: list[_Sample] = []
        self._pending: _Sample | None = None  # an amcl pose newer than the odometry so far
        self.map_from_odom: Pose2D | None = None
        self._odom_arrival: float | None = None
        self._amcl_arrival: float | None = None

    def on_odom(self, stamp_s: float, odom_from_base: Pose2D, arrival_s: float) -> None:
        """An odometry message (stamp, pose) that arrived at the steady time ``arrival_s``."""
        if not _finite(odom_from_base, stamp_s):
            return
        with self._lock:
            odom = self._odom
            if odom and stamp_s < odom[-1].t - TIME_JUMP_BACK_S:
                # Time went back: the odom frame and every correction are from another run.
                odom.clear()
                self.map_from_odom = None
                self._pending = None
            if odom and stamp_s == odom[-1].t:
                odom[-1] = _Sample(stamp_s, odom_from_base)
            elif odom and stamp_s < odom[-1].t:
                return  # late and out of order: the history is newer already
            else:
                odom.append(_Sample(stamp_s, odom_from_base))
            cut = bisect.bisect_left([s.t for s in odom], stamp_s - ODOM_HISTORY_S)
            if cut:
                del odom[:cut]
            self._odom_arrival = arrival_s
            if self._pending is not None and self._pending.t <= stamp_s:
                self._fix(self._pending)
                self._pending = None

    def on_amcl(self, stamp_s: float, map_from_base: Pose2D, arrival_s: float) -> None:
        """A localization update (stamp, map_from_base) that arrived at ``arrival_s``."""
        if not _finite(map_from_base, stamp_s):
            return
        with self._lock:
            self._amcl_arrival = arrival_s
            sample = _Sample(stamp_s, map_from_base)
            if self._odom and stamp_s <= self._odom[-1].t:
                self._fix(sample)
            else:
                # Odometry at that stamp has not arrived yet: fix the correction when it does.
                self._pending = sample

    def _fix(self, amcl: _Sample) -> None:
        odom = self._odom_at(amcl.t)
        if odom is not None:
            self.map_from_odom = amcl.pose.compose(odom.inverse())

    def _odom_at(self, t: float) -> Pose2D | None:
        odom = self._odom
        if not odom:
            return None
        if t >= odom[-1].t:
            return odom[-1].pose
        if t <= odom[0].t:
            return odom[0].pose
        i = bisect.bisect_right([s.t for s in odom], t)
        return interpolate(odom[i - 1], odom[i], t)

    def pose_at(self, stamp_s: float, max_age_s: float) -> tuple[Pose2D | None, str]:
        with self._lock:
            if not self._odom:
                return None, f"no {self.odom_name} yet"
            if self.map_from_odom is None:
                return None, f"no {self.amcl_name} yet"
            age = stamp_s - self._odom[-1].t
            if age > max_age_s:
                return None, f"{self.odom_name} is {age:.2f} s older than the camera frame"
            odom = self._odom_at(stamp_s)
            assert odom is not None
            return self.map_from_odom.compose(odom), ""

    def stale(self, now_steady_s: float, timeout_s: float) -> str:
        with self._lock:
            if self._odom_arrival is None:
                return f"no {self.odom_name}"
            if self.map_from_odom is None:
                return f"no {self.amcl_name}"
            age = now_steady_s - self._odom_arrival
            return f"no {self.odom_name} for {age:.2f} s" if age > timeout_s else ""


def _finite(pose: Pose2D, t: float) -> bool:
    return all(math.isfinite(v) for v in (*pose.as_tuple(), t))


def subscribe_amcl_odom(
    node: Any,
    source: AmclOdomPose,
    map_frame: str,
    now_steady: Callable[[], float],
    warn: Callable[[str], None],
) -> list[Any]:
    """Subscribe ``node`` to ``amcl_pose`` and ``odom`` (relative names, remappable) feeding
    ``source``; returns the subscriptions.

    QoS: amcl_pose reliable + transient local, as Nav2's amcl publishes it (the last pose
    arrives even when amcl last updated before this node started); odom best effort, which
    matches any publisher, and depth 1: the executor takes one message per subscription and
    turn, so a deeper queue of a 50 Hz odometry would fall ever further behind the camera."""
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from nav_msgs.msg import Odometry
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from ..app.rosmsg import pose2d_from_pose
    from .messages import seconds

    amcl_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    odom_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)

    def on_amcl(msg: Any) -> None:
        frame = msg.header.frame_id.lstrip("/")
        if frame and frame != map_frame:
            warn(f"ignoring {source.amcl_name}: frame {frame!r}, expected {map_frame!r} (parameter map_frame)")
            return
        source.on_amcl(seconds(msg.header.stamp), pose2d_from_pose(msg.pose.pose), now_steady())

    def on_odom(msg: Any) -> None:
        source.on_odom(seconds(msg.header.stamp), pose2d_from_pose(msg.pose.pose), now_steady())

    return [
        node.create_subscription(PoseWithCovarianceStamped, "amcl_pose", on_amcl, amcl_qos),
        node.create_subscription(Odometry, "odom", on_odom, odom_qos),
    ]
