"""The ROS 1 node under faults, on a real rosmaster: the simulator killed under sim time, a tf
jump while recording, a namespaced pair of nodes, leftover and bad parameters, bad grids and
images, ``~remove``, ``~outcome`` on undo, and the scenario's time limit in ``ros sim``.

The master is shared (``conftest.py``), cleaned of parameters before each test; the processes
are ``vborders ros teach`` / ``ros sim`` / ``roslaunch``, this test is one more node.
Without ROS 1 the tests are skipped; with CI=true a missing ROS fails them.
"""

from __future__ import annotations

import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from ros_harness import SHORT_S, STARTUP_S, TEACHING_S, logs, spawn, stop, wait_registered, wait_until
from test_ros_integration import SCENARIO, call

pytestmark = [pytest.mark.ros, pytest.mark.slow]

VBORDERS = [sys.executable, "-m", "virtual_borders.cli"]


class Topics:
    """This test's node: what the teaching node publishes, with steady-clock arrival times."""

    def __init__(self, ns: str = "") -> None:
        import rospy
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import OccupancyGrid as GridMsg
        from std_msgs.msg import String

        self.lock = threading.Lock()
        self.states: list[str] = []
        self.outcomes: list[str] = []
        self.cmds: list[tuple[float, float, float]] = []  # (time.monotonic(), v, omega)
        self.maps = 0

        def append(target: list[str]) -> Callable[[Any], None]:
            def cb(msg: Any) -> None:
                with self.lock:
                    target.append(msg.data)

            return cb

        def on_cmd(msg: Any) -> None:
            with self.lock:
                self.cmds.append((time.monotonic(), msg.linear.x, msg.angular.z))

        def on_map(_msg: Any) -> None:
            with self.lock:
                self.maps += 1

        self.subs = [
            rospy.Subscriber(f"{ns}/virtual_borders/state", String, append(self.states), queue_size=50),
            rospy.Subscriber(f"{ns}/virtual_borders/outcome", String, append(self.outcomes), queue_size=50),
            rospy.Subscriber(f"{ns}/cmd_vel", Twist, on_cmd, queue_size=200, tcp_nodelay=True),
            rospy.Subscriber(f"{ns}/virtual_borders/map", GridMsg, on_map, queue_size=5),
        ]

    def state(self) -> str:
        with self.lock:
            return self.states[-1] if self.states else ""

    def moving(self) -> bool:
        with self.lock:
            return bool(self.cmds) and self.cmds[-1][1] != 0.0

    def close(self) -> None:
        for s in self.subs:
            s.unregister()


@pytest.fixture
def graph(ros_env: dict[str, str]) -> dict[str, str]:
    """The shared master (conftest.py), this process one node on it."""
    return ros_env


def master(env: dict[str, str]) -> Any:
    import rosgraph

    return rosgraph.Master("/vb_test", master_uri=env["ROS_MASTER_URI"])


def scenario_file(tmp_path: Path, **overrides: Any) -> Path:
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump({**SCENARIO, **overrides}))
    return path


def log_of(proc: subprocess.Popen[bytes]) -> str:
    return Path(proc.log_path).read_text(errors="replace")  # type: ignore[attr-defined]


def start_teaching(
    env: dict[str, str], tmp_path: Path, topics: Topics, sim_args: tuple[str, ...] = ()
) -> dict[str, subprocess.Popen[bytes]]:
    """Teach node + lock-step simulator under /use_sim_time; returns once the robot records and moves."""
    master(env).setParam("/use_sim_time", True)
    procs = {"teach": spawn("teach", [*VBORDERS, "ros", "teach", "_camera_frame:=camera_optical_frame"], env, tmp_path)}
    wait_registered(env, "/virtual_borders/frame_done", procs)
    procs["sim"] = spawn("sim", [*VBORDERS, "ros", "sim", str(scenario_file(tmp_path)), "--lockstep", *sim_args],
                         env, tmp_path)
    wait_until("recording", lambda: topics.state() == "record" and topics.moving(), TEACHING_S, procs)
    return procs


# ---------------------------------------------------------------------------------------------
# 1. The robot stops whatever the clock does.


