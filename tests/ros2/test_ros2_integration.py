"""End to end over Fast DDS: ``vborders ros2 sim --lockstep`` is the robot, ``vborders ros2 teach``
the teaching node, each its own process, on a private domain with localhost-only discovery; this
test is a third participant (an rclpy node) that watches the topics and calls the services.

One run, in order: a teaching (posterior IoU against the ground truth, a late subscriber gets the
mask and the posterior), save; a second trial cancelled while recording; a third teaching, undo
(removes it), remove the first by id; a fourth trial with the simulator killed while recording
(a zero twist within 0.5 s of wall time); shutting the node down.
"""

from __future__ import annotations

import signal
import subprocess
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from ros2_helpers import scenario_file, vborders_argv

pytestmark = [pytest.mark.slow]

# A 6.8 m border around a 2 m x 1.4 m keep-off area in the built-in lab; a brisk teacher keeps
# it short (about 65 s of simulated time).
SCENARIO = {
    "name": "ros2_integration",
    "map": "lab",
    "border": [[1.6, 1.0], [3.6, 1.0], [3.6, 2.4], [1.6, 2.4]],
    "keep_off": "inside",
    "start_pose": [1.0, 0.8, 0.0],
    "seed": 3,
    "teacher": {"speed_m_s": 0.3},
}
# Wall-clock bounds of the waits (s): generous, the machine may be shared.
STARTUP_S = 60.0
TEACHING_S = 240.0
SHORT_S = 20.0
# The watchdog's promise: a zero twist within this much wall time after the inputs stop.
STOP_WITHIN_S = 0.5


def spawn(name: str, argv: list[str], env: dict[str, str], log_dir: Path) -> subprocess.Popen[bytes]:
    log = (log_dir / f"{name}.log").open("wb")
    return subprocess.Popen(argv, env=env, stdout=log, stderr=subprocess.STDOUT)


def stop(proc: subprocess.Popen[bytes], sig: int = signal.SIGINT) -> None:
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def logs(log_dir: Path) -> str:
    out = []
    for f in sorted(log_dir.glob("*.log")):
        lines = f.read_text(errors="replace").splitlines()
        out.append(f"--- {f.name} (last 30 lines)\n" + "\n".join(lines[-30:]))
    return "\n".join(out)


