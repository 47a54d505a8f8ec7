"""Open curves: a recording whose end is far from its start teaches a line, not an area.

A person teaches a line border with the cube like a polygon: green, walk the line (the robot
follows), blue at its end, then show red where the robot must keep off. What red shows decides
the kind (``line_border``):

Distances are measured to the *full line*: the taught line and its straight continuation beyond
both ends (``continued``), so a point beyond an end is on one side of it or on it, never
"undecided past the end".

* **wall**: red held *on the line or straight on from its end* (within ``on_line_m`` of the full
  line), typically where the robot stopped, straight ahead of it ("the line goes on: keep off
  the line itself"): the line is kept off, ``wall_width_m`` wide, its ends extended to the walls
  (``core.kinds.wall``).
* **split**: red put down clearly to one side (at least ``side_margin_m`` from the full line):
  the line's ends are extended to the walls and the part of the room on red's side is kept off
  (``core.kinds.split``).
* anything else is ambiguous and the teaching fails with the reason: red between the two bands,
  or the keep-off indications (the configured method's keep-off point and the other methods')
  disagreeing on wall or split, or on the side.

Pure functions of their inputs (no clock, no I/O), as the rest of the teaching layer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..core.geometry import FloatArray, as_points, perimeter, point_segment_distances, simplify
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
    """How an open recording becomes a wall or a split (metres).

    ``enabled``: off by default. A person who means to teach an area but does not come back to
    the start (the cube hidden at the end, a hurried finish) records an open path, and taking it
    for a line would report ``done`` with the wrong region kept off; with lines off, that
    recording fails with a reason instead. Turn it on where people are taught to show lines."""

    enabled: bool = False
    open_distance_m: float = OPEN_CURVE_DISTANCE_M
    # A shorter recording is an open line too when it is nearly straight: its ends at least
    # ``short_open_m`` apart and at least ``straight_fraction`` of its length (simplified within
    # ``simplify_m``, so jitter does not count). A wall across a doorway records only 0.3-0.6 m:
    # the robot begins at the line's first point and stops its follow distance short of the
    # cube held at the far jamb. A loop that stops short of its start is never that straight.
    short_open_m: float = 0.3
    straight_fraction: float = 0.8
    on_line_m: float = 0.2
    side_margin_m: float = 0.4
    extend_m: float = DEFAULT_EXTEND_M
    wall_width_m: float = DEFAULT_WALL_WIDTH_M
    # The recorded path is simplified to the line within this (m): coarser than a polygon's, so
    # the end segments, whose directions the extension to the walls follows, are not jitter.
    simplify_m: float = 0.05

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ConfigError(f"LineRules.enabled: expected true or false, got {self.enabled!r}")
        for name in ("open_distance_m", "short_open_m", "on_line_m", "side_margin_m", "extend_m", "wall_width_m",
                     "simplify_m"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                raise ConfigError(f"LineRules.{name}: expected a number > 0, got {v!r}")
        if not (isinstance(self.straight_fraction, (int, float)) and 0.0 < self.straight_fraction <= 1.0):
            raise ConfigError(
                f"LineRules.straight_fraction: expected a fraction in (0, 1], got {self.straight_fraction!r}"
            )
        if self.side_margin_m <= self.on_line_m:
            raise ConfigError(
                f"LineRules.side_margin_m: expected more than on_line_m = {self.on_line_m:g}, "
                f"got {self.side_margin_m:g}"
            )


def is_open_curve(path: ArrayLike, rules: LineRules | None = None) -> bool:
    """Whether the recording is an open line (``LineRules``): its end at least
    ``open_distance_m`` from its start, or a shorter, nearly straight one."""
    r = rules or LineRules()
    p = as_points(path)
    if len(p) < 2:
        return False
    gap = math.hypot(*(p[-1] - p[0]))
    if gap >= r.open_distance_m:
        return True
    if gap < r.short_open_m:
        return False
    return gap >= r.straight_fraction * perimeter(simplify(p, r.simplify_m, closed=False), closed=False)


def line_from_path(path: ArrayLike, tolerance_m: float, what: str = "recorded path") -> FloatArray:
    """The recorded open path simplified to a line (RDP, open); BorderError when it is too short
    to be a line."""
    p = as_points(path)
    if len(p) < 2:
        raise BorderError(f"{what}: expected at least 2 points for a line, got {len(p)}")
    line = simplify(p, tolerance_m, closed=False)
    if len(line) < 2 or math.hypot(*(line[-1] - line[0])) == 0.0:
        raise BorderError(f"{what}: the line has no length")
    # The end segments give the directions the ends are extended (and continued) in: a short
    # last hook (the robot's final creep) would point them astray, so it joins its neighbour.
    while len(line) > 2 and math.hypot(*(line[-1] - line[-2])) < _MIN_END_SEGMENT_M:
        line = np.delete(line, -2, axis=0)
    while len(line) > 2 and math.hypot(*(line[1] - line[0])) < _MIN_END_SEGMENT_M:
        line = np.delete(line, 1, axis=0)
    return line


# End segments shorter than this (m) are merged into their neighbour (``line_from_path``).
_MIN_END_SEGMENT_M = 0.3

# How far the full line continues beyond each end (m): farther than any room.
_CONTINUATION_M = 100.0


def continued(line: ArrayLike) -> FloatArray:
    """The full line: ``line`` with its end segments continued straight for 100 m both ways."""
    q = as_points(line)
    d0 = q[0] - q[1]
    d1 = q[-1] - q[-2]
    d0 = d0 / max(float(np.hypot(*d0)), 1e-12)
    d1 = d1 / max(float(np.hypot(*d1)), 1e-12)
    return np.vstack([q[:1] + _CONTINUATION_M * d0, q, q[-1:] + _CONTINUATION_M * d1])


def distance_to_line(line: ArrayLike, point: ArrayLike) -> float:
    """Distance (m) from ``point`` to the full line (``continued``)."""
    full = continued(line)
    p = np.asarray(point, dtype=np.float64).reshape(1, 2)
    return float(point_segment_distances(p, full, closed=False)[0])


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
    distance = distance_to_line(line, keep_off)
    kx, ky = (float(v) for v in np.asarray(keep_off, dtype=np.float64).reshape(2))
    at = f"({kx:.2f}, {ky:.2f})"
    redo = "teach the line again and put the cube down"
    how = (f"on the line or straight on from its end (within {rules.on_line_m:g} m) for a wall, or at least "
           f"{rules.side_margin_m:g} m to one side of it for a split")
    if distance <= rules.on_line_m:
        kind = "wall"
    elif distance >= rules.side_margin_m:
        kind = "split"
    else:
        return (f"the keep-off point {at} is {distance:.2f} m from the line: neither on it nor clearly on "
                f"one side, so the kind is ambiguous; {redo} {how}")
    for name, q in others:
        other = distance_to_line(line, q)
        if kind == "wall" and other >= rules.side_margin_m:
            return (f"the keep-off indications disagree: the {method} keep-off point is on the line (a wall), "
                    f"the {name} one {other:.2f} m to its side (a split); {redo} in clear view")
        if kind == "split" and other <= rules.on_line_m:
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
        if distance_to_line(split.polyline, q) < rules.side_margin_m:
            continue
        cx, cy = prior.cell_from_world(np.asarray(q, dtype=np.float64).reshape(1, 2))[0]
        if 0 <= cx < prior.width and 0 <= cy < prior.height and passable[cy, cx] and not region[cy, cx]:
            return (f"the keep-off indications disagree (the {method} and {name} keep-off points lie on "
                    f"different sides of the line); {redo} in clear view, well to the side to keep off")
    return split
