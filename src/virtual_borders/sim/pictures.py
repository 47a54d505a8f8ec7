"""Pictures of a simulated teaching: the result PNG and the animated GIF (matplotlib, Agg).
They draw simulator types, so they live in ``sim`` (no lower layer imports them).

matplotlib is imported inside the functions (and switched to the headless Agg backend), so
importing this module costs nothing and nothing here needs a display. Files are written
atomically (temporary file + rename).
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..core.grid import OccupancyGrid
from ..core.kinds import TaughtBorder, spec_of
from ..interfaces.cube import FaceColour
from ..io.atomic import atomic_open, atomic_write_bytes

if TYPE_CHECKING:
    from .runner import AnimationFrame, TrialResult

# Drawing colours (RGB in 0..1) of the cube's colours.
_COLOURS: dict[FaceColour, tuple[float, float, float]] = {
    FaceColour.GREEN: (0.15, 0.65, 0.2),
    FaceColour.BLUE: (0.15, 0.4, 0.9),
    FaceColour.RED: (0.85, 0.15, 0.15),
}


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def map_rgb(grid: OccupancyGrid) -> NDArray[np.float64]:
    """An RGB image (H, W, 3) of a grid, row 0 at the bottom (for ``origin='lower'``): free white,
    occupied black, in-between grey, unknown light blue-grey."""
    d = grid.data.astype(np.float64)
    g = 1.0 - np.clip(d, 0, 100) / 100.0
    rgb = np.repeat(g[..., None], 3, axis=2)
    rgb[grid.data < 0] = (0.8, 0.82, 0.86)
    return rgb


def _extent(grid: OccupancyGrid) -> list[float]:
    """imshow extent of an axis-aligned grid (rotation is not drawn)."""
    o = grid.origin
    return [o.x, o.x + grid.width * grid.resolution, o.y, o.y + grid.height * grid.resolution]


def _closed(p: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.vstack([p, p[:1]])


def _outline(b: TaughtBorder) -> NDArray[np.float64]:
    """A border's outline to plot, any kind: a polygon's ring closed, a line as it is."""
    line, closed = spec_of(b).drawing(b).outlines[0]
    return _closed(line) if closed else np.asarray(line, dtype=np.float64)


def result_figure(result: TrialResult) -> Any:
    """The result picture as a matplotlib Figure (see ``save_result_png``)."""
    plt = _pyplot()
    prior = result.prior
    fig, ax = plt.subplots(figsize=(9.0, 9.0 * prior.height / max(prior.width, 1) * 0.9 + 1.2), dpi=100)
    ax.imshow(map_rgb(prior), origin="lower", extent=_extent(prior), interpolation="nearest")
    added = (result.posterior.data >= 65) & (prior.data < 65)
    if added.any():
        shade = np.zeros((*added.shape, 4))
        shade[added] = (0.9, 0.2, 0.2, 0.35)
        ax.imshow(shade, origin="lower", extent=_extent(prior), interpolation="nearest")
    carpet = result.world.carpet
    if carpet is not None:
        c = _closed(carpet)
        ax.fill(c[:, 0], c[:, 1], color=(0.55, 0.45, 0.3), alpha=0.25, lw=0, label="carpet")
    tb = _outline(result.true_border)
    ax.plot(tb[:, 0], tb[:, 1], "--", color=(0.1, 0.6, 0.2), lw=1.6, label="true border")
    tp, ep = result.true_path, result.estimated_path
    if len(tp):
        ax.plot(tp[:, 1], tp[:, 2], "-", color="k", lw=0.8, label="robot path (true)")
    if len(ep):
        ax.plot(ep[:, 1], ep[:, 2], "-", color=(1.0, 0.55, 0.0), lw=0.8, label="robot path (estimated)")
    if result.border is not None:
        lb = _outline(result.border)
        ax.plot(lb[:, 0], lb[:, 1], "-", color=(0.1, 0.3, 0.9), lw=1.6, label="learned border")
        seed = spec_of(result.border).drawing(result.border).seed
        if seed is not None:
            ax.plot(*seed, "x", color=(0.85, 0.1, 0.1), ms=9, mew=2, label="keep-off point (learned)")
    if result.keep_off_point is not None:
        ax.plot(*result.keep_off_point, "s", mfc="none", mec=(0.85, 0.1, 0.1), ms=9, label="cube placed")
    sp = result.scenario.start_pose
    ax.annotate(
        "",
        xy=(sp.x + 0.3 * math.cos(sp.theta), sp.y + 0.3 * math.sin(sp.theta)),
        xytext=(sp.x, sp.y),
        arrowprops={"arrowstyle": "->", "color": "k", "lw": 1.5},
    )
    ax.plot(sp.x, sp.y, "o", color="k", ms=4, label="start")
    _zoom(ax, result)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(_title(result), fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    fig.tight_layout()
    return fig


def _zoom(ax: Any, result: TrialResult) -> None:
    """On a map much larger than the scene (border, paths), show the scene with a margin."""
    ext = np.asarray(_extent(result.prior))
    pts = [_outline(result.true_border), result.scenario.start_pose.xy.reshape(1, 2)]
    if len(result.true_path):
        pts.append(result.true_path[:, 1:3])
    scene = np.vstack(pts)
    lo, hi = scene.min(axis=0) - 1.5, scene.max(axis=0) + 1.5
    if (ext[1] - ext[0]) * (ext[3] - ext[2]) > 4.0 * float(np.prod(hi - lo)):
        ax.set_xlim(max(ext[0], lo[0]), min(ext[1], hi[0]))
        ax.set_ylim(max(ext[2], lo[1]), min(ext[3], hi[1]))


def _title(result: TrialResult) -> str:
    name = result.scenario.name
    if not result.success:
        return f"{name}: {result.reason}"
    dev = result.border_deviation_m
    parts = [
        f"Jaccard (paper) {100 * result.jaccard:.1f} %",
        f"IoU {100 * result.iou:.1f} %",
    ]
    if dev is not None:
        parts.append(f"deviation {100 * dev[0]:.1f} cm mean, {100 * dev[1]:.1f} cm max")
    if result.teaching_time_s is not None:
        parts.append(f"teaching {result.teaching_time_s:.0f} s for {result.border_length_m:.1f} m")
    return f"{name} ({result.scenario.keep_off.value} kept off)\n" + ", ".join(parts)


def save_result_png(result: TrialResult, path: str | os.PathLike[str]) -> Path:
    """The prior map, the keep-off area the teaching added (shaded red), the true and learned
    borders, the robot's true and estimated paths, the keep-off point; metrics in the title."""
    plt = _pyplot()
    fig = result_figure(result)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight", pad_inches=0.15)
    plt.close(fig)
    p = Path(path)
    atomic_write_bytes(p, buf.getvalue())
    return p


