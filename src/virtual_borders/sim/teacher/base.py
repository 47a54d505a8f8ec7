"""The simulated person's common part: phases, colours, the lead to the start, the keep-off
side, the view cone, and how the cube is held. Each style (``TeacherStyle``) is one subclass
that walks the RECORD phase its own way (``walk.WalkTeacher``, ``guide.GuideTeacher``,
``novice.NoviceTeacher``); ``make_teacher`` picks it from the config.

The styles:

* WALK: the natural way a person teaches with the cube: walk along the border line at walking
  pace with the cube on the line, waiting while the robot lags (the robot more than ``lead_m``
  from the cube's next position, or that position out of the robot's view). The
  robot chases the cube and stops ``stop_distance`` short of it, so it cuts the corners (the
  paper's "human-robot interaction" error); the marker trail follows the person's border. To
  close the loop the person walks on past the start until the robot stands at the start.
* GUIDE: a person who leads a follower round every corner, described next.
* NOVICE: an unpractised person walking the border like WALK, with a varying pace, pauses, a
  carried cube whose height varies, the cube hidden by legs or furniture now and then, and
  corners overshot and come back to (``NoviceConfig``).

The robot follows the cube and stops ``stop_distance`` short of it, so a person who simply
walked the border would see the robot cut every corner by a good part of that distance. The
GUIDE teacher walks the way an attentive person leads a follower instead:

* on the straight, the cube is kept ``lead_m`` ahead of the robot along the border (the robot's
  progress is its true position projected onto the border), walking at most ``speed_m_s``: the
  teacher waits when the robot lags; where the border curves gently, the cube is held out on the
  tangent of the border a little ahead of the robot, which keeps the chasing robot on the curve;
* at a corner (a turn sharper than ``corner_angle_deg``) the cube goes on straight past the
  corner and is held ``corner_hold_m`` beyond it, so the robot drives onto the corner; then the
  teacher carries the cube around the robot onto the next edge's direction, and the robot turns
  on the spot to follow it.

Phases (``TeacherPhase``), the colours of the paper:

* LEAD, green: the cube leads the robot to the border's first vertex, as to a corner, and swings
  onto the first edge; then (after ``reaction_s``) the teacher turns the cube to blue.
* RECORD, blue: one loop around the border, back to the first vertex; then red.
* FINISH, red: the cube is carried ``keep_off_offset_m`` off the border to the keep-off side
  (inside: a keep-off area; outside: a working area), near where the robot stands, and HOLDs
  there.
* CANCELLED (``cancel_at_s``): the teacher shows green wherever the cube is and stands still.

Throughout, like a person watching the robot, the teacher keeps the cube inside the robot's view
(``ViewCone``: a margin inside the field of view, beyond the nearest visible floor). The cube sits
on the floor (its centre at half its size) with a slowly wandering placement error
(``placement_noise_m``); the shown face is turned towards the robot up to a face-angle error
(``face_angle_noise_deg``). A person stands on free floor: the first placement, and with WALK
every position, is pulled back towards the robot onto free floor when it falls on an obstacle
(GUIDE's holds past a corner stay where they are: pulled back, the robot would never reach the
corner). ``hide_at_s`` / ``hide_for_s`` take the cube out of the scene for a while (the person
leaves the robot's view). All randomness comes from the generator passed in.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
from numpy.typing import NDArray

from ...core.border import KeepOffSide, interior_point
from ...core.geometry import (
    FloatArray,
    Pose2D,
    distinct_vertices,
    perimeter,
    point_in_polygon,
    point_segment_distances,
    resample_polyline,
    signed_area,
    wrap_angle,
)
from ...errors import ConfigError
from ...interfaces.cube import FaceColour
from ..camera import CubeModel, CubePose, SimCameraConfig

# The cube's colours: one vocabulary, the interface's (``interfaces.cube.FaceColour``).
Colour = FaceColour


class TeacherStyle(Enum):
    """How the simulated person walks the border (see the module docstring)."""

    WALK = "walk"
    GUIDE = "guide"
    NOVICE = "novice"


class TeacherPhase(Enum):
    LEAD = "lead"
    RECORD = "record"
    FINISH = "finish"
    HOLD = "hold"
    CANCELLED = "cancelled"


# How far ahead of the robot's projection the teacher's tangent starts (m).
_TANGENT_ANCHOR_M = 0.2
# At the start the robot is turned onto the first edge unless it already heads along it (deg).
_START_ALIGN_DEG = 10.0
# How far past an open line's end the person may carry the cube (m), floor permitting.
_BEYOND_LINE_M = 1.0


class _Manoeuvre(Enum):
    FOLLOW = "follow"  # walking ahead of the robot (towards the next corner)
    SWING = "swing"  # carrying the cube around a corner the robot stands on
    WAIT = "wait"  # holding still until a pending colour change


@dataclass(frozen=True)
class NoviceConfig:
    """The unpractised person (``TeacherStyle.NOVICE``). Speeds m/s, times s, lengths m.

    Pace: a new pace drawn uniformly in ``speed_min_m_s``..``speed_max_m_s`` after exponentially
    distributed intervals of mean ``speed_change_s``, approached within about a second. Pauses:
    the person stops after intervals of mean ``pause_every_s`` for ``pause_min_s``..``pause_max_s``.
    Height: the carried cube's centre wanders (time constant ``height_tau_s``) between the floor
    and ``height_max_m``, never above what the camera sees at that distance (the top image row)
    less ``height_margin_m``. Hiding: after intervals of mean ``hide_every_s`` the cube is hidden
    (legs, furniture) for ``hide_min_s``..``hide_max_s`` while the person walks on. Overshoot: at
    a sharp corner, with probability ``overshoot_probability``, the person walks
    ``overshoot_min_m``..``overshoot_max_m`` on past it, then comes back to it."""

    speed_min_m_s: float = 0.1
    speed_max_m_s: float = 0.5
    speed_change_s: float = 4.0
    pause_every_s: float = 20.0
    pause_min_s: float = 0.5
    pause_max_s: float = 3.0
    height_max_m: float = 0.4
    height_tau_s: float = 4.0
    height_margin_m: float = 0.02
    hide_every_s: float = 25.0
    hide_min_s: float = 0.5
    hide_max_s: float = 2.0
    overshoot_probability: float = 0.5
    overshoot_min_m: float = 0.15
    overshoot_max_m: float = 0.4

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"teacher.novice.{f.name}: expected a finite number >= 0, got {v!r}")
        for lo, hi in (("speed_min_m_s", "speed_max_m_s"), ("pause_min_s", "pause_max_s"),
                       ("hide_min_s", "hide_max_s"), ("overshoot_min_m", "overshoot_max_m")):
            if getattr(self, lo) > getattr(self, hi):
                raise ConfigError(f"teacher.novice.{lo}: expected <= {hi} = {getattr(self, hi)}, "
                                  f"got {getattr(self, lo)}")
        if self.speed_min_m_s <= 0:
            raise ConfigError(f"teacher.novice.speed_min_m_s: expected a number > 0, got {self.speed_min_m_s}")
        if self.overshoot_probability > 1:
            raise ConfigError(
                f"teacher.novice.overshoot_probability: expected 0..1, got {self.overshoot_probability}"
            )
        for name in ("speed_change_s", "pause_every_s", "hide_every_s", "height_tau_s"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"teacher.novice.{name}: expected a number > 0, got {getattr(self, name)}")


@dataclass(frozen=True)
class TeacherConfig:
    """The simulated person. Lengths in metres, times in seconds, angles in degrees.
    ``style``: how the border is walked (``TeacherStyle``; GUIDE by default, the evaluation's
    protocol uses WALK). ``speed_m_s``: the walking pace (NOVICE: ``novice``'s range instead).
    ``corner_hold_m`` None: 1 cm more than the robot's stop distance, so the robot comes to rest
    just past the corner and reaches it (within ``corner_reach_m``) without creeping; WALK walks
    this far past the start to close the loop. ``stall_wait_s``: how long the person waits for a
    robot that stands still (it slows or waits near an obstacle, or stops short of a corner)
    before walking on anyway, so neither waits for the other for good. ``novice``: the NOVICE style's settings."""

    style: TeacherStyle = TeacherStyle.GUIDE
    speed_m_s: float = 0.2
    lead_m: float = 0.8
    corner_angle_deg: float = 30.0
    corner_hold_m: float | None = None
    corner_reach_m: float = 0.05
    reaction_s: float = 0.4
    placement_noise_m: float = 0.015
    placement_tau_s: float = 3.0
    face_angle_noise_deg: float = 8.0
    face_angle_tau_s: float = 2.0
    keep_off_offset_m: float = 0.5
    keep_off_noise_m: float = 0.03
    # Red for a split: ``line_keep_off_offset_m`` to the keep-off side of the point
    # ``line_keep_off_back_m`` straight on from the line's end (see ``teaching.curves``).
    line_keep_off_offset_m: float = 0.8
    line_keep_off_back_m: float = 0.3
    view_margin_deg: float = 7.0
    max_range_m: float = 2.2
    hide_at_s: float | None = None
    hide_for_s: float = 0.0
    stall_wait_s: float = 4.0
    novice: NoviceConfig = field(default_factory=NoviceConfig)

    def __post_init__(self) -> None:
        if not isinstance(self.style, TeacherStyle):
            allowed = ", ".join(s.value for s in TeacherStyle)
            raise ConfigError(f"teacher.style: expected one of {allowed}, got {self.style!r}")
        positive = (
            "speed_m_s",
            "lead_m",
            "corner_reach_m",
            "placement_tau_s",
            "face_angle_tau_s",
            "keep_off_offset_m",
            "line_keep_off_offset_m",
            "line_keep_off_back_m",
            "max_range_m",
            "stall_wait_s",
        )
        for name in positive:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"teacher.{name}: expected a finite number > 0, got {v!r}")
        non_negative = (
            "corner_angle_deg",
            "reaction_s",
            "placement_noise_m",
            "face_angle_noise_deg",
            "keep_off_noise_m",
            "view_margin_deg",
            "hide_for_s",
        )
        for name in non_negative:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"teacher.{name}: expected a finite number >= 0, got {v!r}")
        for name in ("hide_at_s", "corner_hold_m"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"teacher.{name}: expected a number >= 0 or null, got {v!r}")


