"""Draw one picture per border kind for the README (docs/kinds/*.png).

The map is the built-in lab with a partition and a 0.9 m doorway added at x = 3 m. Each picture
shows the prior (grey: walls, light: free, white: unknown), the cells the kind keeps off (red) or
the speed zone (orange), and the border as given (black) with its keep-off seed (magenta).

Run: .venv/bin/python docs/kinds/make_pictures.py
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from virtual_borders import (  # noqa: E402
    Border,
    SpeedLimit,
    TaughtBorder,
    Zone,
    make_split,
    make_wall,
    virtual_mask,
)
from virtual_borders.core.grid import OCCUPIED, OccupancyGrid  # noqa: E402
from virtual_borders.core.kinds.zone import speed_zones  # noqa: E402
from virtual_borders.sim.lab import build_lab  # noqa: E402

HERE = Path(__file__).resolve().parent


def lab_with_door() -> OccupancyGrid:
    lab = build_lab().grid
    data = lab.data.copy()
    cells = np.argwhere(np.ones(lab.shape, dtype=bool))[:, ::-1]
    x, y = (c.reshape(lab.shape) for c in lab.world_from_cell(cells).T)
    partition = (x > 3.0) & (x < 3.1) & (y > -0.01) & (y < 3.51) & ~((y > 1.2) & (y < 2.1))
    data[partition & (data >= 0)] = OCCUPIED
    return lab.with_data(data)


def draw(grid: OccupancyGrid, border: TaughtBorder, title: str, name: str) -> None:
    d = grid.data
    rgb = np.ones(grid.shape + (3,))
    rgb[d >= 65] = (0.35, 0.35, 0.35)
    rgb[(d >= 0) & (d < 65)] = (0.93, 0.93, 0.90)
    kept = virtual_mask(grid, [border])
    rgb[kept] = 0.45 * rgb[kept] + 0.55 * np.array([0.9, 0.1, 0.1])
    for cells, _ in speed_zones(grid, [border]):
        rgb[cells] = 0.45 * rgb[cells] + 0.55 * np.array([1.0, 0.55, 0.0])
    o, r = grid.origin, grid.resolution
    extent = (o.x, o.x + grid.width * r, o.y, o.y + grid.height * r)
    fig, ax = plt.subplots(figsize=(6.4, 3.9), dpi=100)
    ax.imshow(rgb, origin="lower", extent=extent, interpolation="nearest")
    if isinstance(border, (Border, Zone)):
        ring = np.vstack([border.polygon, border.polygon[:1]])
        ax.plot(ring[:, 0], ring[:, 1], "k-", lw=1.5)
    else:
        line = border.polyline  # type: ignore[attr-defined]
        drawn = border.drawn  # type: ignore[attr-defined]
        ax.plot(line[:, 0], line[:, 1], "k:", lw=1.5, label="extended to the walls")
        ax.plot(drawn[:, 0], drawn[:, 1], "k-", lw=2.0, label="as drawn")
        ax.legend(loc="lower right", fontsize=8)
    seed = getattr(border, "seed", None)
    if seed is not None:
        ax.plot([seed[0]], [seed[1]], "o", color=(0.9, 0.0, 0.9), ms=7)
    if isinstance(border, Zone):
        cx, cy = border.polygon.mean(axis=0)
        ax.text(cx, cy, str(border.limit), ha="center", va="center", fontsize=11, weight="bold")
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    fig.tight_layout()
    fig.savefig(HERE / name)
    plt.close(fig)
    print(f"wrote {HERE / name}")


def main() -> None:
    grid = lab_with_door()
    polygon = Border(np.array([[3.6, 0.8], [5.0, 0.8], [5.0, 2.4], [3.6, 2.4]]), np.array([4.3, 1.6]))
    wall = make_wall(grid, [[3.05, 1.45], [3.05, 1.85]], 0.1, extend_m=1.0)
    split = make_split(grid, [[1.6, 0.3], [1.6, 2.6]], (1.0, 1.5), extend_m=1.0)
    zone = Zone(np.array([[3.5, 0.7], [5.2, 0.7], [5.2, 2.6], [3.5, 2.6]]), SpeedLimit.parse("30%"))
    draw(grid, polygon, "polygon: the side of the border the seed is on is kept off", "polygon.png")
    draw(grid, wall, "wall: a line with a width, ends extended to the door jambs", "wall.png")
    draw(grid, split, "split: the line's ends reach the walls; the seed's side is kept off", "split.png")
    draw(grid, zone, "zone: speed limited to 30 % (the occupancy map is unchanged)", "zone.png")


if __name__ == "__main__":
    main()
