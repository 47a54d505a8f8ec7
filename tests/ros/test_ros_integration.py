"""End to end on a real ROS master: ``vborders ros sim`` is the robot, ``vborders ros teach`` the
teaching node, each its own process; this test is a third node that watches the topics and calls
the services.

Without rospy the test is skipped (with the reason shown); with CI=true a missing ROS fails it.
The master and this process's node are shared by the ROS tests (``conftest.py``).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from ros_harness import SHORT_S, TEACHING_S, logs, require_ros, spawn, stop, wait_registered, wait_until

pytestmark = [pytest.mark.ros, pytest.mark.slow]

# The scenario: a 6.8 m border around a 2 m x 1.4 m keep-off area in the built-in lab; a brisk
# teacher keeps it short (about 65 s of simulated time).
SCENARIO = {
    "name": "ros_integration",
    "map": "lab",
    "border": [[1.6, 1.0], [3.6, 1.0], [3.6, 2.4], [1.6, 2.4]],
    "keep_off": "inside",
    "start_pose": [1.0, 0.8, 0.0],
    "seed": 3,
    "teacher": {"speed_m_s": 0.3},
}
# (start, duration) of a camera stall in the first trial, simulated seconds: while recording.
DROPOUT = (20.0, 1.5)


class Watcher:
    """This test's own node: collects what the two processes publish."""

    def __init__(self) -> None:
        import rospy
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import OccupancyGrid as GridMsg
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import String

        from virtual_borders.ros.convert import grid_from_msg

        self.lock = threading.Lock()
        self.posteriors: list[Any] = []
        self.grids: dict[str, Any] = {}
        self.states: list[str] = []
        self.outcomes: list[str] = []
        self.teacher: list[str] = []
        self.cmd: tuple[float, float] | None = None
        self.cmds: list[tuple[float, float, float]] = []  # (ROS time, v, omega)
        self.clock = 0.0

        def keep(topic: str) -> Callable[[Any], None]:
            def cb(msg: Any) -> None:
                grid = grid_from_msg(msg)
                with self.lock:
                    self.grids[topic] = grid
                    if topic == "/virtual_borders/map":
                        self.posteriors.append(grid)

            return cb

        def append(target: list[str]) -> Callable[[Any], None]:
            def cb(msg: Any) -> None:
                with self.lock:
                    target.append(msg.data)

            return cb

        def on_cmd(msg: Any) -> None:
            with self.lock:
                self.cmd = (msg.linear.x, msg.angular.z)
                self.cmds.append((self.clock, msg.linear.x, msg.angular.z))

        def on_clock(msg: Any) -> None:
            self.clock = msg.clock.to_sec()

        grids = ("/virtual_borders/map", "/virtual_borders/keepout_mask", "/map", "/virtual_borders_sim/ground_truth")
        self.subs = [rospy.Subscriber(t, GridMsg, keep(t), queue_size=5) for t in grids]
        self.subs += [
            rospy.Subscriber("/virtual_borders/state", String, append(self.states), queue_size=50),
            rospy.Subscriber("/virtual_borders/outcome", String, append(self.outcomes), queue_size=50),
            rospy.Subscriber("/virtual_borders_sim/teacher", String, append(self.teacher), queue_size=50),
            rospy.Subscriber("/cmd_vel", Twist, on_cmd, queue_size=50),
            rospy.Subscriber("/clock", Clock, on_clock, queue_size=1),
        ]

    def close(self) -> None:
        for s in self.subs:
            s.unregister()

    def state(self) -> str:
        with self.lock:
            return self.states[-1] if self.states else ""


def call(name: str) -> Any:
    import rospy
    from std_srvs.srv import Trigger

    rospy.wait_for_service(name, timeout=SHORT_S)
    return rospy.ServiceProxy(name, Trigger)()