@dataclass(frozen=True)
class ViewCone:
    """Where on the floor the robot's camera sees the whole cube, in base_link: within
    ``half_angle_rad`` of the axis ``axis_rad`` and ``min_range_m``..``max_range_m`` from the base
    centre. The top image row's ray leaves the camera (``camera_x_m`` ahead of the base centre,
    ``camera_z_m`` up) falling ``top_slope`` metres per metre: a carried cube must stay below it."""

    axis_rad: float
    half_angle_rad: float
    min_range_m: float
    max_range_m: float
    camera_x_m: float = 0.0
    camera_z_m: float = 0.45
    top_slope: float = 0.15

    @classmethod
    def from_camera(
        cls, camera: SimCameraConfig, cube_size_m: float, margin_deg: float, max_range_m: float
    ) -> ViewCone:
        k = camera.intrinsics
        half = math.atan2(k.width / 2.0, k.fx) - math.radians(margin_deg)
        below = math.atan2(k.height - 1 - k.cy, k.fy)
        depression = math.radians(camera.pitch_deg) + below
        near = camera.mount_x_m + (camera.mount_z_m / math.tan(depression) if depression > 0 else 0.0)
        # The cube's near bottom edge must be in view, with a little room to spare.
        min_range = near + 0.5 * cube_size_m + 0.08
        top = math.radians(camera.pitch_deg) - math.atan2(k.cy, k.fy)
        return cls(
            math.radians(camera.yaw_deg),
            max(0.05, half),
            min_range,
            max(max_range_m, min_range + 0.2),
            camera_x_m=camera.mount_x_m,
            camera_z_m=camera.mount_z_m,
            top_slope=math.tan(top),
        )

    def top_height(self, range_m: float) -> float:
        """The height (m) of the top image row's ray ``range_m`` from the base centre."""
        return self.camera_z_m - max(0.0, range_m - self.camera_x_m) * self.top_slope

    def clamp(self, robot: Pose2D, point: FloatArray) -> FloatArray:
        """The point of the cone nearest (in bearing, then range) to ``point`` (2,) map frame."""
        rel = robot.inverse().transform_points(point.reshape(1, 2))[0]
        rng = float(np.hypot(rel[0], rel[1]))
        bearing = wrap_angle(math.atan2(rel[1], rel[0]) - self.axis_rad) if rng > 1e-9 else 0.0
        b = min(max(bearing, -self.half_angle_rad), self.half_angle_rad)
        r = min(max(rng, self.min_range_m), self.max_range_m)
        if b == bearing and r == rng:
            return point.copy()
        a = b + self.axis_rad
        return robot.transform_points(np.array([[r * math.cos(a), r * math.sin(a)]]))[0]


