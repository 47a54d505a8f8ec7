"""The evaluation dataset: the paper's 10 borders of 4, 5, …, 13 m in the built-in lab, 5 trials each.
A dataset file of one's own may also name another map (``map``: a map_server YAML, relative to
the file); its trials are checked against that map when it is read.

The paper (Sprute et al. 2017, section V) taught 10 borders of perimeter 4..13 m, convex and
non-convex, 5 times each from different start positions. Its polygons are not published, so the
ones here are made by ``make_dataset`` from the shape templates in ``MAP_SPECS``:

* each template is scaled about its bounding-box centre so that its perimeter is the target
  exactly (scaling multiplies a perimeter by the factor, so this is a division, not a search);
* its bounding box is centred on the spec's ``centre`` (chosen, on a 5 cm lattice, where the
  border keeps about the most clearance to the furniture), and it must keep at least
  ``DatasetConfig.clearance_m`` (robot radius 0.18 m plus margin) from every occupied cell;
* "drivable" also means no narrow feature: two border points farther apart than
  ``feature_arc_m`` along the border are at least ``feature_width_m`` apart in the plane, so a
  notch or an arm is wide enough for the robot to turn in;
* the border is rotated to start in the middle of its longest edge, where the teacher leads the
  robot in and where the recorded loop closes on a straight line rather than in a corner;
* the 5 start poses per map are on free floor (``start_clearance_m`` from furniture), away from
  the border, 1..3 m from its first vertex with a clear straight drive there, spread out by
  farthest-point selection, facing within 90 degrees of the first vertex with free floor
  ``start_view_m`` ahead (where the person stands with the cube to begin); seeds are
  ``100 · length + trial`` (401..405, …, 1301..1305).

Everything is deterministic: the generator uses a ``numpy.random.Generator`` seeded by the target
length. ``write_dataset`` writes one YAML file per map (``vborders dataset DIR``); the committed
files are package data in ``virtual_borders/data/evaluation`` and a test checks that they equal
what the generator makes.

A dataset file is a scenario file (see ``virtual_borders.sim.scenario``) with one extra key,
``trials``: a list of ``{start_pose, seed}``. Its top-level ``start_pose`` and ``seed`` are those
of trial 1, so the file without ``trials`` is the scenario of trial 1.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from ..core.border import KeepOffSide
from ..core.geometry import (
    FloatArray,
    Pose2D,
    distinct_vertices,
    perimeter,
    point_segment_distances,
    points_in_polygon,
    resample_polyline,
    signed_area,
)
from ..core.grid import OccupancyGrid
from ..errors import ConfigError
from ..io.atomic import atomic_write_text, ensure_dir

# Cells at or above this are obstacles (nav2's default occupied threshold, as the simulator uses).
OBSTACLE_THRESHOLD = 65
LENGTH_TOLERANCE = 0.02
DATASET_PACKAGE_DIR = ("data", "evaluation")


class ShapeKind(Enum):
    RECTANGLE = "rectangle"
    CONVEX = "convex polygon"
    L_SHAPE = "L"
    T_SHAPE = "T"
    NOTCH = "notched rectangle"
    U_SHAPE = "U"

    @property
    def convex(self) -> bool:
        return self in (ShapeKind.RECTANGLE, ShapeKind.CONVEX)


@dataclass(frozen=True)
class MapSpec:
    """One border of the dataset: the target perimeter (m), where its bounding box is centred
    (map frame, m), a template polygon (metres, any position and scale near the final one), the
    side to keep off and the walking direction."""

    target_length_m: float
    centre: tuple[float, float]
    kind: ShapeKind
    template: tuple[tuple[float, float], ...]
    keep_off: KeepOffSide
    clockwise: bool
    description: str

    @property
    def name(self) -> str:
        return f"border_{round(self.target_length_m):02d}m"


def _rect(w: float, h: float) -> tuple[tuple[float, float], ...]:
    return ((0.0, 0.0), (w, 0.0), (w, h), (0.0, h))


# Templates are drawn near their final size; every arm, bar, leg and notch is >= 0.7 m wide so the
# robot can turn in it (see DatasetConfig.feature_width_m). Five are non-convex, five keep off the
# inside (keep-off areas) and five the outside (working areas).
MAP_SPECS: tuple[MapSpec, ...] = (
    MapSpec(4.0, (3.25, 1.50), ShapeKind.RECTANGLE, _rect(1.2, 0.8), KeepOffSide.INSIDE, False,
            "a 1.2 m x 0.8 m rectangle, e.g. a rug to keep off"),
    MapSpec(5.0, (3.35, 1.70), ShapeKind.CONVEX, ((0.0, 0.0), (1.6, 0.0), (1.8, 0.7), (0.8, 1.25), (-0.2, 0.7)),
            KeepOffSide.OUTSIDE, True, "a pentagon, a small working area"),
    MapSpec(6.0, (3.65, 1.55), ShapeKind.L_SHAPE,
            ((0.0, 0.0), (1.8, 0.0), (1.8, 0.7), (1.0, 0.7), (1.0, 1.2), (0.0, 1.2)),
            KeepOffSide.INSIDE, False, "an L, arms 1.0 m and 0.7 m wide"),
    MapSpec(7.0, (3.35, 1.50), ShapeKind.CONVEX,
            ((0.5, 0.0), (1.9, 0.0), (2.4, 0.75), (1.9, 1.5), (0.5, 1.5), (0.0, 0.75)),
            KeepOffSide.OUTSIDE, False, "a hexagon"),
    MapSpec(8.0, (3.80, 1.50), ShapeKind.T_SHAPE,
            ((0.0, 0.9), (0.75, 0.9), (0.75, 0.0), (1.65, 0.0), (1.65, 0.9), (2.4, 0.9), (2.4, 1.6), (0.0, 1.6)),
            KeepOffSide.INSIDE, True, "a T, bar 0.7 m and stem 0.9 m wide"),
    MapSpec(9.0, (3.05, 1.45), ShapeKind.CONVEX,
            ((0.4, 0.0), (2.6, 0.0), (3.0, 0.4), (3.0, 1.1), (2.6, 1.5), (0.4, 1.5), (0.0, 1.1), (0.0, 0.4)),
            KeepOffSide.OUTSIDE, True, "a rectangle with chamfered corners"),
    MapSpec(10.0, (3.05, 1.45), ShapeKind.NOTCH,
            ((0.0, 0.0), (3.0, 0.0), (3.0, 1.6), (2.0, 1.6), (2.0, 1.2), (1.0, 1.2), (1.0, 1.6), (0.0, 1.6)),
            KeepOffSide.INSIDE, False, "a rectangle with a 1.0 m x 0.4 m notch"),
    MapSpec(11.0, (3.05, 1.45), ShapeKind.RECTANGLE, _rect(3.6, 1.9), KeepOffSide.OUTSIDE, False,
            "a 3.6 m x 1.9 m rectangle, a large working area"),
    MapSpec(12.0, (2.95, 1.45), ShapeKind.L_SHAPE,
            ((0.0, 0.0), (4.0, 0.0), (4.0, 1.0), (1.6, 1.0), (1.6, 2.0), (0.0, 2.0)),
            KeepOffSide.INSIDE, True, "a large L, arms 1.6 m and 1.0 m wide"),
    MapSpec(13.0, (2.95, 1.55), ShapeKind.U_SHAPE,
            ((0.0, 0.0), (4.0, 0.0), (4.0, 1.6), (2.6, 1.6), (2.6, 0.7), (1.4, 0.7), (1.4, 1.6), (0.0, 1.6)),
            KeepOffSide.OUTSIDE, False, "a U, legs 1.4 m wide, notch 1.2 m x 0.9 m"),
)


@dataclass(frozen=True)
class DatasetConfig:
    """Generation settings (metres, radians). The defaults make the committed dataset."""

    clearance_m: float = 0.35
    feature_width_m: float = 0.7
    feature_arc_m: float = 1.5
    trials: int = 5
    start_clearance_m: float = 0.45
    start_border_gap_m: float = 0.4
    start_min_distance_m: float = 1.0
    start_max_distance_m: float = 3.0
    start_path_clearance_m: float = 0.3
    start_lattice_m: float = 0.1
    start_yaw_spread_rad: float = math.pi / 2
    # The person stands in front of the robot to begin: free floor ahead of the start pose, so
    # that a cube held at any lead distance of the sweep (up to 1.5 m) is not inside furniture.
    start_view_m: float = 1.6
    start_view_clearance_m: float = 0.25
    time_limit_s: float = 600.0


@dataclass(frozen=True)
class TrialSpec:
    """One trial of a map: 1-based ``index``, the robot's true start pose and the scenario seed."""

    index: int
    start_pose: Pose2D
    seed: int


