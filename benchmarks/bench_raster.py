"""Rasterize + fuse benchmark (issue 2). Baselines are timed in the same run; ratios are printed.

1. The lab grid (244 x 140 cells, 2.5 cm) with a 2000-vertex recorded path: ours against the
   paper's Φ applied literally, a pure-Python even-odd point-in-polygon test on every cell.
   Target: >= 1000x faster.
2. A 4000 x 4000 grid (100 m x 100 m at 2.5 cm) with a 2000-vertex path covering ~40 % of it:
   ours against one numpy.maximum pass over the grid (the memory floor). Target: within 4x.
   Peak extra memory is measured with tracemalloc (numpy reports its buffers there).

3. Scaling table (issue 13): the rasterization alone of a round polygon covering ~44 % of the
   grid, at 1000², 4000² and 8000² cells with 100, 2000 and 20 000 vertices, against
   cv2.fillPoly (inexact: vertices rounded to cells) on the same polygon into a reused buffer and
   one in-place numpy.maximum pass of two grids. "ours" is ``rasterize_window`` (the mask of the
   polygon's bounding window, what fusion uses); "full mask" is ``rasterize`` (a fresh H x W
   mask, which must write every cell of the grid). Targets: ours <= 2x fillPoly at 2000 and
   20 000 vertices, <= 2 ms at 100 vertices on 4000². Printed as a markdown table.

Run: .venv/bin/python benchmarks/bench_raster.py [--repeat 15] [--quick] [--table-only] [--stat median|min]
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import statistics
import time
import tracemalloc
from collections.abc import Callable

import numpy as np

from virtual_borders.core.border import Border
from virtual_borders.core.fusion import apply_border
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.core.raster import rasterize, rasterize_window


def recorded_path(n: int, centre: tuple[float, float], radius: float, rng: np.random.Generator) -> np.ndarray:
    """A closed, non-convex path like a robot's pose history: a lobed loop with jitter (N, 2)."""
    t = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    r = radius * (1.0 + 0.18 * np.sin(5.0 * t) + 0.06 * np.sin(13.0 * t))
    pts = np.column_stack([centre[0] + r * np.cos(t), centre[1] + 0.8 * r * np.sin(t)])
    return pts + rng.normal(0.0, radius * 0.002, pts.shape)