def test_zero_twist_within_half_a_second_after_the_simulator_is_killed_under_sim_time(
    graph: dict[str, str], tmp_path: Path
) -> None:
    topics = Topics()
    procs: dict[str, subprocess.Popen[bytes]] = {}
    try:
        procs = start_teaching(graph, tmp_path, topics)
        # A moment into the recording, the robot driving: kill the simulator (and with it /clock).
        time.sleep(1.0)
        assert topics.moving()
        killed = time.monotonic()
        procs["sim"].kill()
        procs["sim"].wait(timeout=SHORT_S)
        alive = {"teach": procs["teach"]}

        def zero_after_kill() -> bool:
            with topics.lock:
                return any(t > killed and v == 0.0 and w == 0.0 for t, v, w in topics.cmds)

        wait_until("a zero Twist after the kill", zero_after_kill, SHORT_S, alive)
        with topics.lock:
            first_zero = min(t for t, v, w in topics.cmds if t > killed and v == 0.0 and w == 0.0)
            moving_after = [t - killed for t, v, _w in topics.cmds if t > first_zero and v != 0.0]
        latency = first_zero - killed
        print(f"kill -> zero Twist: {latency * 1000:.0f} ms of wall time (stale_timeout 0.4 s)")
        assert latency <= 0.5, f"zero Twist {latency:.3f} s after the kill\n{logs(procs)}"
        assert not moving_after, moving_after  # and nothing but zeros since

        # /use_sim_time without /clock is reported, in the log and on ~state.
        wait_until("~state to report the missing /clock", lambda: topics.state() == "record (no /clock)",
                   SHORT_S, alive)
        assert "no /clock" in log_of(procs["teach"])
    finally:
        topics.close()
        for proc in procs.values():
            stop(proc)


def test_the_robot_stops_on_shutdown(graph: dict[str, str], tmp_path: Path) -> None:
    topics = Topics()
    procs: dict[str, subprocess.Popen[bytes]] = {}
    try:
        procs = start_teaching(graph, tmp_path, topics)
        time.sleep(0.5)
        assert topics.moving()
        # Freeze the simulator so that the only Twist after SIGTERM can come from the shutdown.
        procs["sim"].send_signal(signal.SIGSTOP)
        terminated = time.monotonic()
        procs["teach"].send_signal(signal.SIGTERM)
        procs["teach"].wait(timeout=SHORT_S)
        time.sleep(0.3)
        with topics.lock:
            after = [(v, w) for t, v, w in topics.cmds if t > terminated]
        assert after and after[-1] == (0.0, 0.0), (after, logs(procs))
    finally:
        topics.close()
        if "sim" in procs:
            procs["sim"].send_signal(signal.SIGCONT)
        for proc in procs.values():
            stop(proc)


def test_use_sim_time_without_clock_is_reported(graph: dict[str, str], tmp_path: Path) -> None:
    """A /use_sim_time left over from ``ros sim``, and no simulator: said in the log and on ~state."""
    master(graph).setParam("/use_sim_time", True)
    topics = Topics()
    teach = spawn("teach", [*VBORDERS, "ros", "teach"], graph, tmp_path)
    try:
        wait_until("~state to report it", lambda: topics.state() == "waiting (no /clock)", STARTUP_S, {"teach": teach})
        assert "/use_sim_time is true: no /clock: no /clock message in" in log_of(teach)
    finally:
        topics.close()
        stop(teach)


def _session_has_jump_guard() -> bool:
    """Whether teaching/session.py has the pose-jump guard (it ends a teaching as
    ``failed: localization jumped …``); it is added there, not in the ROS node."""
    from virtual_borders.teaching import session

    return "localization jumped" in Path(session.__file__).read_text()


# ---------------------------------------------------------------------------------------------
# 2. A tf jump while recording never becomes a border.


@pytest.mark.xfail(not _session_has_jump_guard(), strict=True, reason="needs the session's pose-jump guard")
def test_a_two_metre_tf_jump_while_recording_fails_the_teaching(graph: dict[str, str], tmp_path: Path) -> None:
    topics = Topics()
    procs: dict[str, subprocess.Popen[bytes]] = {}
    try:
        # Recording starts at about 10 s of trial time; map -> odom jumps 2 m at 25 s, for good.
        procs = start_teaching(graph, tmp_path, topics, sim_args=("--localization-jump=25:2.0",))
        maps = topics.maps
        wait_until("the teaching to end", lambda: bool(topics.outcomes), TEACHING_S, procs)
        outcome = topics.outcomes[0]
        assert outcome.startswith("failed") and "localization jumped" in outcome, (outcome, logs(procs))
        time.sleep(1.0)
        assert topics.maps == maps, "a failed teaching published a posterior"
    finally:
        topics.close()
        for proc in procs.values():
            stop(proc)


