"""The line-border evaluation: walls and splits taught with the cube in simulation.

Eleven line borders (``LINE_BORDERS``): three splits and two walls across the built-in lab, a split
of the tb3_sandbox arena, three walls across gaps of the depot (two maps of nav2_bringup,
shipped in the package): the two aisles between the east ends of the shelf rows and the building's
wall, and the 1.65 m gap between two shelf blocks; and walls across a 0.9 m and a 1.2 m doorway of
the lab split by a partition (maps made here, shipped in the package). Each line is drawn short of the walls (the
teaching extends its ends to them). Each is taught in ``trials`` trials (start pose and seed vary)
and scored:

* a split by its **region IoU**: the cells the learned split keeps off against those the true
  split keeps off (the true line with its ends extended to the walls by the same rules);
* a wall by whether it **closes the opening** (the two probe points either side of it, joined by
  a free 4-connected path on the prior, are not on the posterior) and by the **deviation** of
  the taught line (as taught, its ends not extended) from the true one (mean and max, m). The
  lab's walls cut the room in two, so the path is looked for over the whole map; a depot wall
  closes one gap of an open hall (the hall stays connected round the shelves), so the path is
  looked for only within the wall's ``box`` round the gap: from jamb to jamb (the box reaches
  into both) and a little past the probes either side.

A failed teaching scores region IoU 0 and "not closed". Run with ``vborders evaluate-lines``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from scipy import ndimage

from ..core.grid import OCCUPIED_THRESHOLD, OccupancyGrid
from ..sim.runner import TrialResult, run_scenario
from ..sim.scenario import scenario_from_dict


@dataclass(frozen=True)
class LineBorder:
    """One line border of the evaluation: ``line`` (N, 2) m, ``kind`` wall or split, ``side``
    (left or right, splits), the robot's ``starts`` (x, y, yaw) per trial, and for walls two
    ``probes`` either side of the opening and optionally the ``box`` (x0, y0, x1, y1, m) the
    opening's closure is judged in (None: the whole map; see ``opening_closed``)."""

    name: str
    map: str
    kind: str
    line: tuple[tuple[float, float], ...]
    starts: tuple[tuple[float, float, float], ...]
    side: str = ""
    probes: tuple[tuple[float, float], tuple[float, float]] | None = None
    box: tuple[float, float, float, float] | None = None


# The TurtleBot3 sandbox and the depot of nav2_bringup, shipped in the package (data/maps/PROVENANCE.txt).
TB3_SANDBOX = "package:maps/tb3_sandbox.yaml"
DEPOT = "package:maps/depot.yaml"
# The built-in lab split in two by a 10 cm partition (x 3.0-3.1 m) with one doorway, 0.9 m
# (y 1.2-2.1 m) or 1.2 m (y 1.05-2.25 m) wide (PROVENANCE.txt says how they were made).
DOORWAY_090 = "package:maps/lab_doorway_090.yaml"
DOORWAY_120 = "package:maps/lab_doorway_120.yaml"


def map_reference(name: str) -> str:
    """A line border's map for the scenario: lab, or the path of a map shipped in the package."""
    if name.startswith("package:"):
        return str(resources.files("virtual_borders") / "data" / name.removeprefix("package:"))
    return name