def median_ms(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3


def phi_literal(grid: OccupancyGrid, polygon: np.ndarray, rows: range) -> list[list[bool]]:
    """The paper's Φ(x, y, B) applied to every cell centre in plain Python (even-odd, PNPOLY)."""
    poly = [(float(x), float(y)) for x, y in polygon]
    n = len(poly)
    res, ox, oy = grid.resolution, grid.origin.x, grid.origin.y
    out = []
    for iy in rows:
        y = oy + (iy + 0.5) * res
        row = []
        for ix in range(grid.width):
            x = ox + (ix + 0.5) * res
            inside = False
            j = n - 1
            for i in range(n):
                xi, yi = poly[i]
                xj, yj = poly[j]
                if (yi > y) != (yj > y) and x < (xj - xi) * (y - yi) / (yj - yi) + xi:
                    inside = not inside
                j = i
            row.append(inside)
        out.append(row)
    return out


def peak_bytes(fn: Callable[[], object]) -> int:
    tracemalloc.start()
    tracemalloc.reset_peak()
    result = fn()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    del result
    return peak


def once_ms(fn: Callable[..., object], *args: object) -> float:
    t0 = time.perf_counter()
    fn(*args)
    return (time.perf_counter() - t0) * 1e3


def scaling_table(repeat: int, stat: Callable[[list[float]], float] = statistics.median) -> None:
    import cv2

    print(
        "| grid | vertices | ours (window) | full mask | `cv2.fillPoly` (inexact) | in-place `numpy.maximum` "
        "| ours / fillPoly |"
    )
    print("|---|---|---|---|---|---|---|")
    for n_cells in (1000, 4000, 8000):
        grid = OccupancyGrid.filled(n_cells, n_cells, 0.025)
        side = n_cells * grid.resolution
        radius = side * math.sqrt(0.44 / math.pi)
        a = np.zeros(grid.shape, np.int8)
        b = np.ones(grid.shape, np.int8)
        floor = stat([once_ms(functools.partial(np.maximum, a, b, out=a)) for _ in range(repeat)])
        for n in (100, 2000, 20000):
            t = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
            poly = np.column_stack([side / 2 + radius * np.cos(t), side / 2 + radius * np.sin(t)])
            pts = [np.round(grid.grid_from_world(poly) - 0.5).astype(np.int32)]
            img = np.zeros(grid.shape, np.uint8)
            # Interleaved, so that load from other processes hits all three alike; each column
            # is the median of its runs (or the fastest, the least disturbed one, with --stat min).
            ours, full, cv = [], [], []
            for _ in range(repeat):
                ours.append(once_ms(rasterize_window, poly, grid))
                full.append(once_ms(rasterize, poly, grid))
                cv.append(once_ms(cv2.fillPoly, img, pts, 1))
            o, f, c = stat(ours), stat(full), stat(cv)
            print(f"| {n_cells}² | {n:,} | {o:.2f} ms | {f:.2f} ms | {c:.2f} ms | {floor:.2f} ms | {o / c:.2f}x |")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--quick", action="store_true", help="time the pure-Python baseline on every 10th row only")
    ap.add_argument("--table-only", action="store_true", help="print the scaling table only")
    ap.add_argument("--stat", choices=("median", "min"), default="median", help="statistic of the table's runs")
    args = ap.parse_args()
    stat: Callable[[list[float]], float] = statistics.median if args.stat == "median" else min
    # Other processes inflate every timing; the load says how much to trust a run.
    print("load average (1, 5, 15 min): " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))
    if args.table_only:
        scaling_table(args.repeat, stat)
        return 0
    rng = np.random.default_rng(7)

    # 1. Lab grid against the literal per-cell Φ.
    lab = OccupancyGrid.filled(244, 140, 0.025)
    path = recorded_path(2000, (3.05, 1.75), 1.3, rng)
    border = Border(path, np.array([3.05, 1.75]))
    ours = median_ms(lambda: apply_border(lab, border), args.repeat)
    rows = range(0, lab.height, 10) if args.quick else range(lab.height)
    t0 = time.perf_counter()
    ref = phi_literal(lab, path, rows)
    base = (time.perf_counter() - t0) * 1e3 * (lab.height / len(rows))
    mask = rasterize(path, lab)
    assert all(bool(mask[iy, ix]) == ref[k][ix] for k, iy in enumerate(rows) for ix in range(lab.width)), (
        "rasterization disagrees with the per-cell reference"
    )
    note = " (extrapolated from every 10th row)" if args.quick else ""
    print("lab grid 244 x 140, 2000-vertex path")
    print(f"  per-cell pure-Python point-in-polygon: {base:10.1f} ms{note}")
    print(f"  rasterize + fuse (ours):              {ours:10.3f} ms")
    print(f"  ratio: {base / ours:,.0f}x faster   (target >= 1000x)")

    # 2. Large grid against one numpy.maximum pass.
    big = OccupancyGrid.filled(4000, 4000, 0.025)
    big_path = recorded_path(2000, (50.0, 50.0), 39.5, rng)
    big_border = Border(big_path, np.array([50.0, 50.0]))
    cover = float(rasterize(big_path, big).mean())
    # Warm up both (page faults of fresh buffers are part of either cost, but only once).
    apply_border(big, big_border)
    np.maximum(big.data, np.int8(1))
    floor = median_ms(lambda: np.maximum(big.data, np.int8(1)), args.repeat)
    fused = median_ms(lambda: apply_border(big, big_border), args.repeat)
    raster_only = median_ms(lambda: rasterize(big_path, big), args.repeat)
    grid_bytes = big.data.nbytes
    peak = peak_bytes(lambda: apply_border(big, big_border))
    print(f"4000 x 4000 grid (100 m x 100 m at 2.5 cm), 2000-vertex path covering {cover:.0%}")
    print(f"  one numpy.maximum pass (floor):       {floor:10.2f} ms")
    print(f"  rasterize only (bool mask):           {raster_only:10.2f} ms")
    print(f"  rasterize + fuse (ours):              {fused:10.2f} ms")
    print(f"  ratio: {fused / floor:.2f}x the floor   (target <= 4x)")
    print(f"  peak memory of rasterize + fuse: {peak / grid_bytes:.2f} grid sizes ({peak / 2**20:.1f} MiB)")
    try:
        import cv2

        cv_pts = [np.round(big.grid_from_world(big_path) - 0.5).astype(np.int32)]
        img = np.zeros(big.shape, np.uint8)
        cv_ms = median_ms(lambda: cv2.fillPoly(img, cv_pts, 1), args.repeat)
        lab_cv = np.zeros(lab.shape, np.uint8)
        cv2.fillPoly(lab_cv, [np.round(lab.grid_from_world(path) - 0.5).astype(np.int32)], 1)
        extra = int(np.count_nonzero(lab_cv.astype(bool) != mask))
        print(
            f"  for reference, cv2.fillPoly (not exact): {cv_ms:.2f} ms; on the lab grid it differs from "
            f"the exact mask in {extra} cells ({extra / max(1, int(mask.sum())):.1%} of the area)"
        )
    except ImportError:
        pass
    print()
    scaling_table(args.repeat, stat)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