# ---------------------------------------------------------------------------------------------
# 3. Namespaces, launch files and parameters.


def test_a_namespaced_pair_runs_in_lock_step(graph: dict[str, str], tmp_path: Path) -> None:
    topics = Topics(ns="/robot1")
    env = dict(graph, ROS_NAMESPACE="robot1")
    master(graph).setParam("/use_sim_time", True)
    procs = {"teach": spawn("teach", [*VBORDERS, "ros", "teach", "_camera_frame:=camera_optical_frame"], env, tmp_path)}
    wait_registered(graph, "/robot1/virtual_borders/frame_done", procs)
    procs["sim"] = spawn("sim", [*VBORDERS, "ros", "sim", str(scenario_file(tmp_path)), "--lockstep"], env, tmp_path)
    try:
        # The bridge waits up to 60 s for the node's frame_done before it gives up on lock-step.
        wait_until("/robot1 recording", lambda: topics.state() == "record", 40.0, procs)
        assert "no teaching node" not in log_of(procs["sim"])
    finally:
        topics.close()
        for proc in procs.values():
            stop(proc)


def _roslaunch_env(env: dict[str, str]) -> dict[str, str]:
    from virtual_borders import ros

    pkg = Path(ros.__file__).resolve().parent
    return dict(env, ROS_PACKAGE_PATH=str(pkg), VBORDERS=str(Path(sys.executable).parent / "vborders"))


def test_sim_launch_ignores_parameters_left_by_an_earlier_run(graph: dict[str, str], tmp_path: Path) -> None:
    if shutil.which("roslaunch") is None or not (Path(sys.executable).parent / "vborders").exists():
        pytest.skip("needs roslaunch and the venv's vborders script")
    m = master(graph)
    # What teach.launch.xml leaves behind, and a bad value from a command line.
    m.setParam("/virtual_borders/base_frame", "base_footprint")
    m.setParam("/virtual_borders/rate", 0)
    topics = Topics()
    launch = spawn("roslaunch", ["roslaunch", "virtual_borders", "sim.launch.xml",
                                 f"scenario:={scenario_file(tmp_path)}"], _roslaunch_env(graph), tmp_path)
    procs = {"roslaunch": launch}
    try:
        wait_until("recording", lambda: topics.state() == "record", TEACHING_S, procs)
        # The effective parameters are on the server, defaults included.
        assert m.getParam("/virtual_borders/rate") == 20.0
        assert m.getParam("/virtual_borders/base_frame") == "base_link"
        assert m.getParam("/virtual_borders/stale_timeout") == 0.4
    finally:
        topics.close()
        stop(launch, signal.SIGINT)


def run_cli(env: dict[str, str], *args: str, timeout: float = STARTUP_S) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*VBORDERS, "ros", *args], env=env, capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL)


def test_a_bad_parameter_does_not_break_the_next_start(graph: dict[str, str], tmp_path: Path) -> None:
    bad = run_cli(graph, "teach", "_rate:=0")
    assert bad.returncode == 2, bad.stderr
    assert bad.stderr.strip().splitlines()[-1] == "error: parameter ~rate: expected a number > 0, got 0"
    m = master(graph)
    assert not m.hasParam("/virtual_borders/rate")  # the run removed what it set

    # Unwritable output folder with auto_save: one line, exit 2, before any work.
    out = run_cli(graph, "teach", "_output_yaml:=/proc/vb_no_such/taught.yaml", "_auto_save:=true")
    assert out.returncode == 2, out.stderr
    last = out.stderr.strip().splitlines()[-1]
    assert last.startswith("error: parameter ~output_yaml: cannot write /proc/vb_no_such/taught.yaml"), out.stderr

    # The next start with defaults comes up and shows its effective parameters.
    topics = Topics()
    teach = spawn("teach", [*VBORDERS, "ros", "teach"], graph, tmp_path)
    try:
        wait_until("the node", lambda: topics.state() == "waiting", STARTUP_S, {"teach": teach})
        assert m.getParam("/virtual_borders/rate") == 20.0
        assert m.getParam("/virtual_borders/map_frame") == "map"
        assert m.getParam("/virtual_borders/auto_save") is False
    finally:
        topics.close()
        stop(teach)
    assert not m.hasParam("/virtual_borders/rate")


