"""Per-frame cost of the marker interface and the teaching session (issue 3).

For a 640 x 480 frame with the cube in view (about 1 m ahead, drifting across the image as a
person carrying it would), times per frame:
  baseline  the bare ``cv2.aruco.ArucoDetector.detectMarkers`` on the whole frame, same parameters;
  ours      ``TeachingSession.step`` with the ``MarkerInterface``: detection (in a window around
            the cube's last position, whole frame when that finds nothing), pose by
            ``solvePnP(IPPE_SQUARE)``, face choice, debouncing, the state machine, the recorder
            and the follow controller (the session is recording);
  ours, full frame  the same with ROI tracking off.
Medians, with the headroom at 30 Hz (33.3 ms per frame). Target: ours <= 5 ms (>= 6x headroom).

Then the same under the evaluation's conditions: evaluation trials run in the simulator (the
lab, its floor texture, lighting, pixel noise, occlusion by the map's furniture on, the teacher
style's own cube handling), every camera frame timed as it happens: the bare full-frame
``detectMarkers`` on it (the baseline), ``TeachingSession.step`` on it (ours: perception and the
step), and, for the simulator's side, rendering it (the teacher's move included).

Run: .venv/bin/python benchmarks/bench_frame.py [--frames 300] [--quick] [--trials border_04m:novice:1 ...]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import cv2
import numpy as np

from virtual_borders.core.camera import CameraIntrinsics, CameraMount
from virtual_borders.core.geometry import Pose2D
from virtual_borders.interfaces.cube import CubeLayout, cube_face_markers
from virtual_borders.interfaces.markers import MarkerConfig, MarkerInterface
from virtual_borders.teaching.events import Event, EventKind, TeachingState
from virtual_borders.teaching.session import TeachingSession

FRAME_BUDGET_MS = 1000.0 / 30.0
TARGET_MS = 5.0


def floor_texture(intr: CameraIntrinsics, blob_px: int, rng: np.random.Generator) -> np.ndarray:
    """A gray floor with blobs about ``blob_px`` wide (smaller = busier for the detector)."""
    small = rng.uniform(0, 255, (intr.height // blob_px + 2, intr.width // blob_px + 2)).astype(np.float32)
    tex = cv2.resize(small, (intr.width, intr.height), interpolation=cv2.INTER_CUBIC)
    return np.clip(70 + 0.5 * tex, 0, 255).astype(np.uint8)


def render(
    intr: CameraIntrinsics, cam_from_cube: np.ndarray, layout: CubeLayout, bg: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """The cube's visible faces warped into the frame (pinhole, no distortion), with pixel noise."""
    img = bg.astype(np.float32)
    for face in layout.faces:
        pts = face.corners_in_cube(layout.face_size_m) @ cam_from_cube[:3, :3].T + cam_from_cube[:3, 3]
        normal = cam_from_cube[:3, :3] @ face.normal
        if np.any(pts[:, 2] <= 0.01) or float(normal @ pts.mean(axis=0)) >= 0:
            continue
        dst = intr.project(pts).astype(np.float32)
        side = float(np.max(np.hypot(*np.diff(np.vstack([dst, dst[:1]]), axis=0).T)))
        px = 30 * max(1, math.ceil(2.0 * side / 30.0))
        tex = cv2.GaussianBlur(layout.face_image(face, px).astype(np.float32), (0, 0), 0.45 * px / max(side, 1.0))
        e = px - 0.5
        src = np.array([[-0.5, -0.5], [e, -0.5], [e, e], [-0.5, e]], dtype=np.float32)
        h = cv2.getPerspectiveTransform(src, dst)
        size = (intr.width, intr.height)
        warped = cv2.warpPerspective(tex, h, size, flags=cv2.INTER_LINEAR, borderValue=0)
        mask = cv2.warpPerspective(np.ones_like(tex), h, size, flags=cv2.INTER_LINEAR, borderValue=0)
        img = (img * (1.0 - mask) + warped).astype(np.float32)
    img += rng.normal(0.0, 2.0, img.shape).astype(np.float32)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def frames_along_path(
    intr: CameraIntrinsics, mount: CameraMount, layout: CubeLayout, blob_px: int, n: int, rng: np.random.Generator
) -> list[np.ndarray]:
    """The blue face turned to the robot, the cube drifting 0.9-1.2 m ahead and +-0.3 m sideways."""
    bg = floor_texture(intr, blob_px, rng)
    out = []
    for k in range(n):
        s = k / max(1, n - 1)
        x, y = 0.9 + 0.3 * s, 0.3 * math.sin(2 * math.pi * s)
        yaw = math.atan2(-y, -x) - math.pi / 2 + 0.2 * math.sin(4 * math.pi * s)  # +y face to robot
        c, sn = math.cos(yaw), math.sin(yaw)
        base_from_cube = np.eye(4)
        base_from_cube[:3, :3] = np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]])
        base_from_cube[:3, 3] = (x, y, 0.05)
        out.append(render(intr, mount.camera_from_base() @ base_from_cube, layout, bg, rng))
    return out


