"""Line kernels benchmark (issue 13). Baselines are timed in the same run; ratios are printed.

1. Wall: a 2000-vertex wavy wall 0.1 m wide across a 4000 x 4000 grid (100 m at 2.5 cm),
   ``wall_cells`` against one in-place numpy.maximum pass of two grids. Target: <= 4x.
2. Split on 4000 x 4000, against ``scipy.ndimage.label`` of the whole grid (4-connected):
   a. a 10 m room of a building-like floor (rooms with doorways) cut off by a line across its
      doorway, the line's ends extended to the jambs (extension included in the time);
   b. the worst case: the line splits one 100 m hall in two, so the region is half the map.
   Target: <= 100 ms. (The fill labels runs of free cells, not cells: see core/lines.component_of.)

Run: .venv/bin/python benchmarks/bench_lines.py [--repeat 7]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable

import numpy as np
from scipy import ndimage

from virtual_borders.core.grid import OCCUPIED, OccupancyGrid
from virtual_borders.core.kinds.wall import WALL, Wall
from virtual_borders.core.lines import extend_ends, split_region, wall_cells


def min_ms(fn: Callable[[], object], repeat: int) -> float:
    """The fastest of ``repeat`` runs: on a shared machine the least disturbed one."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times) * 1e3


def building(n: int, room: int) -> np.ndarray:
    """Walls every ``room`` cells both ways with a doorway in each wall, plus the outer wall."""
    d = np.zeros((n, n), dtype=np.int8)
    d[::room, :] = OCCUPIED
    d[:, ::room] = OCCUPIED
    d[-1, :] = d[:, -1] = OCCUPIED
    for k in range(room // 2, n, room):
        d[::room, k - 20 : k + 20] = 0  # doorways, 1 m wide
        d[k - 20 : k + 20, ::room] = 0
    d[0, :] = d[-1, :] = d[:, 0] = d[:, -1] = OCCUPIED
    # The room of cells 1600..2000 keeps only its left doorway (rows 1780..1819), which the
    # benchmark's line closes.
    d[1600, 1600:2001] = d[2000, 1600:2001] = d[1600:2001, 2000] = OCCUPIED
    d[1600:2001, 1600] = OCCUPIED
    d[1780:1820, 1600] = 0
    return d


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    # Other processes inflate every timing; the load says how much to trust a run.
    print("load average (1, 5, 15 min): " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))
    n, res = 4000, 0.025

    a = np.zeros((n, n), np.int8)
    b = np.ones((n, n), np.int8)
    grid = OccupancyGrid.filled(n, n, res)
    t = np.linspace(0.0, 1.0, 2000)
    wall = np.column_stack([5.0 + 90.0 * t, 50.0 + 20.0 * np.sin(6.0 * t)])
    # Interleaved runs, so that load from other processes hits both alike; medians and fastest.
    floors, walls = [], []
    for _ in range(3 * args.repeat):
        floors.append(min_ms(lambda: np.maximum(a, b, out=a), 1))
        walls.append(min_ms(lambda: wall_cells(grid, wall, 0.1), 1))
    floor, ours = statistics.median(floors), statistics.median(walls)
    cells = int(wall_cells(grid, wall, 0.1).sum())
    print(f"wall: 2000 vertices, 0.1 m wide, across a {n} x {n} grid ({cells:,} cells)")
    print(f"  one in-place numpy.maximum pass: {floor:8.2f} ms median, {min(floors):.2f} ms fastest")
    print(f"  wall_cells:                      {ours:8.2f} ms median, {min(walls):.2f} ms fastest")
    print(
        f"  ratio: {ours / floor:.2f}x the maximum pass (medians; {min(walls) / min(floors):.2f}x fastest)"
        "   (target <= 4x)"
    )
    # The same wall merged into a map through its kind (what fusion runs): the cells and one
    # masked maximum over the grid.
    the_wall = Wall(wall, 0.1)
    out = np.zeros((n, n), np.int8)
    fused = min_ms(lambda: WALL.raise_into(out, grid, the_wall, np.int8(OCCUPIED)), args.repeat)
    print(f"  wall kind raise_into (cells + merge): {fused:8.2f} ms  ({fused / floor:.2f}x the maximum pass)")

    floor_grid = OccupancyGrid(building(n, 400), res)
    label_ms = min_ms(
        lambda: ndimage.label(
            (floor_grid.data >= 0) & (floor_grid.data < 65), structure=ndimage.generate_binary_structure(2, 1)
        ),
        max(3, args.repeat // 2),
    )
    print(f"split on {n} x {n}; scipy.ndimage.label of the whole grid: {label_ms:.1f} ms")
    # a. A room (cells 1600..2000 both ways) cut off by a line across its doorway, drawn short of
    # the door's jambs and extended to them.
    line = np.array([[40.0125, 44.8], [40.0125, 45.2]])
    seed = (45.0, 45.0)

    def room_split() -> object:
        ext, _ = extend_ends(floor_grid, line, 10.0)
        return split_region(floor_grid, ext, seed)

    room_ms = min_ms(room_split, args.repeat)
    room_cells = int(np.asarray(room_split()).sum())
    print(
        f"  a. a 10 m room cut off at its doorway ({room_cells:,} cells): {room_ms:8.1f} ms  "
        f"({room_ms / label_ms:.2f}x the full label; target <= 100 ms)"
    )
    hall = np.zeros((n, n), np.int8)
    hall[0, :] = hall[-1, :] = hall[:, 0] = hall[:, -1] = OCCUPIED
    hall_grid = OccupancyGrid(hall, res)
    hline = np.array([[50.0, 10.0], [50.0, 90.0]])

    def hall_split() -> object:
        ext, _ = extend_ends(hall_grid, hline, 20.0)
        return split_region(hall_grid, ext, (25.0, 50.0))

    hall_runs = [min_ms(hall_split, 1) for _ in range(max(3, args.repeat))]
    hall_ms = statistics.median(hall_runs)
    hall_cells = int(np.asarray(hall_split()).sum())
    print(
        f"  b. a 100 m hall split in two ({hall_cells:,} cells): {hall_ms:8.1f} ms median, "
        f"{min(hall_runs):.1f} ms fastest ({hall_ms / label_ms:.2f}x the full label; target <= 100 ms)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