@dataclass(frozen=True)
class TeacherOutput:
    """What the teacher does at one instant: the cube (None when hidden) and the colour shown."""

    cube: CubePose | None
    colour: Colour
    phase: TeacherPhase


@dataclass(frozen=True, eq=False)
class Corner:
    """A border vertex walked as a corner: arc length ``s`` (m), ``point`` (2,), unit directions
    of the edges in and out, whether it is the end of the loop (the first vertex again, a corner
    or not: ``sharp``)."""

    s: float
    point: FloatArray
    e_in: FloatArray
    e_out: FloatArray
    final: bool
    sharp: bool = True


class BorderPath:
    """The closed border as an arc-length parametrised path walked twice from vertex 0, sampled
    every ``spacing`` metres, with its corners (turns sharper than ``corner_angle_deg``).
    ``closed`` False: an open line (a wall or a split) walked once from its first point to its
    last (the final corner), the path going on straight beyond the end for ``beyond_m`` (where
    the cube is held past the end)."""

    def __init__(
        self,
        polygon: FloatArray,
        corner_angle_deg: float = 30.0,
        spacing: float = 0.01,
        closed: bool = True,
        beyond_m: float = _BEYOND_LINE_M,
    ) -> None:
        self.closed = closed
        if not closed:
            self._open(np.asarray(polygon, dtype=np.float64), corner_angle_deg, spacing, beyond_m)
            return
        poly = distinct_vertices(polygon)
        self.polygon = poly
        self.length = perimeter(poly)
        one = resample_polyline(poly, spacing, closed=True)
        pts = np.vstack([one[:-1], one[:-1], one[-1:]])
        seg = np.hypot(*np.diff(pts, axis=0).T)
        self.s = np.concatenate([[0.0], np.cumsum(seg)])
        self.points = pts
        ccw = signed_area(poly) > 0
        tangent = np.gradient(pts, axis=0)
        tangent /= np.maximum(np.hypot(*tangent.T), 1e-12)[:, None]
        self.tangent = tangent
        left = np.column_stack([-tangent[:, 1], tangent[:, 0]])
        # Inward normals: the polygon's orientation tells which side of the walking direction is in.
        self.inward = left if ccw else -left
        edges = np.roll(poly, -1, axis=0) - poly
        units = edges / np.hypot(*edges.T)[:, None]
        vertex_s = np.concatenate([[0.0], np.cumsum(np.hypot(*edges.T))])
        corners = []
        for i in range(1, len(poly) + 1):
            e_in, e_out = units[i - 1], units[i % len(poly)]
            turn = abs(wrap_angle(math.atan2(e_out[1], e_out[0]) - math.atan2(e_in[1], e_in[0])))
            final = i == len(poly)
            sharp = turn > math.radians(corner_angle_deg)
            if final or sharp:
                corners.append(Corner(float(vertex_s[i]), poly[i % len(poly)].copy(), e_in, e_out, final, sharp))
        self.corners = tuple(corners)
        self.first_direction = units[0]

    def _open(self, line: FloatArray, corner_angle_deg: float, spacing: float, beyond_m: float) -> None:
        line = distinct_vertices(line)
        self.polygon = line
        self.length = perimeter(line, closed=False)
        one = resample_polyline(line, spacing, closed=False)
        edges = np.diff(line, axis=0)
        units = edges / np.hypot(*edges.T)[:, None]
        ext = line[-1] + units[-1] * np.arange(spacing, beyond_m + spacing / 2, spacing)[:, None]
        pts = np.vstack([one, ext])
        seg = np.hypot(*np.diff(pts, axis=0).T)
        self.s = np.concatenate([[0.0], np.cumsum(seg)])
        self.points = pts
        tangent = np.gradient(pts, axis=0)
        tangent /= np.maximum(np.hypot(*tangent.T), 1e-12)[:, None]
        self.tangent = tangent
        # "Inward" of an open line: its left (the walking direction turned by +90 degrees).
        self.inward = np.column_stack([-tangent[:, 1], tangent[:, 0]])
        vertex_s = np.concatenate([[0.0], np.cumsum(np.hypot(*edges.T))])
        corners = []
        for i in range(1, len(line)):
            e_in = units[i - 1]
            final = i == len(line) - 1
            e_out = e_in if final else units[i]
            turn = abs(wrap_angle(math.atan2(e_out[1], e_out[0]) - math.atan2(e_in[1], e_in[0])))
            sharp = final or turn > math.radians(corner_angle_deg)
            if final or sharp:
                # The end is a corner to stop on: the person holds the cube past it until the
                # robot stands on it, then shows red.
                corners.append(Corner(float(vertex_s[i]), line[i].copy(), e_in, e_out, final, sharp))
        self.corners = tuple(corners)
        self.first_direction = units[0]

    def at(self, s: float) -> FloatArray:
        s = min(max(s, 0.0), float(self.s[-1]))
        return np.array([np.interp(s, self.s, self.points[:, 0]), np.interp(s, self.s, self.points[:, 1])])

    def index(self, s: float) -> int:
        k = int(np.searchsorted(self.s, s))
        return min(len(self.s) - 1, max(0, k))

    def project(self, point: FloatArray, s_lo: float, s_hi: float) -> tuple[float, float]:
        """(arc length, distance) of the path sample nearest ``point`` within [s_lo, s_hi]."""
        i0, i1 = self.index(s_lo), self.index(s_hi) + 1
        d = np.hypot(*(self.points[i0:i1] - point).T)
        k = int(np.argmin(d))
        return float(self.s[i0 + k]), float(d[k])

    def tangent_at(self, s: float) -> FloatArray:
        """The unit walking direction (2,) at arc length ``s``."""
        out: FloatArray = self.tangent[self.index(s)]
        return out