class Variant:
    """One timed pipeline: a fresh interface and session, recording, fed the frames in order."""

    def __init__(self, config: MarkerConfig, intr: CameraIntrinsics, mount: CameraMount) -> None:
        self.iface = MarkerInterface(intr, mount, config)
        self.session = TeachingSession(self.iface, mount)
        self.session.inject(Event(EventKind.RECORD, 0.0, "bench"))
        self.times: list[float] = []
        self.seen = 0

    def step(self, k: int, frame: np.ndarray) -> None:
        t = k / 30.0
        pose = Pose2D(0.3 * t, 0.05 * math.sin(t), 0.02 * t)  # moving, so the recorder works
        t0 = time.perf_counter()
        res = self.session.step(t, pose, frame)
        self.times.append(time.perf_counter() - t0)
        self.seen += self.iface.last_chosen is not None
        if res.state is not TeachingState.RECORD:
            raise SystemExit(f"bench: the session left RECORD at frame {k}: {res.events}")


def evaluation_frames(spec: str) -> tuple[list[float], list[float], list[float], str]:
    """One evaluation trial (``map:style:trial``) driven frame by frame as ``sim.runner`` drives
    it (the loop ``sim.stepper`` documents); per frame the milliseconds of the bare
    ``detectMarkers`` (full frame), of ``TeachingSession.step`` and of rendering the frame."""
    from virtual_borders.evaluation.dataset import load_dataset
    from virtual_borders.interfaces.registry import InterfaceContext
    from virtual_borders.sim.stepper import SteppedSimulation

    name, style, trial = spec.split(":")
    dataset = {m.name: m for m in load_dataset()}
    scenario = dataset[name].scenario(int(trial), {"teacher": {"style": style}})
    sim = SteppedSimulation(scenario)
    context = InterfaceContext(sim.intrinsics, sim.mount, markers=sim.marker_config, seed=sim.seed)
    iface = sim.interface_spec.factory(context)
    session = TeachingSession(iface, sim.mount, scenario.teaching, prior=sim.prior)
    detector = MarkerInterface(sim.intrinsics, sim.mount, sim.marker_config).detector
    base_ms: list[float] = []
    ours_ms: list[float] = []
    render_ms: list[float] = []
    v = w = 0.0
    cmd_t = -math.inf
    while sim.t < scenario.time_limit_s:
        if sim.camera_due():
            t0 = time.perf_counter()
            frame = sim.frame()
            t1 = time.perf_counter()
            step = session.step(sim.t, frame.estimate, frame.observation)
            t2 = time.perf_counter()
            detector.detectMarkers(frame.rendered_image)
            t3 = time.perf_counter()
            render_ms.append(1e3 * (t1 - t0))
            ours_ms.append(1e3 * (t2 - t1))
            base_ms.append(1e3 * (t3 - t2))
            v, w, cmd_t = step.command.v, step.command.omega, sim.t
            if session.outcome is not None:
                break
        if sim.tick(v, w, sim.fresh(cmd_t)) is not None:
            break
    end = "no end" if session.outcome is None else session.outcome.kind.value
    occlusion = scenario.camera.occlusion_height_m
    return base_ms, ours_ms, render_ms, f"{len(ours_ms)} frames, {end}, occlusion {occlusion} m"