LINE_BORDERS: tuple[LineBorder, ...] = (
    LineBorder("lab_split_left", "lab", "split", ((3.5, 0.5), (3.5, 2.9)),
               ((4.5, 1.0, math.pi), (4.8, 1.6, 2.5), (4.2, 2.2, -2.5), (5.0, 1.2, 3.0), (4.4, 0.8, 2.0)),
               side="left"),
    LineBorder("lab_split_right", "lab", "split", ((2.6, 0.5), (2.6, 2.7)),
               ((1.5, 1.0, 0.0), (1.3, 1.8, 0.3), (1.7, 2.3, -0.4), (1.2, 1.3, 0.5), (1.8, 0.9, 0.8)),
               side="right"),
    LineBorder("lab_split_lengthwise", "lab", "split", ((1.0, 1.75), (5.0, 1.75)),
               ((1.0, 0.9, 1.6), (1.5, 0.8, 2.0), (0.9, 2.5, -1.6), (2.0, 2.6, -2.5), (1.6, 1.0, 1.2)),
               side="right"),
    LineBorder("lab_wall_across", "lab", "wall", ((4.0, 0.6), (4.0, 2.6)),
               ((5.0, 1.2, math.pi), (4.9, 2.0, 2.8), (5.1, 1.6, -2.8), (4.8, 1.0, 2.6), (5.0, 2.3, 3.1)),
               probes=((3.0, 1.5), (5.0, 1.5))),
    LineBorder("tb3_split_arena", TB3_SANDBOX, "split", ((-1.0, -1.7), (1.0, -1.7)),
               ((-1.6, -1.35, -0.3), (-1.5, -1.6, 0.2), (-1.4, -1.75, -0.6), (-1.7, -1.5, 0.0), (-1.3, -1.45, 0.4)),
               side="right"),
    LineBorder("lab_wall_lengthwise", "lab", "wall", ((1.5, 2.2), (4.5, 2.2)),
               ((1.4, 1.2, 1.6), (1.0, 1.0, 1.2), (2.0, 1.2, 2.0), (1.2, 2.7, -1.6), (2.5, 2.6, -2.6)),
               probes=((3.0, 1.2), (3.0, 2.7))),
    # The depot (30.2 m x 15.35 m at 5 cm): two rows of five shelf blocks (y 2.5-3.85 and
    # 4.95-6.2 m), each outlined by occupied cells (their grey inside loads as free). Between the
    # east block of each row (its east side at x 27.15 m) and the building's east wall (x 30.05 m)
    # runs a 2.9 m aisle; each wall below closes one. The robot starts in the open south or north
    # of the line, near its first point, facing it.
    LineBorder("depot_wall_aisle_east", DEPOT, "wall", ((27.6, 3.2), (29.3, 3.2)),
               ((27.8, 2.3, 1.6), (28.2, 2.2, 2.2), (27.5, 2.0, 1.2), (27.8, 4.2, -1.6), (28.3, 4.3, -2.3)),
               probes=((28.5, 2.8), (28.5, 3.6)), box=(27.1, 2.65, 30.2, 3.75)),
    LineBorder("depot_wall_aisle_east_upper", DEPOT, "wall", ((27.65, 5.6), (29.3, 5.6)),
               ((27.8, 4.5, 1.6), (28.2, 4.4, 2.2), (27.6, 4.4, 1.2), (27.8, 6.7, -1.6), (28.3, 6.8, -2.3)),
               probes=((28.5, 5.2), (28.5, 6.0)), box=(27.15, 5.05, 30.2, 6.1)),
    # The 1.65 m gap between the first two blocks of the south row (jambs at x 16.05 and 17.7 m).
    LineBorder("depot_wall_shelf_gap", DEPOT, "wall", ((16.6, 3.2), (17.6, 3.2)),
               ((16.8, 2.2, 1.6), (17.2, 2.0, 2.0), (16.4, 2.3, 1.2), (16.9, 3.9, -1.6), (17.3, 4.2, -2.2)),
               probes=((17.1, 2.9), (17.1, 3.5)), box=(16.0, 2.7, 17.75, 3.7)),
    # A wall across a doorway, drawn 0.15 m short of both jambs. Led to one side of it, the
    # robot hardly moves while the person carries the cube to the other jamb. It starts in the
    # right-hand room, facing the doorway.
    LineBorder("lab_wall_doorway_090", DOORWAY_090, "wall", ((3.05, 1.35), (3.05, 1.95)),
               ((4.0, 1.15, 2.36), (4.0, 1.25, 2.36), (4.1, 1.35, 2.6), (4.2, 1.6, 3.0), (3.9, 1.0, 2.2)),
               probes=((2.5, 1.65), (3.6, 1.65))),
    LineBorder("lab_wall_doorway_120", DOORWAY_120, "wall", ((3.05, 1.2), (3.05, 2.1)),
               ((4.0, 1.0, 2.36), (4.0, 1.1, 2.36), (4.1, 1.2, 2.6), (4.2, 1.5, 3.0), (3.9, 0.9, 2.2)),
               probes=((2.5, 1.65), (3.6, 1.65))),
)


@dataclass(frozen=True)
class LineTrial:
    """One scored trial: ``region_iou`` (splits), ``closed`` (walls), ``deviation_m`` (mean, max)."""

    border: str
    kind: str
    trial: int
    success: bool
    reason: str
    learned_kind: str | None
    region_iou: float
    closed: bool | None
    deviation_m: tuple[float, float] | None
    sim_time_s: float


def line_scenario(border: LineBorder, trial: int, interface: str, style: str) -> dict[str, Any]:
    """The scenario document of trial ``trial`` (0-based) of ``border``."""
    doc: dict[str, Any] = {
        "name": f"{border.name}_{trial + 1}",
        "map": map_reference(border.map),
        "kind": border.kind,
        "border": [list(p) for p in border.line],
        "start_pose": list(border.starts[trial % len(border.starts)]),
        "seed": 1000 + trial,
        "interface": interface,
        "teacher": {"style": style},
        "time_limit_s": 300,
    }
    if border.kind == "split":
        doc["keep_off"] = border.side
    return doc