def test_teach_undo_cancel_through_ros(ros_env: dict[str, str], tmp_path: Path) -> None:
    import rosgraph

    from virtual_borders.app.simbridge import STAMP_OFFSET_S
    from virtual_borders.core.metrics import iou
    from virtual_borders.io.mapfile import load_map

    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(yaml.safe_dump(SCENARIO))
    out_yaml = tmp_path / "out" / "taught.yaml"
    # The bridge owns the clock: every node follows /clock, set before any node starts.
    rosgraph.Master("/vb_test", master_uri=ros_env["ROS_MASTER_URI"]).setParam("/use_sim_time", True)
    watcher = Watcher()

    vborders = [sys.executable, "-m", "virtual_borders.cli"]
    procs: dict[str, subprocess.Popen[bytes]] = {}
    try:
        procs["teach"] = spawn(
            "teach",
            [*vborders, "ros", "teach", "_camera_frame:=camera_optical_frame", f"_output_yaml:={out_yaml}"],
            ros_env,
            tmp_path,
        )
        wait_registered(ros_env, "/virtual_borders/frame_done", procs)
        procs["sim"] = spawn(
            "sim",
            [*vborders, "ros", "sim", str(scenario), "--lockstep", f"--camera-dropout={DROPOUT[0]}:{DROPOUT[1]}"],
            ros_env,
            tmp_path,
        )

        # 1. A whole teaching: the published posterior matches the ground truth.
        wait_until("the first teaching to end", lambda: bool(watcher.outcomes), TEACHING_S, procs)
        assert watcher.outcomes[0].startswith("done b1"), watcher.outcomes
        wait_until("the posterior with the border", lambda: len(watcher.posteriors) >= 2, SHORT_S, procs)
        # The mask is published right after the posterior; its message may arrive a little later.
        wait_until(
            "the mask with the border",
            lambda: "/virtual_borders/keepout_mask" in watcher.grids
            and bool((watcher.grids["/virtual_borders/keepout_mask"].data == 100).any()),
            SHORT_S,
            procs,
        )
        with watcher.lock:
            prior = watcher.grids["/map"]
            truth = watcher.grids["/virtual_borders_sim/ground_truth"]
            posterior = watcher.posteriors[-1]
            mask = watcher.grids["/virtual_borders/keepout_mask"]
            states = list(watcher.states)
        assert watcher.posteriors[0] == prior  # before any border: the prior itself
        score = iou(posterior, truth, exclude=prior)
        print(f"IoU of the posterior against the ground truth: {score:.3f}")
        assert score >= 0.9, f"IoU {score:.3f} of the posterior against the ground truth\n{logs(procs)}"
        assert mask.same_geometry(prior)
        assert set(mask.data.ravel().tolist()) == {0, 100}
        for s in ("idle", "start", "record", "keep_off"):
            assert s in states, states

        # The camera stalled while recording: the node stopped the robot (a zero Twist within the
        # stall, after moving before it) and the teaching went on once frames came back.
        start, end = DROPOUT[0] + STAMP_OFFSET_S, DROPOUT[0] + DROPOUT[1] + STAMP_OFFSET_S
        with watcher.lock:
            before = [c for c in watcher.cmds if start - 2.0 <= c[0] < start]
            during = [c for c in watcher.cmds if start <= c[0] <= end + 0.2]
        assert any(c[1] != 0.0 for c in before), before
        assert any(c[1] == 0.0 and c[2] == 0.0 for c in during), during
        assert "stopping the robot: no camera image" in procs["teach"].log_path.read_text()  # type: ignore[attr-defined]

        # 2. rostopic sees the node's topics.
        listed = subprocess.run(
            ["rostopic", "list"], env=ros_env, capture_output=True, text=True, timeout=SHORT_S, check=True
        ).stdout.split()
        for topic in (
            "/cmd_vel", "/camera/image_raw", "/camera/camera_info", "/tf", "/odom", "/map", "/clock",
            "/virtual_borders/map", "/virtual_borders/keepout_mask", "/virtual_borders/state",
            "/virtual_borders/markers", "/virtual_borders_sim/ground_truth",
        ):
            assert topic in listed, (topic, listed)

        # 3. ~save writes the posterior and its registry.
        saved = call("/virtual_borders/save")
        assert saved.success, saved.message
        assert load_map(out_yaml) == posterior
        assert (tmp_path / "out" / "taught.borders.json").exists()

        # 4. ~undo removes the border: the posterior is the prior again; nothing left to undo.
        n = len(watcher.posteriors)
        undone = call("/virtual_borders/undo")
        assert undone.success, undone.message
        wait_until("the posterior after undo", lambda: len(watcher.posteriors) > n, SHORT_S, procs)
        assert watcher.posteriors[-1] == prior
        again = call("/virtual_borders/undo")
        assert not again.success and "no border" in again.message

        # 5. ~cancel during a recording: the robot stops and no posterior is published.
        assert not call("/virtual_borders/cancel").success  # idle: nothing to cancel
        restarted = call("/virtual_borders_sim/restart")
        assert restarted.success
        wait_until("recording in the second trial", lambda: watcher.state() == "record", TEACHING_S, procs)
        n = len(watcher.posteriors)
        cancelled = call("/virtual_borders/cancel")
        assert cancelled.success, cancelled.message
        wait_until("idle after cancel", lambda: watcher.state() == "idle", SHORT_S, procs)
        wait_until("the cancel outcome", lambda: any(o.startswith("cancelled") for o in watcher.outcomes),
                   SHORT_S, procs)
        t_cancel = watcher.clock
        # Let a few simulated seconds pass with the teacher still showing blue.
        wait_until("3 simulated seconds", lambda: watcher.clock > t_cancel + 3.0, SHORT_S, procs)
        assert len(watcher.posteriors) == n, "a cancelled teaching published a posterior"
        assert watcher.cmd == (0.0, 0.0)
        assert watcher.state() == "idle"
    finally:
        watcher.close()
        for proc in procs.values():
            stop(proc)


def test_launch_files_resolve(tmp_path: Path) -> None:
    """roslaunch finds the package, its node scripts and both launch files (no master needed)."""
    require_ros()
    if shutil.which("roslaunch") is None:
        pytest.skip("roslaunch is not installed (python3-roslaunch)")
    from virtual_borders import ros

    pkg = Path(ros.__file__).resolve().parent
    env = dict(os.environ, ROS_PACKAGE_PATH=str(pkg), ROS_HOME=str(tmp_path / "ros_home"))

    def args_of(node: str, launch: str, *extra: str) -> str:
        done = subprocess.run(
            ["roslaunch", "--args", node, "virtual_borders", launch, *extra],
            env=env, capture_output=True, text=True, timeout=SHORT_S,
        )
        assert done.returncode == 0, done.stderr
        return done.stdout

    teach = args_of("/virtual_borders", "teach.launch.xml")
    assert str(pkg / "scripts" / "teach") in teach
    assert "camera/image_raw:=/camera/rgb/image_raw" in teach and "cmd_vel:=/cmd_vel_mux/input/teleop" in teach
    sim = args_of("/virtual_borders_sim", "sim.launch.xml", "scenario:=/x/s.yaml")
    assert str(pkg / "scripts" / "sim") in sim and "/x/s.yaml --lockstep" in sim
    for script in ("teach", "sim"):
        assert os.access(pkg / "scripts" / script, os.X_OK)