class Teacher:
    """The simulated person (see the module docstring), the part every style shares. Call
    ``update`` once per camera frame. A style implements ``_record`` (where the cube goes while
    recording) and may override ``_pace``, ``_hidden`` and ``_height``.

    ``robot_stop_m``: the distance at which the robot's controller stops short of the target
    (the teacher knows how close the robot comes); ``free_at(point)``: whether the cube may be
    put at a map point (None: anywhere); ``sees(robot, points)``: which map points (N, 2) the
    robot's camera at ``robot`` (2,) has a clear line of sight to past the furniture (None: all).
    """

    style: TeacherStyle
    # Whether every cube position is pulled back onto free floor (a person stands on the floor,
    # and cannot hold the cube inside a wall or a cupboard, where it is hidden from the robot).
    holds_on_free_floor = True
    # Whether a swing round a corner walks at the person's pace regardless of where the cube is
    # (WALK); GUIDE advances the swing only once the cube has caught up with it.
    swings_at_pace = True
    # Whether the person walks on while the cube is hidden (by the legs; NOVICE) or stands still
    # (``hide_at_s``: the person has left the robot's view).
    walks_while_hidden = False

    def __init__(
        self,
        config: TeacherConfig,
        border: FloatArray,
        keep_off: KeepOffSide,
        cube: CubeModel,
        colour_ids: dict[Colour, int],
        view: ViewCone,
        rng: np.random.Generator,
        robot_stop_m: float = 0.5,
        robot_keep_off_m: float = 0.0,
        robot_radius_m: float = 0.18,
        cancel_at_s: float | None = None,
        free_at: Callable[[FloatArray], bool] | None = None,
        sees: Callable[[FloatArray, FloatArray], NDArray[np.bool_]] | None = None,
        kind: str = "polygon",
        line_side: str = "",
    ) -> None:
        self.config = config
        # ``kind`` wall or split: ``border`` is an open line walked once; ``line_side`` (left or
        # right of the walking direction) is the side a split keeps off.
        self.kind = kind
        self.line_side = line_side
        closed = kind == "polygon"
        self.path = BorderPath(border, config.corner_angle_deg, closed=closed)
        self.keep_off = keep_off
        self.cube = cube
        self.view = view
        self.cancel_at_s = cancel_at_s
        hold = config.corner_hold_m if config.corner_hold_m is not None else robot_stop_m + 0.01
        self.hold_m = max(hold, view.min_range_m)
        # Showing the side, a person waits for a robot that backs away from a cube nearer than
        # ``robot_keep_off_m`` (it makes room) instead of pushing the cube under its camera.
        self._keep_off_view = dataclasses.replace(view, min_range_m=max(view.min_range_m, robot_keep_off_m - 0.05))
        self._robot_radius_m = robot_radius_m
        self._free_at = free_at
        self._sees = sees
        self._rng = rng
        self._orientations = {c: self._base_orientation(cube, c, colour_ids) for c in Colour}
        self.phase = TeacherPhase.LEAD
        self.colour = Colour.GREEN
        self._manoeuvre = _Manoeuvre.FOLLOW
        self._pos: FloatArray | None = None
        self._t: float | None = None
        self._s_robot = 0.0
        self._corner = 0
        self._approach: FloatArray | None = None
        self._swing: tuple[FloatArray, float, float, float] | None = None  # centre, radius, angle, end
        self._pending: tuple[float, TeacherPhase] | None = None
        self._still_anchor: FloatArray | None = None
        self._still_since = 0.0
        self._placement = config.placement_noise_m * self._normal(2)
        self._face_err = math.radians(config.face_angle_noise_deg) * float(rng.standard_normal())
        self._keep_off_point: FloatArray | None = None
        # WALK: the person's arc length along the border (None until recording starts).
        self._s_cube: float | None = None
        self._robot_stop_m = robot_stop_m
        self.log: list[tuple[float, str]] = []
        if not closed and free_at is not None:
            # Past a line's end the person carries the cube only as far as there is floor: at a
            # doorway's jamb they stop, where the robot still sees it. (A shelf's inside may load
            # as free behind its outline; walking on into it, the cube would vanish behind the jamb.)
            path = self.path
            end = path.index(path.length)
            blocked = next((k for k in range(end, len(path.points)) if not self._standable(path.points[k])), None)
            if blocked is not None:
                beyond = max(float(path.s[blocked] - path.length) - 0.01, 0.01)
                self.path = BorderPath(border, config.corner_angle_deg, closed=False, beyond_m=beyond)

    def _normal(self, n: int) -> FloatArray:
        return np.asarray(self._rng.standard_normal(n), dtype=np.float64)

    @staticmethod
    def _base_orientation(cube: CubeModel, colour: Colour, colour_ids: dict[Colour, int]) -> FloatArray:
        """presented_from_cube: the rotation that turns a face of ``colour`` towards +x (then yawed
        towards the robot) with a perpendicular face on top. The top colour is the least harmful
        should the camera, looking down from close by, take the top face for the shown one: red
        above green (red is ignored while guiding), red above blue, blue above red (blue is
        ignored in Keep Off)."""
        fronts = cube.face_for(colour_ids[colour])
        if not fronts:
            raise ConfigError(f"cube: no face carries the {colour.value} marker id {colour_ids[colour]}")
        front = np.asarray(cube.faces[fronts[0]].normal, dtype=np.float64)
        preference = {
            Colour.GREEN: (Colour.RED, Colour.BLUE),
            Colour.BLUE: (Colour.RED, Colour.GREEN),
            Colour.RED: (Colour.BLUE, Colour.GREEN),
        }[colour]
        top = None
        for other in preference:
            for i in cube.face_for(colour_ids[other]):
                n = np.asarray(cube.faces[i].normal, dtype=np.float64)
                if top is None and abs(float(n @ front)) < 1e-6:
                    top = n
        if top is None:
            raise ConfigError("cube: expected faces perpendicular to each other, as on a cube")
        side = np.cross(top, front)
        # Columns: the presented frame's axes (x towards the robot, z up) in the cube frame.
        cube_from_presented = np.column_stack([front, side, top])
        out: FloatArray = cube_from_presented.T
        return out

    def progress_fraction(self) -> float:
        """How far the teacher's work is, 0..1: leading 0-0.1, one loop 0.1-0.9, the keep-off
        side 0.9-1 (for progress bars)."""
        if self.phase is TeacherPhase.LEAD:
            return 0.0
        if self.phase is TeacherPhase.RECORD:
            s = self._s_robot if self._s_cube is None else self._s_cube - self.config.lead_m
            done = s / max(self.path.length, 1e-9)
            return 0.1 + 0.8 * min(1.0, max(0.0, done))
        if self.phase is TeacherPhase.FINISH:
            return 0.9
        return 0.95

    @property
    def keep_off_point(self) -> FloatArray | None:
        """Where the teacher put the cube to show the keep-off side (map frame, m), once chosen."""
        return self._keep_off_point

    def update(self, t: float, robot: Pose2D) -> TeacherOutput:
        """The cube and colour at time ``t`` (s), reacting to the robot's true pose."""
        cfg = self.config
        dt = 0.0 if self._t is None else max(0.0, t - self._t)
        self._t = t
        self._update_style(t, dt)
        if self._pos is None:
            first = self.view.clamp(robot, robot.transform_points(np.array([[cfg.lead_m, 0.0]]))[0])
            self._pos = self._on_free_floor(robot, first)
        self._note_stillness(t, robot)
        hidden = self._hidden(t, dt)
        if self.cancel_at_s is not None and t >= self.cancel_at_s and self.phase is not TeacherPhase.CANCELLED:
            self._set_phase(t, TeacherPhase.CANCELLED)
            self._pending = None
        if not hidden or self.walks_while_hidden:
            self._advance(t, dt, robot)
        # A cube put down on the floor (keep-off side shown, or cancelled) lies still.
        if self.phase not in (TeacherPhase.HOLD, TeacherPhase.CANCELLED):
            self._wander(dt)
        if hidden:
            return TeacherOutput(None, self.colour, self.phase)
        return TeacherOutput(self._cube_pose(robot), self.colour, self.phase)

    # ------------------------------------------------------------------ behaviour

    def _update_style(self, t: float, dt: float) -> None:
        """Advance a style's own state (pace, hiding …) once per update; nothing by default."""

    def _hidden(self, t: float, dt: float) -> bool:
        """Whether the cube is out of the scene at ``t`` (``hide_at_s`` for ``hide_for_s``)."""
        cfg = self.config
        return cfg.hide_at_s is not None and cfg.hide_at_s <= t < cfg.hide_at_s + cfg.hide_for_s

    def _pace(self) -> float:
        """The walking pace now (m/s)."""
        return float(self.config.speed_m_s)

    def _height(self, robot: Pose2D, pos: FloatArray) -> float:
        """The cube centre's height (m) at ``pos``: on the floor."""
        return 0.5 * self.cube.size_m

    def _record(self, t: float, dt: float, robot: Pose2D) -> FloatArray:
        """Where the cube goes while recording (blue); each style walks it its own way."""
        raise NotImplementedError

    def _set_phase(self, t: float, phase: TeacherPhase) -> None:
        self.phase = phase
        self.colour = {
            TeacherPhase.LEAD: Colour.GREEN,
            TeacherPhase.RECORD: Colour.BLUE,
            TeacherPhase.FINISH: Colour.RED,
            TeacherPhase.HOLD: Colour.RED,
            TeacherPhase.CANCELLED: Colour.GREEN,
        }[phase]
        self.log.append((t, f"{phase.value}: shows {self.colour.value}"))

    def _note_stillness(self, t: float, robot: Pose2D) -> None:
        here = robot.xy
        if self._still_anchor is None or float(np.hypot(*(here - self._still_anchor))) > 0.005:
            self._still_anchor, self._still_since = here, t

    def _robot_still(self, t: float) -> bool:
        return t - self._still_since >= 1.0

    def _reached(self, t: float, robot: Pose2D, point: FloatArray) -> bool:
        """The robot stands on ``point``: within ``corner_reach_m``, or stopped close by (it may
        stop a little short when the cube cannot be held nearer)."""
        d = float(np.hypot(*(robot.xy - point)))
        if d <= self.config.corner_reach_m or (self._robot_still(t) and d <= 0.25):
            return True
        # A robot that stopped short and stays there (an obstacle, or a corner it cannot turn
        # into) is not waited for for good: the person carries on from where it stands.
        return self._robot_stalled(t)

    def _robot_stalled(self, t: float) -> bool:
        """The robot has stood still for ``stall_wait_s``: the person stops waiting for it."""
        return t - self._still_since >= self.config.stall_wait_s

    def _advance(self, t: float, dt: float, robot: Pose2D) -> None:
        assert self._pos is not None
        if self._pending is not None and t >= self._pending[0]:
            self._set_phase(t, self._pending[1])
            self._pending = None
            self._manoeuvre = _Manoeuvre.FOLLOW
            if self.phase is TeacherPhase.FINISH:
                self._keep_off_point = self._choose_keep_off_point(robot.xy)
        if self.phase is TeacherPhase.LEAD:
            desired = self._lead(t, dt, robot)
        elif self.phase is TeacherPhase.RECORD:
            desired = self._record(t, dt, robot)
        elif self.phase in (TeacherPhase.FINISH, TeacherPhase.HOLD):
            assert self._keep_off_point is not None
            desired = self._keep_off_point
        else:
            desired = self._pos
        showing_side = self.phase in (TeacherPhase.FINISH, TeacherPhase.HOLD)
        target = (self._keep_off_view if showing_side else self.view).clamp(robot, desired)
        # Red is carried from the hold past the last corner or the line's end (perhaps in a wall)
        # along the floor, where the robot keeps seeing it: clamped into the robot's view on the
        # way to the side to keep off, it would otherwise go into furniture that hides it.
        if self.holds_on_free_floor or showing_side:
            target = self._on_free_floor(robot, target)
        self._walk_to(target, dt)
        point = self._keep_off_point
        if self.phase is TeacherPhase.FINISH and point is not None and float(np.hypot(*(self._pos - point))) < 0.01:
            self._set_phase(t, TeacherPhase.HOLD)

    def _walk_to(self, target: FloatArray, dt: float) -> None:
        assert self._pos is not None
        step = target - self._pos
        dist = float(np.hypot(*step))
        reach = self._pace() * dt
        self._pos = target.copy() if dist <= reach else self._pos + step * (reach / dist)

    def _lead(self, t: float, dt: float, robot: Pose2D) -> FloatArray:
        """Green: to the first vertex as to a corner, then around it onto the first edge."""
        cfg = self.config
        start = self.path.at(0.0)
        if self._manoeuvre is _Manoeuvre.SWING:
            return self._swing_step(dt, robot, on_done=lambda: self._begin_wait(t, TeacherPhase.RECORD))
        if self._manoeuvre is _Manoeuvre.WAIT:
            return self._pos if self._pos is not None else start
        here = robot.xy
        gap = float(np.hypot(*(start - here)))
        # The cube on the line from the robot through the start, so the robot drives straight at
        # it; the line is frozen near the start, where its direction would become erratic.
        if self._approach is None or gap > 0.25:
            self._approach = (start - here) / gap if gap > 1e-9 else self.path.first_direction.copy()
        desired = start + min(cfg.lead_m - gap, self.hold_m) * self._approach
        if self._reached(t, robot, start):
            # A person who walks the line carries the cube round the start itself onto the first
            # edge, where blue is shown: a robot that stopped short of the start (a small area,
            # furniture) has it ahead, and a swing round the robot would end inside the border,
            # off the line. One who leads swings round the robot, which turns on its spot; so
            # does one who teaches a line, whose start may be at a wall (a doorway's jamb).
            at_start = (
                not self.swings_at_pace
                or not self.path.closed
                or float(np.hypot(*(robot.xy - start))) <= cfg.corner_reach_m
            )
            self._start_swing(
                robot,
                self._approach,
                self.path.first_direction,
                on_straight=lambda: self._begin_wait(t, TeacherPhase.RECORD),
                min_turn_deg=_START_ALIGN_DEG,
                centre=None if at_start else start,
                either_way=True,
            )
        return desired

    def _in_view(self, robot: Pose2D, point: FloatArray) -> bool:
        """Whether the camera sees the cube at ``point`` (2,) without the person stepping aside."""
        return bool(np.allclose(self.view.clamp(robot, point), point, atol=1e-9))

    def _next_corner(self) -> None:
        self._manoeuvre = _Manoeuvre.FOLLOW
        self._corner = min(self._corner + 1, len(self.path.corners) - 1)
        self._s_robot = max(self._s_robot, self.path.corners[self._corner - 1].s if self._corner else 0.0)

    def _begin_wait(self, t: float, phase: TeacherPhase) -> None:
        self._manoeuvre = _Manoeuvre.WAIT
        self._pending = (t + self.config.reaction_s, phase)

    def _start_swing(
        self,
        robot: Pose2D,
        e_in: FloatArray,
        e_out: FloatArray,
        on_straight: Callable[[], None],
        min_turn_deg: float | None = None,
        centre: FloatArray | None = None,
        either_way: bool = False,
    ) -> None:
        """Carry the cube around the robot (standing on the corner) from where it is to the
        direction ``e_out``, at the cube's present distance: the robot turns on the spot.
        ``centre``: round that point instead of the robot. ``either_way``: there is no corner to
        go round (the robot arrived at the start from anywhere), so where the shorter way round
        passes through a wall or furniture and the other does not, the person goes the other
        way."""
        assert self._pos is not None
        a_in = math.atan2(e_in[1], e_in[0])
        a_out = math.atan2(e_out[1], e_out[0])
        limit = self.config.corner_angle_deg if min_turn_deg is None else min_turn_deg
        if abs(wrap_angle(a_out - a_in)) < math.radians(limit):
            on_straight()
            return
        about = robot.xy if centre is None else np.asarray(centre, dtype=np.float64)
        rel = self._pos - about
        a0 = math.atan2(rel[1], rel[0])
        radius = min(max(float(np.hypot(*rel)), self.view.min_range_m + 0.02), self.view.max_range_m)
        self._manoeuvre = _Manoeuvre.SWING
        # The way round the corner, not the shorter way from wherever the cube happens to be.
        turn = wrap_angle(a_out - a_in)
        a1 = a0 + wrap_angle(a_out - a0)
        if turn > 0 and a1 < a0:
            a1 += 2 * math.pi
        elif turn < 0 and a1 > a0:
            a1 -= 2 * math.pi
        if either_way and self._free_at is not None:
            other = a1 - math.copysign(2 * math.pi, a1 - a0)
            if not self._arc_standable(about, radius, a0, a1) and self._arc_standable(about, radius, a0, other):
                # Held at the robot's side by the wall, the cube would never come into its view
                # and the two would wait on each other for good (a start 0.3 m from a wall).
                a1 = other
        self._swing = (about.copy(), radius, a0, a1)

    def _arc_standable(self, centre: FloatArray, radius: float, a0: float, a1: float) -> bool:
        """Whether the cube can be carried on the arc round ``centre`` from angle ``a0`` to
        ``a1`` (rad): every 5 degrees of it is free floor."""
        n = max(2, int(abs(a1 - a0) / math.radians(5.0)) + 1)
        return all(
            self._standable(centre + radius * np.array([math.cos(a), math.sin(a)]))
            for a in np.linspace(a0, a1, n)
        )

    def _swing_step(self, dt: float, robot: Pose2D, on_done: Callable[[], None]) -> FloatArray:
        assert self._swing is not None and self._pos is not None
        centre, r, a, a_end = self._swing
        target = centre + r * np.array([math.cos(a), math.sin(a)])
        # The angle advances only once the cube has caught up with it: a walking pace on the arc.
        # WALK walks the arc at its pace whatever: where the arc passes through a wall the cube is
        # held short of it (on free floor) and never catches up.
        # A point of the arc inside a wall or a cupboard is reached where the floor ends on the
        # way back to the robot (``_on_free_floor``), as the cube is carried there.
        reach = self._on_free_floor(robot, target)
        if self.swings_at_pace or float(np.hypot(*(self._pos - reach))) < 0.02:
            step = self._pace() * dt / r
            a = a_end if abs(a_end - a) <= step else a + math.copysign(step, a_end - a)
            self._swing = (centre, r, a, a_end)
            target = centre + r * np.array([math.cos(a), math.sin(a)])
            if a == a_end:
                on_done()
        return target

    def _wander(self, dt: float) -> None:
        cfg = self.config
        if dt <= 0:
            return
        rho = math.exp(-dt / cfg.placement_tau_s)
        q = math.sqrt(1.0 - rho * rho)
        self._placement = rho * self._placement + q * cfg.placement_noise_m * self._normal(2)
        rho = math.exp(-dt / cfg.face_angle_tau_s)
        q = math.sqrt(1.0 - rho * rho)
        self._face_err = rho * self._face_err + q * math.radians(cfg.face_angle_noise_deg) * float(
            self._rng.standard_normal()
        )

    def _cube_pose(self, robot: Pose2D) -> CubePose:
        assert self._pos is not None
        pos = self._pos + self._placement
        yaw = math.atan2(robot.y - pos[1], robot.x - pos[0]) + self._face_err
        c, s = math.cos(yaw), math.sin(yaw)
        rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        rot = rz @ self._orientations[self.colour]
        return CubePose(float(pos[0]), float(pos[1]), self._height(robot, pos), rot)

    def _choose_line_keep_off_point(self, robot: FloatArray) -> FloatArray:
        """Red for an open line (see ``teaching.curves``), near the end where the robot stands
        and in front of it, so it turns little: a wall's where the cube is when red is shown
        (held straight on from the end, the robot stopped short of it); a split's
        ``line_keep_off_offset_m`` to the keep-off side of the point ``line_keep_off_back_m``
        straight on from the end, nearer the end or back along the line where that point is not
        free floor."""
        cfg = self.config
        path = self.path
        if self.kind == "wall" and self._pos is not None:
            # Red shown where the person stopped: straight ahead of the robot, on the line's
            # continuation (in a doorway, at the jamb the line ends at).
            return np.asarray(self._pos, dtype=np.float64).copy()
        noise = cfg.keep_off_noise_m * self._normal(2)
        end = path.polygon[-1]
        ahead = path.tangent[path.index(path.length)]
        left = np.array([-ahead[1], ahead[0]])
        side = 0.0 if self.kind == "wall" else (1.0 if self.line_side == "left" else -1.0)
        for along in (cfg.line_keep_off_back_m, 0.5 * cfg.line_keep_off_back_m, 0.0, -0.5 * cfg.line_keep_off_back_m):
            p = end + along * ahead + side * cfg.line_keep_off_offset_m * left + noise
            if self._standable(p) and float(np.hypot(*(p - robot))) >= self.view.min_range_m + 0.1:
                return np.asarray(p, dtype=np.float64)
        return np.asarray(end + cfg.line_keep_off_back_m * ahead + side * cfg.line_keep_off_offset_m * left)

    def _choose_keep_off_point(self, robot: FloatArray) -> FloatArray:
        """A point clearly on the keep-off side, as the README tells a person: about
        ``keep_off_offset_m`` from the border, or as far in as a small area allows (its middle),
        and of those points the one nearest the cube (the robot stands at the border's first
        vertex and turns towards it), on free floor. Where the robot already stands that far
        from such a point that the camera sees the cube's side, not mostly its top, that point;
        else (the robot stands in a small area) the deepest point off the robot's disc: the
        robot backs away as the person comes."""
        if not self.path.closed:
            return self._choose_line_keep_off_point(robot)
        assert self._pos is not None
        cfg = self.config
        path = self.path
        inside = self.keep_off is KeepOffSide.INSIDE
        n_one = path.index(path.length)
        idx = np.arange(0, n_one, 5)
        noise = cfg.keep_off_noise_m * self._normal(2)
        normals = path.inward[idx] if inside else -path.inward[idx]
        cands = np.vstack([path.points[idx] + cfg.keep_off_offset_m * f * normals + noise
                           for f in (1.0, 0.8, 0.65, 0.5, 0.35, 0.2)])
        cands = cands[np.array([point_in_polygon(p, path.polygon) == inside for p in cands], dtype=bool)]
        if len(cands):
            clear = point_segment_distances(cands, path.polygon)
            gap = np.hypot(*(cands - robot).T)
            near = np.hypot(*(cands - self._pos).T)
            # A person puts the cube about the offset in, or as far in as the area allows.
            enough = min(cfg.keep_off_offset_m, float(clear.max())) * 0.8
            far = gap >= self.view.min_range_m + 0.15
            seen = (clear >= enough) & far
            if self._sees is not None and seen.any():
                # Not behind a pillar or a table from where the robot stands: shown there, the
                # cube stays hidden and the teaching fails, so a person puts it where the robot
                # sees it, as the README asks, less deep in if it must (a pillar fills the
                # middle of a small area).
                visible = self._sees(robot, cands)
                for depth in (enough, 0.5 * enough):
                    ok = (clear >= depth) & far & visible
                    for k in np.flatnonzero(ok)[np.argsort(near[ok])]:
                        if self._standable(cands[k]):
                            return np.asarray(cands[k], dtype=np.float64)
            if not seen.any():
                # The robot stands in a small area: as deep in as the area allows, perhaps where
                # the robot stands. Carried there, the cube is held in view beyond the range the
                # robot backs away from (``_keep_off_view``), so the robot makes room as the
                # person comes; put down off the middle, its few centimetres from the learned
                # border would leave the side uncertain.
                seen = clear >= 0.8 * float(clear.max())
            for k in np.flatnonzero(seen)[np.argsort(near[seen])][:200]:
                if self._standable(cands[k]):
                    return np.asarray(cands[k], dtype=np.float64)
        if inside:
            return interior_point(path.polygon)
        return path.points[0] - 0.3 * path.inward[0]

    def _is_free(self, p: FloatArray) -> bool:
        return True if self._free_at is None else bool(self._free_at(p))

    def _standable(self, p: FloatArray) -> bool:
        """Free floor under the cube: its centre and its four sides."""
        h = 0.5 * self.cube.size_m
        around = p + np.array([[0.0, 0.0], [h, 0.0], [-h, 0.0], [0.0, h], [0.0, -h]])
        return all(self._is_free(q) for q in around)

    def _on_free_floor(self, robot: Pose2D, p: FloatArray) -> FloatArray:
        """``p`` (2,) if the cube can stand there, else the nearest standable point on the way
        back to the robot (a person cannot hold the cube inside a wall or a cupboard)."""
        if self._free_at is None or self._standable(p):
            return p
        here = robot.xy
        for f in np.linspace(0.95, 0.0, 20):
            q = here + f * (p - here)
            if self._standable(q):
                return np.asarray(q, dtype=np.float64)
        return p