class Client:
    """The test's rclpy node: keeps what the teaching node publishes, calls its services."""

    def __init__(self, ctx: Any, log_dir: Path) -> None:
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import OccupancyGrid as GridMsg
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from std_msgs.msg import String
        from std_srvs.srv import Trigger

        from virtual_borders.ros2.node import latched_qos

        self.ctx = ctx
        self.log_dir = log_dir
        self.node = Node("vborders_test_client", context=ctx)
        self.lock = threading.Lock()
        self.states: list[str] = []
        self.outcomes: list[str] = []
        self.removed: list[str] = []
        self.twists: list[tuple[float, float, float]] = []  # (steady arrival, v, omega)
        self.truth: Any = None
        self.prior: Any = None
        n = self.node

        def keep(target: list[Any]) -> Callable[[Any], None]:
            def cb(msg: Any) -> None:
                with self.lock:
                    target.append(msg.data)

            return cb

        def on_twist(msg: Any) -> None:
            with self.lock:
                self.twists.append((time.monotonic(), msg.linear.x, msg.angular.z))

        def on_truth(msg: Any) -> None:
            self.truth = msg

        def on_prior(msg: Any) -> None:
            self.prior = msg

        self.subs = [
            n.create_subscription(String, "/virtual_borders/state", keep(self.states), latched_qos(10)),
            n.create_subscription(String, "/virtual_borders/outcome", keep(self.outcomes), latched_qos(10)),
            n.create_subscription(String, "/virtual_borders/remove_result", keep(self.removed), 10),
            n.create_subscription(Twist, "/cmd_vel", on_twist, 50),
            n.create_subscription(GridMsg, "/virtual_borders_sim/ground_truth", on_truth, latched_qos()),
            n.create_subscription(GridMsg, "/map", on_prior, latched_qos()),
        ]
        self.remove_pub = n.create_publisher(String, "/virtual_borders/remove", 10)
        self.clients = {
            name: n.create_client(Trigger, path)
            for name, path in (
                ("cancel", "/virtual_borders/cancel"),
                ("undo", "/virtual_borders/undo"),
                ("save", "/virtual_borders/save"),
                ("restart", "/virtual_borders_sim/restart"),
            )
        }
        self.executor = SingleThreadedExecutor(context=ctx)
        self.executor.add_node(n)
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self._stop.set()
        self.thread.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()

    def state(self) -> str:
        with self.lock:
            return self.states[-1] if self.states else ""

    def call(self, name: str, timeout_s: float = SHORT_S) -> Any:
        from std_srvs.srv import Trigger

        client = self.clients[name]
        assert client.wait_for_service(timeout_sec=timeout_s), f"service {name} not available"
        future = client.call_async(Trigger.Request())
        deadline = time.monotonic() + timeout_s
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.01)
        assert future.done(), f"service {name}: no answer within {timeout_s} s\n{logs(self.log_dir)}"
        return future.result()

    def latest_grid(self, topic: str, timeout_s: float = SHORT_S) -> Any:
        """A new subscription (a late subscriber) and the grid it receives."""
        from nav_msgs.msg import OccupancyGrid as GridMsg

        from virtual_borders.ros2.node import latched_qos

        got: list[Any] = []
        sub = self.node.create_subscription(GridMsg, topic, got.append, latched_qos())
        try:
            deadline = time.monotonic() + timeout_s
            while not got and time.monotonic() < deadline:
                time.sleep(0.02)
        finally:
            self.node.destroy_subscription(sub)
        assert got, f"no message on {topic} within {timeout_s} s"
        return got[-1]


@pytest.fixture
def client(rclpy_context: Any, tmp_path: Path) -> Iterator[Client]:
    (tmp_path / "logs").mkdir()
    c = Client(rclpy_context, tmp_path / "logs")
    try:
        yield c
    finally:
        c.close()


def wait_until(
    what: str, predicate: Callable[[], bool], timeout_s: float, procs: dict[str, Any], log_dir: Path
) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return
        for name, proc in procs.items():
            if proc.poll() is not None:
                pytest.fail(f"{name} exited ({proc.returncode}) while waiting for {what}\n{logs(log_dir)}")
        time.sleep(0.05)
    pytest.fail(f"timed out after {timeout_s} s waiting for {what}\n{logs(log_dir)}")