# ---------------------------------------------------------------------------------------------
# 4. Bad grids and images; warnings per kind.


def _camera_info() -> Any:
    from sensor_msgs.msg import CameraInfo

    from virtual_borders.core.camera import CameraIntrinsics
    from virtual_borders.ros.convert import fill_camera_info

    return fill_camera_info(CameraInfo(), CameraIntrinsics(), "camera", _now())


def _now() -> Any:
    import rospy

    return rospy.Time.from_sec(time.time())


def test_grid_values_outside_minus_one_to_100_are_refused(graph: dict[str, str], tmp_path: Path) -> None:
    import rospy
    from nav_msgs.msg import OccupancyGrid as GridMsg

    from virtual_borders.core.geometry import Pose2D
    from virtual_borders.core.grid import OccupancyGrid
    from virtual_borders.ros.convert import fill_grid_msg

    topics = Topics()
    teach = spawn("teach", [*VBORDERS, "ros", "teach"], graph, tmp_path)
    procs = {"teach": teach}
    map_pub = rospy.Publisher("/map", GridMsg, queue_size=1, latch=True)
    try:
        wait_until("the node", lambda: topics.state() == "waiting", STARTUP_S, procs)
        wait_until("the node to subscribe", lambda: map_pub.get_num_connections() > 0, SHORT_S, procs)
        grid = OccupancyGrid.filled(20, 10, 0.05, origin=Pose2D(0.0, 0.0, 0.0))
        msg = fill_grid_msg(GridMsg(), grid, "map", _now())
        data = list(msg.data)
        data[3 * 20 + 7] = 120
        msg.data = data
        map_pub.publish(msg)
        expected = "ignoring the prior map: occupancy grid data: expected values -1..100, got 1 cell(s) outside, " \
                   "first 120 at row 3 column 7"
        wait_until("the refusal", lambda: expected in log_of(teach), SHORT_S, procs)
        assert log_of(teach).count("ignoring the prior map") == 1
        time.sleep(0.5)
        assert topics.maps == 0  # no posterior from a bad prior
    finally:
        map_pub.unregister()
        topics.close()
        stop(teach)


def test_two_different_image_errors_are_both_shown(graph: dict[str, str], tmp_path: Path) -> None:
    import rospy
    from sensor_msgs.msg import CameraInfo, Image

    from virtual_borders.core.camera import CameraIntrinsics

    topics = Topics()
    teach = spawn("teach", [*VBORDERS, "ros", "teach"], graph, tmp_path)
    procs = {"teach": teach}
    info_pub = rospy.Publisher("/camera/camera_info", CameraInfo, queue_size=1, latch=True)
    image_pub = rospy.Publisher("/camera/image_raw", Image, queue_size=5)
    try:
        wait_until("the node", lambda: topics.state() == "waiting", STARTUP_S, procs)
        wait_until("the node to subscribe", lambda: image_pub.get_num_connections() > 0, SHORT_S, procs)
        info_pub.publish(_camera_info())
        # Two errors of the same image check, one right after the other: each is shown once.
        cam = CameraIntrinsics()
        bad_encoding = Image(height=cam.height, width=cam.width, encoding="bgr16", step=cam.width * 6,
                             data=bytes(cam.width * cam.height * 6))
        bad_step = Image(height=cam.height, width=cam.width, encoding="mono8", step=cam.width - 1,
                         data=bytes(cam.width * cam.height))
        for image in (bad_encoding, bad_encoding, bad_step, bad_step):
            image.header.stamp = _now()
            image_pub.publish(image)
            time.sleep(0.2)
        wait_until("the second error", lambda: "dropping frames: image step" in log_of(teach), SHORT_S, procs)
        text = log_of(teach)
        assert text.count("dropping frames: image encoding") == 1
        assert text.count("dropping frames: image step") == 1
    finally:
        for pub in (info_pub, image_pub):
            pub.unregister()
        topics.close()
        stop(teach)


# ---------------------------------------------------------------------------------------------
# 5. ~remove and ~outcome on undo.


