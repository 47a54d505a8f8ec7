"""Open curves: a recording whose end is far from its start teaches a line, not an area.

A person teaches a line border with the cube like a polygon: green, walk the line (the robot
follows), blue at its end, then show red where the robot must keep off. What red shows decides
the kind (``line_border``):

* **split**: red put down clearly on one side of the line (at least ``side_margin_m`` from it,
  and beside it, not beyond one of its ends): the line's ends are extended to the walls and the
  part of the room on red's side is kept off (``core.kinds.split``).
* **wall**: red put down *on the line* (within ``on_line_m`` of it), "standing on the line":
  the line itself is kept off, ``wall_width_m`` wide, its ends extended to the walls
  (``core.kinds.wall``).
* anything else is ambiguous and the teaching fails with the reason: red between the two bands,
  beyond an end of the line, or the keep-off indications (the configured method's keep-off point
  and the other methods') disagreeing on wall or split, or on the side.

Pure functions of their inputs (no clock, no I/O), as the rest of the teaching layer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..core.geometry import FloatArray, as_points, simplify
from ..core.grid import OccupancyGrid
from ..core.kinds.common import DEFAULT_EXTEND_M
from ..core.kinds.split import Split, make_split
from ..core.kinds.wall import DEFAULT_WALL_WIDTH_M, Wall, make_wall
from ..core.lines import passable_cells
from ..errors import BorderError, ConfigError

# The later system's rule (a curve counts as closed when its ends are less than 1 m apart).
OPEN_CURVE_DISTANCE_M = 1.0


@dataclass(frozen=True)
class LineRules:
    """How an open recording becomes a wall or a split (metres)."""

    open_distance_m: float = OPEN_CURVE_DISTANCE_M
    on_line_m: float = 0.2
    side_margin_m: float = 0.4
    extend_m: float = DEFAULT_EXTEND_M
    wall_width_m: float = DEFAULT_WALL_WIDTH_M

    def __post_init__(self) -> None:
        for name in ("open_distance_m", "on_line_m", "side_margin_m", "extend_m", "wall_width_m"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                raise ConfigError(f"LineRules.{name}: expected a number > 0, got {v!r}")
        if self.side_margin_m <= self.on_line_m:
            raise ConfigError(
                f"LineRules.side_margin_m: expected more than on_line_m = {self.on_line_m:g}, "
                f"got {self.side_margin_m:g}"
            )


def is_open_curve(path: ArrayLike, open_distance_m: float = OPEN_CURVE_DISTANCE_M) -> bool:
    """Whether the recording's end is at least ``open_distance_m`` from its start."""
    p = as_points(path)
    return len(p) >= 2 and math.hypot(*(p[-1] - p[0])) >= open_distance_m


def line_from_path(path: ArrayLike, tolerance_m: float, what: str = "recorded path") -> FloatArray:
    """The recorded open path simplified to a line (RDP, open); BorderError when it is too short
    to be a line."""
    p = as_points(path)
    if len(p) < 2:
        raise BorderError(f"{what}: expected at least 2 points for a line, got {len(p)}")
    line = simplify(p, tolerance_m, closed=False)
    if len(line) < 2 or math.hypot(*(line[-1] - line[0])) == 0.0:
        raise BorderError(f"{what}: the line has no length")
    return line


@dataclass(frozen=True)
class Placement:
    """Where a keep-off point lies relative to an open line: ``distance`` (m) to it, and
    ``beyond_end`` when its nearest point on the line is an end it lies past."""

    distance: float
    beyond_end: bool


def placement(line: ArrayLike, point: ArrayLike) -> Placement:
    q = as_points(line)
    p = np.asarray(point, dtype=np.float64).reshape(2)
    a, b = q[:-1], q[1:]
    ab = b - a
    den = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
    t = np.einsum("ij,ij->i", p - a, ab) / den
    tc = np.clip(t, 0.0, 1.0)
    d = np.hypot(*(a + tc[:, None] * ab - p).T)
    k = int(np.argmin(d))
    beyond = (k == 0 and t[0] < 0.0) or (k == len(a) - 1 and t[-1] > 1.0)
    return Placement(float(d[k]), bool(beyond))


def line_border(
    line: ArrayLike,
    keep_off: ArrayLike,
    prior: OccupancyGrid | None,
    rules: LineRules,
    others: Sequence[tuple[str, FloatArray]] = (),
    method: str = "keep-off",
    **common: Any,
) -> Wall | Split | str:
    """The wall or split an open ``line`` and the keep-off point ``keep_off`` teach (see the
    module docstring), or the reason (a str) why they teach none. ``others``: (name, point) of
    the other keep-off methods' points, which must not contradict it. ``common``: the border's
    common fields (value, created, source, meta)."""
    place = placement(line, keep_off)
    redo = "teach the line again and put the cube down"
    how = (f"on the line (within {rules.on_line_m:g} m) for a wall, or at least {rules.side_margin_m:g} m "
           "to one side of it for a split")
    if place.distance <= rules.on_line_m:
        kind = "wall"
    elif place.distance >= rules.side_margin_m and not place.beyond_end:
        kind = "split"
    elif place.beyond_end and place.distance > rules.on_line_m:
        return f"the keep-off point lies beyond an end of the line, so its side is ambiguous; {redo} {how}"
    else:
        return (f"the keep-off point is {place.distance:.2f} m from the line: neither on it nor clearly on "
                f"one side, so the kind is ambiguous; {redo} {how}")
    for name, q in others:
        other = placement(line, q)
        if kind == "wall" and other.distance >= rules.side_margin_m:
            return (f"the keep-off indications disagree: the {method} keep-off point is on the line (a wall), "
                    f"the {name} one {other.distance:.2f} m to its side (a split); {redo} in clear view")
        if kind == "split" and other.distance <= rules.on_line_m:
            return (f"the keep-off indications disagree: the {method} keep-off point is to one side of the line "
                    f"(a split), the {name} one on it (a wall); {redo} in clear view")
    if kind == "wall":
        # The person stood on the line: there is nothing to keep off but the line itself.
        grid = prior
        try:
            if grid is None:
                return Wall(as_points(line), rules.wall_width_m, **common)
            return make_wall(grid, line, rules.wall_width_m, rules.extend_m, **common)
        except BorderError as exc:
            return str(exc)
    if prior is None:
        return "a split needs the map (its region is bounded by the map's walls); teach it with a prior map"
    try:
        split = make_split(prior, line, keep_off, rules.extend_m, **common)
    except BorderError as exc:
        return str(exc)
    region = split.region(prior)
    passable = passable_cells(prior)
    for name, q in others:
        if placement(split.polyline, q).distance < rules.side_margin_m:
            continue
        cx, cy = prior.cell_from_world(np.asarray(q, dtype=np.float64).reshape(1, 2))[0]
        if 0 <= cx < prior.width and 0 <= cy < prior.height and passable[cy, cx] and not region[cy, cx]:
            return (f"the keep-off indications disagree (the {method} and {name} keep-off points lie on "
                    f"different sides of the line); {redo} in clear view, well to the side to keep off")
    return split