def opening_closed(
    prior: OccupancyGrid,
    posterior: OccupancyGrid,
    probes: tuple[tuple[float, float], ...],
    box: tuple[float, float, float, float] | None = None,
) -> bool:
    """Whether the probes, joined by a free 4-connected path on the prior, are not on the
    posterior. With ``box`` (x0, y0, x1, y1, m) only paths within the cells the box touches
    it count: closing one gap of an open hall leaves the hall connected round the shelves, so
    the whole map would never call it closed. Probes outside the box are an error."""
    cells = prior.cell_from_world(np.asarray(probes, dtype=np.float64))
    rows, cols = slice(0, prior.height), slice(0, prior.width)
    if box is not None:
        x0, y0, x1, y1 = box
        # The cells holding the two corners and those between (cell_from_world floors).
        (c0, r0), (c1, r1) = prior.cell_from_world(np.array([[x0, y0], [x1, y1]], dtype=np.float64))
        c0, r0 = max(c0, 0), max(r0, 0)
        c1, r1 = min(c1, prior.width - 1), min(r1, prior.height - 1)
        inside = (cells[:, 0] >= c0) & (cells[:, 0] <= c1) & (cells[:, 1] >= r0) & (cells[:, 1] <= r1)
        if not np.all(inside):
            raise ValueError(f"opening_closed: the probes {probes} do not lie in the box {box}")
        rows, cols = slice(r0, r1 + 1), slice(c0, c1 + 1)
        cells = cells - np.array([c0, r0])

    def joined(grid: OccupancyGrid) -> bool:
        d = grid.data[rows, cols]
        labels, _ = ndimage.label((d >= 0) & (d < OCCUPIED_THRESHOLD))
        ids = {int(labels[cy, cx]) for cx, cy in cells}
        return len(ids) == 1 and 0 not in ids

    return joined(prior) and not joined(posterior)


def score(border: LineBorder, trial: int, result: TrialResult) -> LineTrial:
    learned = result.border if result.success else None
    closed = None
    if border.kind == "wall" and border.probes is not None:
        closed = learned is not None and opening_closed(result.prior, result.posterior, border.probes, border.box)
    iou = result.region_iou if learned is not None and border.kind == "split" else 0.0
    return LineTrial(border.name, border.kind, trial + 1, bool(result.success), str(result.reason),
                     None if learned is None else learned.kind, float(iou), closed,
                     result.border_deviation_m if learned is not None else None, float(result.sim_time_s))


def evaluate_lines(
    trials: int = 5,
    interface: str = "ideal",
    style: str = "walk",
    borders: tuple[LineBorder, ...] = LINE_BORDERS,
    progress: Callable[[LineTrial], None] | None = None,
) -> list[LineTrial]:
    """Teach every line border ``trials`` times; the scored trials in order."""
    out = []
    for border in borders:
        for k in range(trials):
            result = run_scenario(scenario_from_dict(line_scenario(border, k, interface, style), base_dir=Path.cwd()))
            row = score(border, k, result)
            out.append(row)
            if progress is not None:
                progress(row)
    return out


def line_table(rows: list[LineTrial]) -> str:
    """The markdown table: per border, successes, mean / min region IoU (splits), openings closed
    (walls) and the mean / max line deviation."""
    lines = [
        "| border | kind | trials | success | region IoU mean (min) | opening closed | line deviation mean / max |",
        "|---|---|---|---|---|---|---|",
    ]
    names = list(dict.fromkeys(r.border for r in rows))
    for name in names:
        rs = [r for r in rows if r.border == name]
        kind = rs[0].kind
        ok = sum(r.success for r in rs)
        if kind == "split":
            ious = [r.region_iou for r in rs]
            iou = f"{np.mean(ious):.3f} ({min(ious):.3f})"
            closed = "–"
        else:
            iou = "–"
            closed = f"{sum(bool(r.closed) for r in rs)} / {len(rs)}"
        devs = [r.deviation_m for r in rs if r.deviation_m is not None]
        dev = f"{100 * np.mean([d[0] for d in devs]):.1f} / {100 * max(d[1] for d in devs):.1f} cm" if devs else "–"
        lines.append(f"| {name} | {kind} | {len(rs)} | {ok} / {len(rs)} | {iou} | {closed} | {dev} |")
    fails = [r for r in rows if not r.success]
    if fails:
        lines.append("")
        lines.append("Failed trials: " + "; ".join(f"{r.border} #{r.trial}: {r.reason}" for r in fails))
    return "\n".join(lines) + "\n"