def save_animation_gif(
    result: TrialResult,
    path: str | os.PathLike[str],
    fps: float = 10.0,
    width_px: int = 640,
) -> Path | None:
    """An animated GIF of the teaching: the top view (map, border, robot, cube, path so far)
    beside the camera view with the detected markers outlined (the chosen one thick). Needs the
    result's ``frames`` (``run_scenario(..., animation_every_s=...)``); returns None without
    frames. Written with Pillow (a dependency of matplotlib)."""
    frames = result.frames
    if not frames:
        return None
    from PIL import Image

    rgbs = _animation_rgb(result, frames, width_px)
    # One palette for all frames, from a few spread over the run (every cube colour appears in
    # one of them): keeps the file small and the colours steady from frame to frame.
    picks = sorted({round(f * (len(rgbs) - 1)) for f in (0.1, 0.4, 0.7, 0.97)})
    palette = Image.fromarray(np.vstack([rgbs[k] for k in picks])).quantize(colors=128, method=Image.Quantize.MEDIANCUT)
    quantized = [Image.fromarray(rgb).quantize(palette=palette, dither=Image.Dither.NONE) for rgb in rgbs]
    p = Path(path)
    with atomic_open(p, "wb") as fh:
        quantized[0].save(
            fh,
            format="GIF",
            save_all=True,
            append_images=quantized[1:],
            duration=max(20, round(1000.0 / fps)),
            loop=0,
            optimize=False,
        )
    return p