def _pct(values: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=300, help="timed frames per variant")
    ap.add_argument("--quick", action="store_true", help="60 frames only, one evaluation trial")
    ap.add_argument("--trials", nargs="*", default=None, metavar="MAP:STYLE:TRIAL",
                    help="evaluation trials to time frame by frame (default: border_04m and border_09m, "
                    "walk and novice; none: skip)")
    args = ap.parse_args()
    repeat = 60 if args.quick else args.frames
    cv2.setRNGSeed(0)
    rng = np.random.default_rng(0)
    intr, mount = CameraIntrinsics(), CameraMount()
    config = MarkerConfig()
    layout = cube_face_markers(config)
    full = MarkerConfig(roi_tracking=False)
    print(
        f"per-frame cost, {intr.width}x{intr.height}, cube ~1 m ahead, {repeat} frames, cv2 {cv2.__version__}, "
        f"{cv2.getNumThreads()} OpenCV threads"
    )
    print(f"{'floor':<22}{'detectMarkers':>15}{'ours':>16}{'ours, full frame':>20}{'headroom @30Hz':>17}")
    worst = 0.0
    for name, blob_px in (("plain-ish (32 px)", 32), ("textured (8 px)", 8)):
        frames = frames_along_path(intr, mount, layout, blob_px, 60, rng)
        detector = MarkerInterface(intr, mount, config).detector  # the very detector used inside
        roi, whole = Variant(config, intr, mount), Variant(full, intr, mount)
        base_t: list[float] = []
        # Interleaved, so that load from other processes on this shared machine hits all alike.
        for k in range(repeat + 10):
            frame = frames[k % len(frames)]
            t0 = time.perf_counter()
            detector.detectMarkers(frame)
            base_t.append(time.perf_counter() - t0)
            roi.step(k, frame)
            whole.step(k, frame)
        base = statistics.median(base_t[10:]) * 1e3  # the first 10 warm up
        ours = statistics.median(roi.times[10:]) * 1e3
        full_ms = statistics.median(whole.times[10:]) * 1e3
        worst = max(worst, ours)
        print(
            f"{name:<22}{base:>12.2f} ms{ours:>9.2f} ms ({ours / base:4.2f}x)"
            f"{full_ms:>10.2f} ms ({full_ms / base:4.2f}x){FRAME_BUDGET_MS / ours:>14.0f}x"
            f"   cube seen in {roi.seen}/{repeat + 10} frames"
        )
    verdict = "met" if worst <= TARGET_MS else "NOT met"
    print(
        f"target: median <= {TARGET_MS:g} ms per frame (>= {FRAME_BUDGET_MS / TARGET_MS:.1f}x headroom): {verdict} "
        f"(worst median {worst:.2f} ms)"
    )
    specs = args.trials
    if specs is None:
        specs = ["border_04m:novice:1"] if args.quick else [
            "border_04m:walk:1", "border_04m:novice:1", "border_09m:walk:2", "border_09m:novice:2"]
    if specs:
        cv2.setNumThreads(1)  # as in an evaluation worker
        print("\nunder the evaluation's conditions (simulated trials, occlusion on, 1 OpenCV thread), "
              "per camera frame:")
        print(f"{'trial':<22}{'detectMarkers':>15}{'ours':>16}{'ours p90':>11}{'render':>10}   frames")
        worst_eval = 0.0
        for spec in specs:
            base_ms, ours_ms, render_ms, what = evaluation_frames(spec)
            b, o = statistics.median(base_ms), statistics.median(ours_ms)
            worst_eval = max(worst_eval, o)
            print(f"{spec:<22}{b:>12.2f} ms{o:>9.2f} ms ({o / b:4.2f}x){_pct(ours_ms, 90):>8.2f} ms"
                  f"{statistics.median(render_ms):>7.2f} ms   {what}")
        verdict = "met" if worst_eval <= TARGET_MS else "NOT met"
        print(f"target under evaluation conditions: median <= {TARGET_MS:g} ms per frame: {verdict} "
              f"(worst median {worst_eval:.2f} ms)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
