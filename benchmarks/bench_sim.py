"""Real-time factor of the demo scenario with rendered perception, on one core.

Runs the demo (the carpet in the lab: the marker interface on rendered 640x480 frames at 15 Hz,
the teaching session, the 60 Hz robot) a few times with OpenCV limited to one thread, and prints
the median real-time factor (simulated seconds per wall second; target >= 20x), beside the frame
rates of the parts measured in the same run: rendering, the session step (ArUco detection, pose
estimation, state machine, controller), and bare marker detection on frames from the same run.

    .venv/bin/python benchmarks/bench_sim.py [--runs 3]

With ``--evaluation`` it times evaluation trials instead, as an evaluation worker runs them
(``evaluation.trials.run_task`` in this process, OpenCV on one thread): the lab with occlusion
on, the teacher styles, every method and the localization floor scored. It prints the
real-time factor the evaluation reports per worker (simulated seconds over the trials' wall
seconds, each trial from reading its scenario to its scored record) and the same over their
CPU seconds (the cost of the work, whatever else the machine runs), with the load average.

    .venv/bin/python benchmarks/bench_sim.py --evaluation [--maps 4 8 12] [--styles walk guide novice]
"""

from __future__ import annotations

import argparse
import statistics
import time

import cv2
import numpy as np

from virtual_borders.core.geometry import Pose2D
from virtual_borders.interfaces.cube import cube_face_markers
from virtual_borders.interfaces.markers import MarkerInterface
from virtual_borders.sim.camera import CameraRenderer, CubePose, build_floor_texture, cube_model_from_layout
from virtual_borders.sim.runner import load_world, run_scenario
from virtual_borders.sim.scenario import demo_scenario, marker_config

TARGET_RTF = 20.0


def _detection_fps(result: object, frames: int = 300) -> float:
    """Bare ``MarkerInterface.detect`` on frames rendered along the run's true path."""
    scenario = demo_scenario()
    cam = scenario.camera
    world = load_world(scenario)
    mcfg = marker_config(scenario)
    cube = cube_model_from_layout(cube_face_markers(mcfg))
    rng = np.random.default_rng(0)
    focus = np.vstack([scenario.border, scenario.start_pose.xy.reshape(1, 2)])
    renderer = CameraRenderer(cam, build_floor_texture(world.prior, world.carpet, focus, cam, rng), cube, rng)
    interface = MarkerInterface(cam.intrinsics, cam.mount, mcfg)
    path = result.true_path  # type: ignore[attr-defined]
    idx = np.linspace(0, len(path) - 1, frames).astype(int)
    images = []
    for i in idx:
        t, x, y, th = path[i, :4]
        pose = Pose2D(float(x), float(y), float(th))
        # The cube 0.8 m ahead, facing the robot: every frame has markers to find.
        c, s = np.cos(th + np.pi), np.sin(th + np.pi)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        cube_pose = CubePose(float(x + 0.8 * np.cos(th)), float(y + 0.8 * np.sin(th)), 0.05, rot)
        images.append(renderer.render(float(t), pose, cube_pose))
    t0 = time.perf_counter()
    for im in images:
        interface.detect(im)
    return len(images) / (time.perf_counter() - t0)


def evaluation_trials(maps: list[str], styles: list[str], trial: int) -> int:
    """The evaluation's per-worker real-time factor over the chosen trials (see the docstring)."""
    import math
    import os

    from virtual_borders.evaluation.dataset import load_dataset
    from virtual_borders.evaluation.pipeline import select_maps
    from virtual_borders.evaluation.trials import TrialTask, run_task

    chosen = select_maps(load_dataset(), maps)
    load0 = os.getloadavg()[0]
    sim = wall = cpu = 0.0
    for m in chosen:
        for style in styles:
            # Timed here around the whole task (what the record's wall time covers), so that the
            # same script times an older checkout too (PYTHONPATH=<its src>).
            w0, c0 = time.perf_counter(), time.process_time()
            rec = run_task(TrialTask("main", style, m, trial, {"teacher": {"style": style}}))
            w, c = time.perf_counter() - w0, time.process_time() - c0
            print(f"  {m.name} {style:<7} trial {trial}: {rec.cause:<15} {rec.sim_time_s:6.1f} s simulated in "
                  f"{w:5.2f} s wall / {c:5.2f} s CPU ({rec.sim_time_s / w:5.1f}x)", flush=True)
            if math.isfinite(rec.sim_time_s):
                sim, wall, cpu = sim + rec.sim_time_s, wall + w, cpu + c
    rtf, rtf_cpu = sim / wall, sim / cpu
    print(f"evaluation trials: {sim:.0f} s simulated; per worker {rtf:.1f}x real time (wall), {rtf_cpu:.1f}x "
          f"(CPU); target >= {TARGET_RTF:g}x ({rtf / TARGET_RTF:.2f} of target by wall); load average "
          f"{load0:.1f} -> {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--evaluation", action="store_true", help="time evaluation trials instead of the demo")
    parser.add_argument("--maps", nargs="+", default=["4", "8", "12"], help="with --evaluation: borders")
    parser.add_argument("--styles", nargs="+", default=["walk", "guide", "novice"],
                        help="with --evaluation: teacher styles")
    parser.add_argument("--trial", type=int, default=1, help="with --evaluation: which trial of each border")
    args = parser.parse_args()
    cv2.setNumThreads(1)
    if args.evaluation:
        return evaluation_trials(args.maps, args.styles, args.trial)
    scenario = demo_scenario()
    results = [run_scenario(scenario) for _ in range(max(1, args.runs))]
    r = results[0]
    rtf = statistics.median(x.real_time_factor for x in results)
    render_fps = statistics.median(x.timing.render_fps for x in results)
    session_fps = statistics.median(x.timing.session_fps for x in results)
    wall = statistics.median(x.wall_time_s for x in results)
    per_frame_ms = 1000.0 * wall / r.timing.frames
    render_ms = 1000.0 / render_fps
    session_ms = 1000.0 / session_fps
    detect_fps = _detection_fps(r)
    print(
        f"demo scenario '{scenario.name}': {r.sim_time_s:.1f} s simulated, {r.timing.frames} frames "
        f"({scenario.camera.width}x{scenario.camera.height} at {scenario.camera.rate_hz:g} Hz), "
        f"{'success' if r.success else 'FAILED: ' + r.reason}"
    )
    print(
        f"  real-time factor (median of {len(results)}, 1 OpenCV thread): {rtf:6.1f}x   "
        f"target >= {TARGET_RTF:g}x  ({rtf / TARGET_RTF:.2f} of target)"
    )
    print(
        f"  wall per camera frame        {per_frame_ms:6.2f} ms (budget at {TARGET_RTF:g}x: "
        f"{1000.0 / (scenario.camera.rate_hz * TARGET_RTF):.2f} ms)"
    )
    print(f"  render                       {render_fps:7.0f} fps  ({render_ms:.2f} ms/frame)")
    print(f"  session step (detect+teach)  {session_fps:7.0f} fps  ({session_ms:.2f} ms/frame)")
    print(f"  ArUco detect, cube in view  {detect_fps:7.0f} fps  ({1000.0 / detect_fps:.2f} ms/frame)")
    print(f"  rest (physics 60 Hz, teacher, bookkeeping) {per_frame_ms - render_ms - session_ms:.2f} ms/frame")
    # Machines shared with other work make timings noisy: report, never fail `make bench`.
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