def test_teach_cancel_undo_remove_save_and_stop_over_ros2(
    tmp_path: Path, ros2_env: dict[str, str], client: Client
) -> None:
    from virtual_borders.app.rosmsg import grid_from_msg
    from virtual_borders.core.metrics import iou

    log_dir = client.log_dir
    scenario = scenario_file(tmp_path, SCENARIO)
    out = tmp_path / "taught" / "lab_taught.yaml"
    procs = {
        "sim": spawn("sim", [*vborders_argv(), "ros2", "sim", str(scenario), "--lockstep"], ros2_env, log_dir),
        "teach": spawn(
            "teach",
            [*vborders_argv(), "ros2", "teach", "--ros-args", "-p", "use_sim_time:=true",
             "-p", f"output_yaml:={out}"],
            ros2_env,
            log_dir,
        ),
    }

    def outcome_count(n: int) -> Callable[[], bool]:
        return lambda: len(client.outcomes) >= n

    try:
        # 1. A teaching from start to end.
        wait_until("the first teaching's outcome", outcome_count(1), STARTUP_S + TEACHING_S, procs, log_dir)
        assert client.outcomes[-1] == "done b1: border taught", logs(log_dir)
        t_done = time.monotonic()

        # A subscriber started after the teaching gets the mask and the posterior (transient local).
        mask = grid_from_msg(client.latest_grid("/virtual_borders/keepout_mask"))
        posterior = grid_from_msg(client.latest_grid("/virtual_borders/map"))
        print(f"late subscriber: mask and posterior {time.monotonic() - t_done:.2f} s after the outcome")
        wait_until("the ground truth", lambda: client.truth is not None and client.prior is not None,
                   SHORT_S, procs, log_dir)
        truth, prior = grid_from_msg(client.truth), grid_from_msg(client.prior)
        score = iou(posterior, truth, exclude=prior)
        print(f"IoU of the posterior against the ground truth: {score:.3f}")
        assert score >= 0.9, f"IoU {score:.3f}\n{logs(log_dir)}"
        kept = mask.data == 100
        assert kept.any() and set(np.unique(mask.data)) <= {0, 100}
        assert np.array_equal(kept, (posterior.data == 100) & (prior.data != 100))

        # Save writes the bundle.
        saved = client.call("save")
        assert saved.success, saved.message
        assert out.exists() and out.with_name("lab_taught_keepout.yaml").exists()

        # 2. A second trial, cancelled while recording: the map stays as it was.
        assert client.call("restart").success
        wait_until("recording in trial 2", lambda: client.state() == "record", TEACHING_S, procs, log_dir)
        cancelled = client.call("cancel")
        assert cancelled.success, cancelled.message
        wait_until("the cancel outcome", outcome_count(2), SHORT_S, procs, log_dir)
        assert client.outcomes[-1].startswith("cancelled"), client.outcomes
        assert np.array_equal(grid_from_msg(client.latest_grid("/virtual_borders/keepout_mask")).data, mask.data)
        refused = client.call("cancel")
        assert not refused.success and "no teaching to cancel" in refused.message

        # 3. A third trial teaches b2; undo removes it, remove takes b1 by id.
        assert client.call("restart").success
        wait_until("the third trial's outcome", outcome_count(3), TEACHING_S, procs, log_dir)
        assert client.outcomes[-1] == "done b2: border taught", client.outcomes
        undone = client.call("undo")
        assert undone.success and "removed border b2" in undone.message, undone.message
        # The latched outcome no longer announces b2 (before, it stayed "done b2").
        wait_until("the removal on ~/outcome", outcome_count(4), SHORT_S, procs, log_dir)
        assert client.outcomes[-1] == "removed b2: by ~/undo, 1 border left", client.outcomes
        after_undo = grid_from_msg(client.latest_grid("/virtual_borders/keepout_mask"))
        assert np.array_equal(after_undo.data, mask.data)  # b1 alone again
        client.remove_pub.publish(_string("b9"))
        wait_until("the refusal of b9", lambda: len(client.removed) >= 1, SHORT_S, procs, log_dir)
        assert client.removed[-1].startswith("refused"), client.removed
        client.remove_pub.publish(_string("b1"))
        wait_until("the removal of b1", lambda: len(client.removed) >= 2, SHORT_S, procs, log_dir)
        assert client.removed[-1].startswith("ok: removed border b1"), client.removed
        wait_until("b1's removal on ~/outcome", outcome_count(5), SHORT_S, procs, log_dir)
        assert client.outcomes[-1] == "removed b1: by ~/remove, 0 borders left", client.outcomes
        empty = grid_from_msg(client.latest_grid("/virtual_borders/keepout_mask"))
        assert not (empty.data == 100).any()

        # 4. The simulator dies while the robot follows the cube: a zero twist within 0.5 s.
        assert client.call("restart").success
        wait_until("recording in trial 4", lambda: client.state() == "record", TEACHING_S, procs, log_dir)
        time.sleep(0.5)
        killed = time.monotonic()
        procs["sim"].kill()
        procs["sim"].wait()
        wait_until("a zero twist after the kill", lambda: _first_zero_after(client, killed) is not None,
                   5.0, {"teach": procs["teach"]}, log_dir)
        delay = _first_zero_after(client, killed)
        assert delay is not None
        print(f"zero twist {delay * 1000:.0f} ms (wall) after the simulator was killed")
        assert delay <= STOP_WITHIN_S, f"zero twist only {delay:.3f} s after the inputs stopped"

        # Shutting the node down (SIGINT) ends it cleanly.
        teach = procs["teach"]
        teach.send_signal(signal.SIGINT)
        assert teach.wait(timeout=15) == 0, logs(log_dir)
    finally:
        for proc in procs.values():
            stop(proc)


