"""ROS 2 (rclpy over Fast DDS): lock-step teaching speed and the end-of-teaching -> mask latency.

Runs ``vborders ros2 sim --lockstep`` and ``vborders ros2 teach`` as processes on a private domain
(localhost discovery) with an rclpy client in this process, for

* the demo scenario (the carpet in the built-in lab): real-time factor of the whole teaching
  (simulated seconds per wall second, from the first camera frame the node reports handled to
  the last before the outcome, read off the frames' stamps),
  beside the in-process baseline of the same scenario (``sim.runner.run_scenario``, no ROS) timed
  in the same run; target >= 5x;
* the lab and the Willow Garage map (tests/data/maps/willow_garage, a border placed automatically
  in free space): from the end of the teaching to the keepout mask received by the client.
  The end is bounded from below by the arrival of the last ``frame_done`` before the mask (the
  simulator publishes the frame that ends the teaching right after it), so the figure includes
  rendering that frame: an upper bound. Targets <= 100 ms (lab), <= 500 ms (Willow).

    make bench
    # or: LD_LIBRARY_PATH=$PWD/.venv-ros2/lib AMENT_PREFIX_PATH=$PWD/.venv-ros2 \\
    #     .venv-ros2/bin/python benchmarks/bench_ros2.py
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
WILLOW = ROOT / "tests" / "data" / "maps" / "willow_garage" / "willow-2010-02-18-0.10.yaml"
TARGET_RTF = 5.0
TARGET_LAB_MS = 100.0
TARGET_WILLOW_MS = 500.0
TIMEOUT_S = 600.0

os.environ["ROS_DOMAIN_ID"] = str(20 + os.getpid() % 80)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)


def willow_scenario(out: Path) -> Path:
    """A 1.6 m x 1.0 m keep-off rectangle in the free 3.6 m x 3.0 m patch of the Willow map
    nearest its centre (its rooms and corridors leave no larger free patch), the robot starting
    beside it."""
    from virtual_borders.io.mapfile import load_map

    grid = load_map(WILLOW)
    free = (grid.data == 0).astype(np.int64)
    res = grid.resolution
    bw, bh, margin = 1.6, 1.0, 1.0
    w, h = round((bw + 2 * margin) / res), round((bh + 2 * margin) / res)
    integral = np.pad(free, ((1, 0), (1, 0))).cumsum(0).cumsum(1)
    sums = integral[h:, w:] - integral[:-h, w:] - integral[h:, :-w] + integral[:-h, :-w]
    rows, cols = np.nonzero(sums == w * h)
    if rows.size == 0:
        raise SystemExit("no free patch for the Willow scenario")
    cr, cc = free.shape[0] / 2, free.shape[1] / 2
    i = int(np.argmin((rows - cr) ** 2 + (cols - cc) ** 2))
    x0 = round(float(grid.origin.x + cols[i] * res + margin), 3)
    y0 = round(float(grid.origin.y + rows[i] * res + margin), 3)
    doc = {
        "name": "willow_bench",
        "map": str(WILLOW),
        "border": [[x0, y0], [x0 + bw, y0], [x0 + bw, y0 + bh], [x0, y0 + bh]],
        "keep_off": "inside",
        "start_pose": [x0 - 0.6, y0 - 0.2, 0.0],
        "seed": 3,
        "teacher": {"speed_m_s": 0.3},
    }
    path = out / "willow_bench.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return path


class Watcher:
    """The benchmark's rclpy node: /clock, state, outcome, frame_done and the mask, with wall times."""

    def __init__(self) -> None:
        import rclpy
        from nav_msgs.msg import OccupancyGrid as GridMsg
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from std_msgs.msg import Header, String

        from virtual_borders.ros2.messages import seconds
        from virtual_borders.ros2.node import latched_qos

        self.ctx = rclpy.context.Context()
        rclpy.init(context=self.ctx)
        self.node = Node("vborders_bench", context=self.ctx)
        self.ready: tuple[float, float] | None = None  # (wall, simulated) of the first frame handled
        self.last_done: tuple[float, float] | None = None  # the same of the latest
        self.done: tuple[float, float, str] | None = None
        self.frame_done: list[float] = []
        self.mask_at: float | None = None
        n = self.node

        # Time is read off the frames the node reports handled: each carries its simulated stamp,
        # and lock-step time runs only while frames are handled. (Not from the node's latched
        # "idle" state or from /clock: this client's discovery of either may come late, and a
        # run was then timed from its end, or from no clock at all.)
        def on_outcome(msg: Any) -> None:
            if self.done is None and self.last_done is not None:
                self.done = (*self.last_done, msg.data)

        def on_done(msg: Any) -> None:
            now = time.perf_counter()
            self.frame_done.append(now)
            self.last_done = (now, seconds(msg.stamp))
            if self.ready is None:
                self.ready = self.last_done

        def on_mask(msg: Any) -> None:
            if self.mask_at is None and 100 in memoryview(msg.data).tobytes():
                self.mask_at = time.perf_counter()

        self.subs = [
            n.create_subscription(String, "/virtual_borders/outcome", on_outcome, latched_qos(10)),
            n.create_subscription(Header, "/virtual_borders/frame_done", on_done, 10),
            n.create_subscription(GridMsg, "/virtual_borders/keepout_mask", on_mask, latched_qos()),
        ]
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(n)
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.02)

    def close(self) -> None:
        import rclpy

        self._stop.set()
        self.thread.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def ros2_run(scenario: Path, log_dir: Path) -> dict[str, float | str]:
    """One lock-step teaching through ROS 2: real-time factor and mask latency."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    cli = [sys.executable, "-m", "virtual_borders.cli", "ros2"]
    watcher = Watcher()
    logs = [(log_dir / f"{scenario.stem}_{n}.log").open("wb") for n in ("sim", "teach")]
    procs = [
        subprocess.Popen([*cli, "sim", str(scenario), "--lockstep"], env=env, stdout=logs[0], stderr=subprocess.STDOUT),
        subprocess.Popen([*cli, "teach", "--ros-args", "-p", "use_sim_time:=true"], env=env, stdout=logs[1],
                         stderr=subprocess.STDOUT),
    ]
    try:
        deadline = time.perf_counter() + TIMEOUT_S
        while time.perf_counter() < deadline and (watcher.done is None or watcher.mask_at is None):
            if any(p.poll() is not None for p in procs):
                raise SystemExit(f"a node exited early; see {log_dir}")
            if watcher.done is not None and watcher.done[2] != "done b1":
                raise SystemExit(f"teaching {watcher.done[2]!r}; see {log_dir}")
            time.sleep(0.01)
        if watcher.done is None or watcher.mask_at is None or watcher.ready is None:
            raise SystemExit(f"no outcome within {TIMEOUT_S:.0f} s; see {log_dir}")
        (w0, s0), (w1, s1, outcome) = watcher.ready, watcher.done
        if not (s1 - s0 > 0 and w1 - w0 > 0):
            # No frame handled before the outcome reached this client: nothing was timed, and a
            # ratio of nothing would read as a slow run.
            raise SystemExit(f"no teaching time measured ({s1 - s0:.1f} s simulated); rerun on a quieter machine")
        before = [t for t in watcher.frame_done if t < watcher.mask_at]
        latency = watcher.mask_at - before[-1] if before else float("nan")
        return {"rtf": (s1 - s0) / (w1 - w0), "sim_s": s1 - s0, "wall_s": w1 - w0, "mask_ms": 1000 * latency,
                "outcome": outcome}
    finally:
        for p in procs:
            p.terminate()
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
        for f in logs:
            f.close()
        watcher.close()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-willow", action="store_true")
    parser.add_argument("--only-willow", action="store_true", help="skip the baseline and the lab run")
    args = parser.parse_args()
    import cv2

    from virtual_borders.sim.runner import run_scenario
    from virtual_borders.sim.scenario import demo_scenario, demo_scenario_path

    cv2.setNumThreads(1)
    with tempfile.TemporaryDirectory(prefix="bench_ros2_") as tmp:
        log_dir = Path(tmp)
        if not args.only_willow:
            base = run_scenario(demo_scenario())
            print(f"baseline, in process (no ROS), demo scenario: {base.real_time_factor:6.1f}x real time "
                  f"({base.sim_time_s:.1f} s simulated)")
            lab = ros2_run(demo_scenario_path(), log_dir)
            rtf = float(lab["rtf"])
            print(f"ROS 2 lock-step, demo scenario:  {rtf:6.1f}x real time ({lab['sim_s']:.1f} s simulated in "
                  f"{lab['wall_s']:.1f} s, {lab['outcome']}); target >= {TARGET_RTF:g}x ({rtf / TARGET_RTF:.2f} "
                  f"of target); {rtf / base.real_time_factor:.2f} of the in-process baseline")
            print(f"  end of teaching -> mask received, lab map:    {lab['mask_ms']:7.1f} ms  target <= "
                  f"{TARGET_LAB_MS:g} ms ({float(lab['mask_ms']) / TARGET_LAB_MS:.2f} of target)")
        if not args.skip_willow:
            willow = ros2_run(willow_scenario(log_dir), log_dir)
            print(f"  end of teaching -> mask received, Willow map: {willow['mask_ms']:7.1f} ms  target <= "
                  f"{TARGET_WILLOW_MS:g} ms ({float(willow['mask_ms']) / TARGET_WILLOW_MS:.2f} of target); "
                  f"teaching there {float(willow['rtf']):.1f}x real time")
    # Machines shared with other work make timings noisy: report, never fail `make bench`.
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