@dataclass(frozen=True, eq=False)
class DatasetMap:
    """One border of the dataset with its trials. ``border`` (N, 2) metres, in the map frame of
    ``map_path`` (a map_server YAML), or of the built-in lab when that is None."""

    name: str
    target_length_m: float
    kind: ShapeKind
    keep_off: KeepOffSide
    border: FloatArray
    trials: tuple[TrialSpec, ...]
    description: str
    time_limit_s: float = 600.0
    source: Path | None = None
    map_path: Path | None = None

    @property
    def length_m(self) -> float:
        return perimeter(self.border)

    @property
    def convex(self) -> bool:
        return is_convex(self.border)

    def trial(self, index: int) -> TrialSpec:
        for t in self.trials:
            if t.index == index:
                return t
        raise ConfigError(f"{self.name}: expected a trial in 1..{len(self.trials)}, got {index}")

    def scenario_doc(self, trial: int, overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """The scenario document (as parsed from YAML) of trial ``trial`` (1-based), with
        ``overrides`` merged in section by section (e.g. ``{"noise": {"localization":
        {"sigma_xy_m": 0.0}}}`` or ``{"interface": "ideal"}``)."""
        t = self.trial(trial)
        doc: dict[str, Any] = {
            "name": f"{self.name}_t{t.index}",
            "map": "lab" if self.map_path is None else str(self.map_path),
            "border": [[float(x), float(y)] for x, y in self.border],
            "keep_off": self.keep_off.value,
            "start_pose": [t.start_pose.x, t.start_pose.y, t.start_pose.theta],
            "seed": t.seed,
            "time_limit_s": self.time_limit_s,
        }
        return deep_merge(doc, overrides or {})

    def scenario(self, trial: int, overrides: Mapping[str, Any] | None = None) -> Any:
        """The simulator's ``Scenario`` of one trial (see ``scenario_doc``)."""
        from ..sim.scenario import scenario_from_dict

        return scenario_from_dict(self.scenario_doc(trial, overrides), source=self.source)


def deep_merge(base: Mapping[str, Any], extra: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``extra`` merged in; nested mappings merge, everything else replaces."""
    out = copy.deepcopy(dict(base))
    for k, v in extra.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


# ----------------------------------------------------------------------------- geometry checks


def is_convex(polygon: FloatArray) -> bool:
    """True when every turn of the (simple) polygon has the same sign; collinear vertices pass."""
    p = distinct_vertices(polygon)
    a, b, c = p, np.roll(p, -1, axis=0), np.roll(p, -2, axis=0)
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - b[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - b[:, 0])
    cross = cross[np.abs(cross) > 1e-12]
    return bool(np.all(cross > 0) or np.all(cross < 0))


class Clearance:
    """Exact distance (m) from points to the nearest occupied cell square of a grid.

    Only occupied cells with a non-occupied 8-neighbour can be nearest to a free point (the
    straight line to the nearest one crosses no other occupied cell), so only those are kept."""

    def __init__(self, grid: OccupancyGrid) -> None:
        occ = np.asarray(grid.data >= OBSTACLE_THRESHOLD)
        pad = np.pad(occ, 1, constant_values=True)
        all_nb = np.ones_like(occ)
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                all_nb &= pad[1 + dy : 1 + dy + occ.shape[0], 1 + dx : 1 + dx + occ.shape[1]]
        iy, ix = np.nonzero(occ & ~all_nb)
        lo = grid.world_from_grid(np.column_stack([ix, iy]).astype(np.float64))
        # The lab's origin has no yaw; a rotated map would need the distance in cell coordinates.
        if abs(grid.origin.theta) > 1e-12:
            raise ConfigError("dataset: expected a map without origin yaw")
        self._lo = lo
        self._hi = lo + grid.resolution
        self._grid = grid
        self._field: NDArray[np.float64] | None = None

    def lower_bound(self, points: FloatArray) -> NDArray[np.float64]:
        """A cheap lower bound of ``of(points)``: the exact clearance of the containing cell's
        centre minus the half diagonal of a cell (the clearance is 1-Lipschitz)."""
        g = self._grid
        if self._field is None:
            iy, ix = np.mgrid[0 : g.height, 0 : g.width]
            centres = g.world_from_cell(np.column_stack([ix.ravel(), iy.ravel()]))
            self._field = self.of(centres).reshape(g.height, g.width)
        cells = g.cell_from_world(points)
        ok = g.in_bounds(cells)
        out = np.zeros(len(cells))
        out[ok] = self._field[cells[ok, 1], cells[ok, 0]] - g.resolution * math.sqrt(0.5)
        return out

    def of(self, points: FloatArray) -> NDArray[np.float64]:
        """Distances (N,) of points (N, 2) to the nearest occupied square (0 inside one)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        out = np.empty(len(p))
        lx, ly, hx, hy = self._lo[:, 0], self._lo[:, 1], self._hi[:, 0], self._hi[:, 1]
        chunk = max(1, 1_000_000 // max(1, len(lx)))
        for s in range(0, len(p), chunk):
            qx = p[s : s + chunk, 0:1]
            qy = p[s : s + chunk, 1:2]
            dx = np.maximum(np.maximum(lx - qx, qx - hx), 0.0)
            dy = np.maximum(np.maximum(ly - qy, qy - hy), 0.0)
            dx *= dx
            dy *= dy
            dx += dy
            out[s : s + chunk] = np.sqrt(dx.min(axis=1))
        return out


def narrowest_feature(polygon: FloatArray, arc_m: float, spacing: float = 0.02) -> float:
    """The smallest distance (m) between two border points more than ``arc_m`` apart along the
    border: how wide the narrowest notch, arm or neck is."""
    pts = resample_polyline(polygon, spacing)[:-1]
    seg = np.hypot(*np.diff(np.vstack([pts, pts[:1]]), axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)[:-1]])
    total = float(seg.sum())
    ds = np.abs(s[:, None] - s[None, :])
    ds = np.minimum(ds, total - ds)
    d = np.hypot(pts[:, None, 0] - pts[None, :, 0], pts[:, None, 1] - pts[None, :, 1])
    far = ds > arc_m
    return float(d[far].min()) if np.any(far) else math.inf


def drivability_problems(
    border: FloatArray,
    trials: Sequence[TrialSpec],
    grid: OccupancyGrid,
    config: DatasetConfig,
    clearance: Clearance | None = None,
) -> list[str]:
    """Why a border and its start poses are not drivable (empty: they are). ``clearance``: a
    ``Clearance`` of ``grid`` to reuse (it caches a distance field)."""
    problems: list[str] = []
    clear = clearance or Clearance(grid)
    samples = resample_polyline(border, 0.01)
    worst = float(clear.of(samples).min())
    if worst < config.clearance_m - 1e-6:
        problems.append(f"border passes {worst:.3f} m from an obstacle (expected >= {config.clearance_m} m)")
    width = narrowest_feature(border, config.feature_arc_m)
    if width < config.feature_width_m - 1e-3:
        problems.append(f"narrowest notch or arm is {width:.3f} m wide (expected >= {config.feature_width_m} m)")
    if not _is_simple(border):
        problems.append("border crosses itself")
    first = border[0]
    for t in trials:
        p = np.array([t.start_pose.x, t.start_pose.y])
        c = float(clear.of(p)[0])
        if c < config.start_clearance_m - 1e-9:
            problems.append(f"trial {t.index}: start {c:.3f} m from an obstacle")
        g = float(point_segment_distances(p.reshape(1, 2), border)[0])
        if g < config.start_border_gap_m - 1e-9:
            problems.append(f"trial {t.index}: start {g:.3f} m from the border")
        if not _view_clear(p, t.start_pose.theta, clear, config):
            problems.append(f"trial {t.index}: an obstacle less than {config.start_view_m} m ahead of the start")
        line = np.linspace(p, first, 60)
        lc = float(clear.of(line).min())
        if lc < config.start_path_clearance_m - 1e-9:
            problems.append(f"trial {t.index}: the drive to the border's start passes {lc:.3f} m from an obstacle")
    poses = {(round(t.start_pose.x, 3), round(t.start_pose.y, 3)) for t in trials}
    if len(poses) != len(trials):
        problems.append("start poses are not all different")
    return problems


def _is_simple(polygon: FloatArray) -> bool:
    p = distinct_vertices(polygon)
    n = len(p)
    for i in range(n):
        a, b = p[i], p[(i + 1) % n]
        for j in range(i + 1, n):
            if j in (i, (i + 1) % n) or (j + 1) % n == i:
                continue
            c, d = p[j], p[(j + 1) % n]
            if _segments_cross(a, b, c, d):
                return False
    return True


def _segments_cross(a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray) -> bool:
    def orient(p: FloatArray, q: FloatArray, r: FloatArray) -> float:
        return float((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))

    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    return (o1 * o2 < 0) and (o3 * o4 < 0)


# ----------------------------------------------------------------------------- generation


def scaled_to_length(template: FloatArray, length_m: float) -> FloatArray:
    """The template scaled about its bounding-box centre to perimeter ``length_m``; the result's
    bounding box is centred on the origin."""
    p = distinct_vertices(template)
    centre = 0.5 * (p.min(axis=0) + p.max(axis=0))
    return (p - centre) * (length_m / perimeter(p))


def start_mid_longest_edge(polygon: FloatArray, clockwise: bool) -> FloatArray:
    """The polygon oriented as asked and rotated to begin at the midpoint of its longest edge
    (the first such edge), which is inserted as a vertex."""
    p = distinct_vertices(polygon)
    ccw = signed_area(p) > 0
    if ccw == clockwise:
        p = p[::-1]
    q = np.roll(p, -1, axis=0)
    lengths = np.hypot(*(q - p).T)
    i = int(np.argmax(lengths.round(9)))
    mid = 0.5 * (p[i] + q[i])
    rest = np.vstack([p[i + 1 :], p[: i + 1]])
    return np.vstack([mid, rest])


def _start_poses(
    border: FloatArray,
    spec: MapSpec,
    clear: Clearance,
    interior: FloatArray,
    config: DatasetConfig,
    rng: np.random.Generator,
) -> tuple[TrialSpec, ...]:
    lo, hi = interior.min(axis=0), interior.max(axis=0)
    g = config.start_lattice_m
    xs = np.arange(lo[0] + g, hi[0] - g / 2, g)
    ys = np.arange(lo[1] + g, hi[1] - g / 2, g)
    cand = np.array([[x, y] for x in xs for y in ys]).round(3)
    first = border[0]
    ok = clear.of(cand) >= config.start_clearance_m
    ok &= point_segment_distances(cand, border) >= config.start_border_gap_m
    dist = np.hypot(*(cand - first).T)
    ok &= (dist >= config.start_min_distance_m) & (dist <= config.start_max_distance_m)
    cand = cand[ok]
    keep = [i for i, p in enumerate(cand)
            if float(clear.lower_bound(np.linspace(p, first, 60)).min()) >= config.start_path_clearance_m]
    cand = cand[keep]
    if len(cand) < config.trials:
        raise ConfigError(f"dataset: only {len(cand)} start positions for {spec.name}, expected {config.trials}")
    chosen = [int(rng.integers(len(cand)))]
    d = np.hypot(*(cand - cand[chosen[0]]).T)
    while len(chosen) < config.trials:
        i = int(np.argmax(d))
        chosen.append(i)
        d = np.minimum(d, np.hypot(*(cand - cand[i]).T))
    trials = []
    length = round(spec.target_length_m)
    for k, i in enumerate(chosen, start=1):
        p = cand[i]
        bearing = math.atan2(first[1] - p[1], first[0] - p[0])
        yaw = bearing
        for _ in range(100):
            yaw = bearing + float(rng.uniform(-config.start_yaw_spread_rad, config.start_yaw_spread_rad))
            if _view_clear(p, yaw, clear, config):
                break
        else:
            yaw = bearing
        yaw = (yaw + math.pi) % (2 * math.pi) - math.pi
        trials.append(TrialSpec(k, Pose2D(float(p[0]), float(p[1]), round(yaw, 4)), 100 * length + k))
    return tuple(trials)


def _view_clear(p: FloatArray, yaw: float, clear: Clearance, config: DatasetConfig) -> bool:
    ray = p + np.linspace(0.0, config.start_view_m, 33)[:, None] * np.array([math.cos(yaw), math.sin(yaw)])
    return bool(float(clear.lower_bound(ray).min()) >= config.start_view_clearance_m)


def make_dataset(config: DatasetConfig | None = None) -> tuple[DatasetMap, ...]:
    """The 10 maps of the evaluation, made deterministically (see the module docstring).
    Raises ConfigError when a map cannot be made drivable."""
    from ..sim.lab import build_lab

    cfg = config or DatasetConfig()
    lab = build_lab()
    clear = Clearance(lab.grid)
    maps = []
    for spec in MAP_SPECS:
        shape = scaled_to_length(np.asarray(spec.template, dtype=np.float64), spec.target_length_m)
        placed = shape + np.asarray(spec.centre, dtype=np.float64)
        border = start_mid_longest_edge(placed, spec.clockwise).round(4)
        rng = np.random.default_rng(round(spec.target_length_m))
        trials = _start_poses(border, spec, clear, lab.interior, cfg, rng)
        problems = drivability_problems(border, trials, lab.grid, cfg, clear)
        if problems:
            raise ConfigError(f"dataset: {spec.name}: " + "; ".join(problems))
        maps.append(DatasetMap(spec.name, spec.target_length_m, spec.kind, spec.keep_off, border, trials,
                               spec.description, cfg.time_limit_s))
    return tuple(maps)


# ----------------------------------------------------------------------------- files


def _num(v: float) -> str:
    r = round(float(v), 4)
    return repr(0.0 if r == 0 else r)


def dataset_yaml(m: DatasetMap, index: int, count: int) -> str:
    """The YAML text of one dataset file (stable formatting, so the committed files can be
    compared byte for byte with a fresh generation)."""
    first = m.trials[0]
    lines = [
        f"# Evaluation map {index} of {count}: {m.description}; perimeter {m.length_m:.3f} m",
        f"# (target {m.target_length_m:.0f} m), {m.kind.value}, {'convex' if m.convex else 'non-convex'},"
        f" keep off the {m.keep_off.value}.",
        "# Made by `vborders dataset DIR` (virtual_borders.evaluation.dataset); do not edit by hand.",
        "# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.",
        f"name: {m.name}",
        f"description: {m.description}",
        "map: lab",
        f"keep_off: {m.keep_off.value}",
        "border:",
        *[f"  - [{_num(x)}, {_num(y)}]" for x, y in m.border],
        f"start_pose: [{_num(first.start_pose.x)}, {_num(first.start_pose.y)}, {_num(first.start_pose.theta)}]",
        f"seed: {first.seed}",
        f"time_limit_s: {_num(m.time_limit_s)}",
        "trials:",
        *[
            f"  - {{start_pose: [{_num(t.start_pose.x)}, {_num(t.start_pose.y)}, {_num(t.start_pose.theta)}],"
            f" seed: {t.seed}}}"
            for t in m.trials
        ],
    ]
    return "\n".join(lines) + "\n"


def dataset_files(maps: Sequence[DatasetMap]) -> dict[str, str]:
    """File name -> YAML text for every map."""
    return {f"{m.name}.yaml": dataset_yaml(m, i, len(maps)) for i, m in enumerate(maps, start=1)}


def write_dataset(directory: Path, config: DatasetConfig | None = None) -> list[Path]:
    """Generate the dataset and write its files into ``directory`` (made if missing)."""
    ensure_dir(directory)
    out = []
    for name, text in dataset_files(make_dataset(config)).items():
        path = directory / name
        atomic_write_text(path, text)
        out.append(path)
    return out


def packaged_dataset_dir() -> Path:
    """The folder of the committed dataset files (package data)."""
    from importlib import resources

    root = resources.files("virtual_borders")
    for part in DATASET_PACKAGE_DIR:
        root = root / part
    return Path(str(root))


_MAP_KEYS = ("name", "description", "map", "keep_off", "border", "start_pose", "seed", "time_limit_s", "trials")


def load_dataset_map(path: Path) -> DatasetMap:
    """Read one dataset file; raises ConfigError naming the file and the key."""
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such dataset file") from None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ConfigError(f"{path}: cannot read the dataset file ({exc})") from None
    if not isinstance(doc, dict):
        raise ConfigError(f"{path}: expected a mapping, got {type(doc).__name__}")
    for key in doc:
        if key not in _MAP_KEYS:
            raise ConfigError(f"{path}: unknown key '{key}'; expected one of: {', '.join(_MAP_KEYS)}")
    trials_doc = doc.get("trials")
    if not isinstance(trials_doc, list) or not trials_doc:
        raise ConfigError(f"{path}: key 'trials': expected a list of {{start_pose, seed}}, got {trials_doc!r}")
    # Validate everything the simulator would, on trial 1's scenario (the map included: "lab",
    # the default, or a map_server YAML relative to the file).
    from ..sim.scenario import scenario_from_dict

    base = {"map": "lab", **{k: v for k, v in doc.items() if k != "trials"}}
    sc = scenario_from_dict(base, source=path)
    trials = []
    for i, t in enumerate(trials_doc, start=1):
        pose = t.get("start_pose") if isinstance(t, dict) else None
        seed = t.get("seed") if isinstance(t, dict) else None
        ok = (
            isinstance(pose, list)
            and len(pose) == 3
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in pose)
            and isinstance(seed, int)
            and not isinstance(seed, bool)
            and seed >= 0
        )
        if not ok:
            raise ConfigError(f"{path}: key 'trials[{i}]': expected {{start_pose: [x, y, yaw], seed: int}}, got {t!r}")
        assert isinstance(pose, list) and isinstance(seed, int)
        trials.append(TrialSpec(i, Pose2D(float(pose[0]), float(pose[1]), float(pose[2])), seed))
    if sc.map_path is not None:
        _check_on_map(sc, trials)
    name = str(doc.get("name", path.stem))
    length = float(round(perimeter(sc.border)))
    spec = next((s for s in MAP_SPECS if s.name == name), None)
    kind = spec.kind if spec is not None else (ShapeKind.CONVEX if is_convex(sc.border) else ShapeKind.NOTCH)
    target = spec.target_length_m if spec is not None else length
    return DatasetMap(name, target, kind, sc.keep_off, np.asarray(sc.border), tuple(trials),
                      str(doc.get("description", "")), sc.time_limit_s, path,
                      # Absolute: a trial's scenario resolves it again against the file's folder.
                      None if sc.map_path is None else sc.map_path.resolve())


def _check_on_map(scenario: Any, trials: Sequence[TrialSpec]) -> None:
    """What the simulator checks when a trial starts, for every trial at once: the map loads,
    the border and each start lie on it, and the robot starts clear of its obstacles."""
    import dataclasses

    from ..sim.stepper import check_fits, check_start, load_world
    from ..sim.world import CollisionChecker

    prior = load_world(scenario).prior
    checker = CollisionChecker(prior, scenario.robot.radius_m)
    for t in trials:
        trial = dataclasses.replace(scenario, start_pose=t.start_pose)
        check_fits(trial, prior)
        check_start(trial, checker)


def load_dataset(directory: Path | None = None) -> tuple[DatasetMap, ...]:
    """Every ``*.yaml`` dataset file of ``directory`` (default: the committed dataset), by name."""
    d = directory or packaged_dataset_dir()
    files = sorted(d.glob("*.yaml"))
    if not files:
        raise ConfigError(f"{d}: expected dataset files (*.yaml), found none; run `vborders dataset DIR`")
    return tuple(load_dataset_map(f) for f in files)


def inside_fraction(points: FloatArray, polygon: FloatArray) -> float:
    """Share of ``points`` (N, 2) inside ``polygon`` (for tests and reports)."""
    return float(np.mean(points_in_polygon(points, polygon)))