def _animation_rgb(result: TrialResult, frames: Sequence[AnimationFrame], width_px: int) -> list[NDArray[np.uint8]]:
    plt = _pyplot()
    from matplotlib.patches import Circle, Polygon

    prior = result.prior
    dpi = 80
    fig = plt.figure(figsize=(width_px / dpi, width_px / dpi * 0.4), dpi=dpi)
    ax_map = fig.add_axes((0.01, 0.02, 0.52, 0.90))
    ax_cam = fig.add_axes((0.55, 0.06, 0.44, 0.82))
    ax_map.imshow(map_rgb(prior), origin="lower", extent=_extent(prior), interpolation="nearest")
    if result.world.carpet is not None:
        c = _closed(result.world.carpet)
        ax_map.fill(c[:, 0], c[:, 1], color=(0.55, 0.45, 0.3), alpha=0.3, lw=0)
    tb = _outline(result.true_border)
    ax_map.plot(tb[:, 0], tb[:, 1], "--", color=(0.1, 0.6, 0.2), lw=1.0)
    # Zoom to where things happen: the border, the start and the robot's path, with a margin.
    pts = np.vstack([_outline(result.true_border), result.true_path[:, 1:3]])
    lo, hi = pts.min(axis=0) - 0.6, pts.max(axis=0) + 0.6
    ax_map.set_xlim(lo[0], hi[0])
    ax_map.set_ylim(lo[1], hi[1])
    ax_map.set_aspect("equal")
    ax_map.set_xticks([])
    ax_map.set_yticks([])
    (trail,) = ax_map.plot([], [], "-", color="k", lw=0.9)
    (est_trail,) = ax_map.plot([], [], "-", color=(1.0, 0.55, 0.0), lw=0.7)
    radius = result.scenario.robot.radius_m
    body = Circle((0, 0), radius, fc=(0.3, 0.3, 0.3, 0.5), ec="k", lw=0.8)
    ax_map.add_patch(body)
    (heading,) = ax_map.plot([], [], "-", color="k", lw=1.2)
    cube_patch = Polygon(np.zeros((4, 2)), closed=True, fc="g", ec="k", lw=0.6)
    ax_map.add_patch(cube_patch)
    title = ax_map.set_title("", fontsize=9)
    # An interface without images (``ideal``) leaves the camera panel blank.
    blank = np.full((240, 320), 255, dtype=np.uint8)
    first = frames[0].image if frames[0].image is not None else blank
    h, w = first.shape
    cam_img = ax_cam.imshow(first, cmap="gray", vmin=0, vmax=255, interpolation="bilinear")
    ax_cam.set_xlim(-0.5, w - 0.5)
    ax_cam.set_ylim(h - 0.5, -0.5)
    ax_cam.set_xticks([])
    ax_cam.set_yticks([])
    cam_title = ax_cam.set_title("camera", fontsize=9)
    outlines = [ax_cam.plot([], [], "-", lw=1.5)[0] for _ in range(6)]
    from ..interfaces.markers import MarkerConfig

    mc = result.scenario.markers
    ids = {
        str(mc.get("green_id", MarkerConfig.green_id)): FaceColour.GREEN,
        str(mc.get("blue_id", MarkerConfig.blue_id)): FaceColour.BLUE,
        str(mc.get("red_id", MarkerConfig.red_id)): FaceColour.RED,
    }
    out: list[NDArray[np.uint8]] = []
    tp = result.true_path
    ep = result.estimated_path
    half = 0.05
    for fr in frames:
        n = int(np.searchsorted(tp[:, 0], fr.t, side="right"))
        trail.set_data(tp[:n, 1], tp[:n, 2])
        est_trail.set_data(ep[:n, 1], ep[:n, 2])
        p = fr.true_pose
        body.center = (p.x, p.y)
        heading.set_data([p.x, p.x + radius * math.cos(p.theta)], [p.y, p.y + radius * math.sin(p.theta)])
        if fr.cube_xy is not None:
            cx, cy = fr.cube_xy
            square = [[cx - half, cy - half], [cx + half, cy - half], [cx + half, cy + half], [cx - half, cy + half]]
            cube_patch.set_xy(square)
            cube_patch.set_facecolor(_COLOURS[fr.colour])
            cube_patch.set_visible(True)
        else:
            cube_patch.set_visible(False)
        title.set_text(f"t = {fr.t:5.1f} s   state {fr.state.name}   cube {fr.colour.value}")
        cam_img.set_data(fr.image if fr.image is not None else blank)
        for k, line in enumerate(outlines):
            if k < len(fr.detections):
                mid, corners = fr.detections[k]
                q = _closed(corners)
                line.set_data(q[:, 0], q[:, 1])
                colour = ids.get(mid)
                line.set_color(_COLOURS[colour] if colour is not None else (1.0, 1.0, 0.0))
                line.set_linewidth(2.5 if mid == fr.chosen else 1.0)
                line.set_visible(True)
            else:
                line.set_visible(False)
        chosen = ids.get(fr.chosen) if fr.chosen is not None else None
        seen = chosen.value if chosen is not None else "none"
        cam_title.set_text(f"camera: {len(fr.detections)} markers, chosen {seen}")
        fig.canvas.draw()
        rgba = np.asarray(fig.canvas.buffer_rgba())
        out.append(np.ascontiguousarray(rgba[..., :3]))
    plt.close(fig)
    return out