def test_remove_by_id_and_outcome_on_undo(graph: dict[str, str], tmp_path: Path) -> None:
    import rospy
    from sensor_msgs.msg import CameraInfo
    from std_msgs.msg import String

    from virtual_borders.core.border import Border
    from virtual_borders.core.geometry import Pose2D
    from virtual_borders.core.grid import OccupancyGrid
    from virtual_borders.io.mapfile import save_map
    from virtual_borders.io.registry import Registry, load_registry, registry_path_for, save_registry

    prior_yaml = save_map(OccupancyGrid.filled(60, 60, 0.05, origin=Pose2D(0.0, 0.0, 0.0)), tmp_path / "prior.yaml")
    out_yaml = tmp_path / "out" / "taught.yaml"
    out_yaml.parent.mkdir()
    registry = Registry(prior=prior_yaml)
    for x0 in (0.5, 1.8):
        square = np.array([[x0, 0.5], [x0 + 0.6, 0.5], [x0 + 0.6, 1.1], [x0, 1.1]])
        registry = registry.add(Border(square, np.array([x0 + 0.3, 0.8])))
    save_registry(registry, registry_path_for(out_yaml))

    topics = Topics()
    teach = spawn("teach", [*VBORDERS, "ros", "teach", f"_prior_map_yaml:={prior_yaml}", f"_output_yaml:={out_yaml}",
                            "_resume:=true", "_auto_save:=true"], graph, tmp_path)
    procs = {"teach": teach}
    info_pub = rospy.Publisher("/camera/camera_info", CameraInfo, queue_size=1, latch=True)
    remove_pub = rospy.Publisher("/virtual_borders/remove", String, queue_size=5)
    try:
        info_pub.publish(_camera_info())
        wait_until("the node to be ready", lambda: topics.state() == "idle", STARTUP_S, procs)
        wait_until("the node to subscribe ~remove", lambda: remove_pub.get_num_connections() > 0, SHORT_S, procs)
        maps = topics.maps
        remove_pub.publish(String(data="b1"))
        wait_until("the outcome of ~remove", lambda: bool(topics.outcomes), SHORT_S, procs)
        assert topics.outcomes[-1] == "removed b1: by ~remove, 1 border left"
        wait_until("the posterior without b1", lambda: topics.maps > maps, SHORT_S, procs)
        assert load_registry(registry_path_for(out_yaml)).ids() == ["b2"]  # auto_save

        remove_pub.publish(String(data="b7"))  # unknown: refused in the log, nothing changes
        wait_until("the refusal", lambda: "no border with id 'b7'" in log_of(teach), SHORT_S, procs)
        assert len(topics.outcomes) == 1

        undone = call("/virtual_borders/undo")
        assert undone.success, undone.message
        wait_until("the outcome of ~undo", lambda: len(topics.outcomes) == 2, SHORT_S, procs)
        assert topics.outcomes[-1] == "removed b2: by ~undo, 0 borders left"
        assert load_registry(registry_path_for(out_yaml)).ids() == []
    finally:
        for pub in (info_pub, remove_pub):
            pub.unregister()
        topics.close()
        stop(teach)


# ---------------------------------------------------------------------------------------------
# 6. ros sim honours the scenario's time limit.


def test_ros_sim_stops_at_the_scenarios_time_limit(graph: dict[str, str], tmp_path: Path) -> None:
    scenario = scenario_file(tmp_path, time_limit_s=3.0)
    started = time.monotonic()
    done = run_cli(graph, "sim", str(scenario), "--speed", "4", timeout=TEACHING_S)
    assert done.returncode == 1, done.stderr
    assert "trial 0 failed: time limit of 3 s reached" in done.stdout + done.stderr
    assert time.monotonic() - started < TEACHING_S


def test_every_node_of_both_launch_files_clears_its_private_parameters() -> None:
    """sim.launch.xml is run above; teach.launch.xml needs a robot, so its node tags are read."""
    import xml.etree.ElementTree as ET

    from virtual_borders import ros

    pkg = Path(ros.__file__).resolve().parent
    for launch in ("teach.launch.xml", "sim.launch.xml"):
        nodes = list(ET.parse(pkg / launch).getroot().iter("node"))
        assert nodes and all(n.get("clear_params") == "true" for n in nodes), launch