def _string(text: str) -> Any:
    from std_msgs.msg import String

    return String(data=text)


def _last_twist(client: Client) -> tuple[float, float] | None:
    with client.lock:
        return client.twists[-1][1:] if client.twists else None


def _first_zero_after(client: Client, t0: float) -> float | None:
    with client.lock:
        for t, v, w in client.twists:
            if t > t0 and v == 0.0 and w == 0.0:
                return t - t0
    return None


def test_shutdown_during_a_teaching_stops_the_robot(tmp_path: Path, ros2_env: dict[str, str], client: Client) -> None:
    """SIGTERM while the robot follows the cube: the node's last twist is a zero, sent before it exits."""
    log_dir = client.log_dir
    scenario = scenario_file(tmp_path, SCENARIO)
    procs = {
        "sim": spawn("sim", [*vborders_argv(), "ros2", "sim", str(scenario), "--lockstep"], ros2_env, log_dir),
        "teach": spawn("teach", [*vborders_argv(), "ros2", "teach", "--ros-args", "-p", "use_sim_time:=true"],
                       ros2_env, log_dir),
    }
    try:
        wait_until("recording", lambda: client.state() == "record", STARTUP_S + TEACHING_S, procs, log_dir)
        wait_until("the robot following", lambda: _last_twist(client) not in (None, (0.0, 0.0)), SHORT_S,
                   procs, log_dir)
        # While the simulator still runs (no input is stale, the watchdog is quiet): the last
        # twist the node ever sends must be its shutdown zero.
        procs["teach"].send_signal(signal.SIGTERM)
        assert procs["teach"].wait(timeout=15) == 0, logs(log_dir)
        time.sleep(0.5)
        assert _last_twist(client) == (0.0, 0.0), f"last twist {_last_twist(client)}\n{logs(log_dir)}"
    finally:
        for proc in procs.values():
            stop(proc)


@pytest.mark.parametrize(
    ("given", "line"),
    [
        ("stale_timeout:=-1.0", "error: parameter stale_timeout: expected a value in [0.01, 10], got -1.0"),
        # Malformed for rcl itself: rcl's own log line is held back, the refusal stays one line.
        ("rate:=[1,", "error: ROS arguments '--ros-args -p rate:=[1,': failed to initialize rcl: "),
    ],
)
def test_a_bad_parameter_is_refused_with_one_line(ros2_env: dict[str, str], given: str, line: str) -> None:
    proc = subprocess.run(
        [*vborders_argv(), "ros2", "teach", "--ros-args", "-p", given],
        env=ros2_env, capture_output=True, text=True, timeout=60,
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(line), proc.stderr
    assert proc.stdout.strip() == ""


def test_ros2_sim_stops_at_the_scenarios_time_limit(ros2_env: dict[str, str], tmp_path: Path) -> None:
    """As under ROS 1 (one loop serves both): a trial that reaches ``time_limit_s`` ends the
    simulator with exit 1 and says so, rather than simulate a failed trial for good."""
    scenario = scenario_file(tmp_path, {**SCENARIO, "name": "ros2_time_limit", "time_limit_s": 3.0})
    started = time.monotonic()
    done = subprocess.run([*vborders_argv(), "ros2", "sim", str(scenario), "--speed", "4"], env=ros2_env,
                          capture_output=True, text=True, timeout=STARTUP_S + SHORT_S)
    assert done.returncode == 1, done.stderr
    assert "trial 0 failed: time limit of 3 s reached" in done.stdout + done.stderr
    assert time.monotonic() - started < STARTUP_S + SHORT_S
