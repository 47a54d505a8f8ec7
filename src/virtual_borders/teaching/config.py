"""Settings of a teaching session and of the follow controller, validated once on construction."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from enum import Enum

from ..errors import ConfigError
from .curves import LineRules


class KeepOffMethod(Enum):
    """How the keep-off point P (the border's seed) is found.

    PAPER: d = sqrt(|CP|² − |RC|²) along the robot's heading after it turned towards the marker.
    EXACT: the marker's 3-D position from its pose estimate, through the camera mount and the
    robot pose into the map frame.
    """

    PAPER = "paper"
    EXACT = "exact"


class BorderSource(Enum):
    """Which recorded path becomes the polygon.

    ROBOT_PATH: the paper, the robot's own pose history while recording. MARKER_TRAIL: the marker
    positions observed in the map frame while recording (the path the person actually showed; the
    follower's path lags behind it and cuts its corners).

    FUSED (the default): the marker trail, except where the person swung the cube round a robot
    that stood still (leading it round a corner): there the robot's position (see
    ``teaching.fusion``). Accurate whether the person walks the line or leads the robot.
    """

    ROBOT_PATH = "robot_path"
    MARKER_TRAIL = "marker_trail"
    FUSED = "fused"


def _check_positive(owner: object, allow_zero: tuple[str, ...] = ()) -> None:
    for f in fields(owner):  # type: ignore[arg-type]
        value = getattr(owner, f.name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            continue
        ok = math.isfinite(value) and (value >= 0 if f.name in allow_zero else value > 0)
        if not ok:
            bound = ">= 0" if f.name in allow_zero else "> 0"
            raise ConfigError(
                f"{type(owner).__name__}.{f.name}: expected a finite number {bound}, got {value!r}"
            )


@dataclass(frozen=True)
class ControllerConfig:
    """Follow-controller limits. Speeds in m/s and rad/s, accelerations in m/s² and rad/s².

    The defaults suit a TurtleBot 2 following a person at a slow walk: the Kobuki could do
    0.7 m/s, but a teacher walking a border goes slower and a gentle robot is easier to lead.
    """

    stop_distance_m: float = 0.5  # no forward motion closer than this to the target
    gain_v: float = 0.8  # 1/s: v = gain_v * (range - stop_distance)
    gain_omega: float = 2.0  # 1/s: omega = gain_omega * bearing
    v_max: float = 0.4
    omega_max: float = 1.5
    accel_v: float = 0.5
    accel_omega: float = 2.0
    # Forward speed falls linearly to 0 as the bearing grows to this: turn first, then drive.
    turn_in_place_bearing_rad: float = math.radians(60.0)
    # When only turning (KEEP_OFF, or within the stop distance), bearings below this count as
    # aligned, so detection noise does not make the robot twitch and never come to rest.
    heading_deadband_rad: float = math.radians(3.0)
    # A gap between commands longer than this means the loop stalled: restart from rest.
    stale_after_s: float = 0.5
    # The robot disc (TurtleBot 2 / Kobuki: 0.18 m) and the clearance kept from mapped obstacles
    # on top of it: the follower never drives the disc closer than this to an occupied cell of
    # the prior, whatever the target does.
    robot_radius_m: float = 0.18
    obstacle_margin_m: float = 0.05
    # While recording, a robot that has stood for ``TeachingConfig.stall_after_s`` with the target
    # held still (within ``still_distance_m``) that long inside the stop distance comes closer,
    # down to this (an acute corner: the person waits for the robot, the robot for the person).
    # Not below what the camera still sees.
    min_stop_distance_m: float = 0.35
    # In KEEP_OFF the robot backs straight away from a target nearer than this (at
    # ``back_off_speed_m_s`` at most, within the obstacle guard): it makes room for the person
    # to put the cube down in a small area the robot stands in, and it sees the cube's side from
    # there (the default mount sees the cube's front at 40° below the line of sight, within the
    # marker interface's 50°; at the edge of the view, 0.42 m, it would be 48°). 0: off.
    keep_off_range_m: float = 0.55
    back_off_speed_m_s: float = 0.1

    def __post_init__(self) -> None:
        _check_positive(
            self, allow_zero=("stop_distance_m", "heading_deadband_rad", "obstacle_margin_m", "keep_off_range_m")
        )
        if self.min_stop_distance_m > self.stop_distance_m and self.stop_distance_m > 0:
            raise ConfigError(
                f"ControllerConfig.min_stop_distance_m: expected <= stop_distance_m = {self.stop_distance_m}, "
                f"got {self.min_stop_distance_m!r}"
            )


@dataclass(frozen=True)
class FusionConfig:
    """How the FUSED border source tells a corner the robot was led round (see
    ``teaching.fusion``). Lengths in metres, angles in radians, speeds in m/s.

    A corner is a turn of the robot's heading by at least ``min_turn_rad`` within
    ``pivot_travel_m`` of travel, at least ``min_in_place_fraction`` of it made below
    ``still_speed_m_s`` (turning on the spot), where the robot stood within ``on_trail_m`` of the
    cube's trail (``far_on_trail_m`` for a turn made mostly standing), while the cube stayed
    within ``max_reach_m`` of it, on an arc (the 90th percentile of its distance from the robot
    at most ``max_arc_ratio`` times the 10th; ``far_max_arc_ratio`` for a pivot farther than
    ``on_trail_m`` or a turn made less than ``far_in_place_fraction`` standing), and its bearing
    turned by at least
    ``min_sweep_fraction`` of the robot's turn, and it came back towards the pivot by at most
    ``max_retreat_m`` before the turn (one who overshot the corner and came back) and moved at
    most ``max_held_travel_m``, and ``max_held_pace_fraction`` of its distance at the
    recording's median speed, in the ``held_window_s`` before it (held past the corner until
    the robot stood there), and after it
    drew at least ``min_lead_on_m`` farther from the pivot within ``search_m`` of trail (led on
    along the next edge). The cut-off
    trail begins at the trail point
    nearest the pivot up to ``search_m`` back along the trail. The path ends at the robot's final
    position when the trail passed within ``end_snap_m`` of it in its last ``search_m``.

    The defaults come from where the two ways of teaching separate in simulation: a robot led
    round a corner turned 37-100 % of it standing, one chasing a walked line at most 30 %.
    """

    min_turn_rad: float = math.radians(35.0)
    pivot_travel_m: float = 0.3
    still_speed_m_s: float = 0.03
    min_in_place_fraction: float = 0.33
    on_trail_m: float = 0.1
    # Where an edge after a led corner is shorter than the swing's radius the cube's arc ends
    # past the next corner, and the robot stands there up to ~0.18 m from the trail: a pivot
    # up to this far off counts when at least ``far_in_place_fraction`` of the turn was made
    # standing. In simulation such corners turned 44-59 % standing; a follower that stopped
    # 0.13-0.2 m short of a walked corner and turned after the person, 35 %.
    far_on_trail_m: float = 0.2
    far_in_place_fraction: float = 0.4
    # ... and when the cube went round it on a tight arc: guided corners with the pivot that far
    # off kept the arc ratio (below) at 1.04-1.2 (34 of 35 in three seed sets; one 1.41). A
    # follower that cut inside a walked corner, stood there and turned after the person
    # walking past (a slow walker, a star's inner corner, a zigzag) drew 1.32-1.48.
    # A turn on the trail made less than ``far_in_place_fraction`` standing needs the tight arc
    # too: of 1233 guided corners (three seed sets and the borders outside the evaluation's
    # shapes) the 30 made below 0.4 standing drew at most 1.33 (2 above 1.3); a follower that
    # stopped short of a walked triangle's 49-degree corner, 0.33 standing, drew 1.48.
    far_max_arc_ratio: float = 1.3
    # A person leading the robot holds the cube past the corner until the robot stands there,
    # and only then swings it round: in the ``held_window_s`` before the turn the cube moved at
    # most 0.23 m in 868 guided corners (the evaluation's and the development set's seeds, the
    # borders outside the evaluation's shapes; median 0.11 m; the window takes in the swing's
    # first steps). One who walks the line walks on at pace (0.2 m/s: 0.30-0.35 m in 1.5 s):
    # a follower standing at a walked star's inner corner turned after the person walking out
    # round the tip, and that read as led and cut the tip off. A slow walker moves less than
    # that, so the cube must also have moved less than ``max_held_pace_fraction`` of what it
    # covers at the recording's typical pace (its median speed) in that time: guided corners
    # 0-0.70 of it (median 0.33), followers' led-looking turns 0.92-1.05. Walked at 0.1 m/s,
    # seven borders outside the evaluation (a star, triangle, kite, zigzag, trapezoid, L and
    # pentagon; 21 trials) went 0.838 -> 0.895 in the mean, none lower.
    held_window_s: float = 1.5
    max_held_travel_m: float = 0.26
    max_held_pace_fraction: float = 0.8
    max_reach_m: float = 1.2
    min_sweep_fraction: float = 0.5
    # Led corners in simulation keep the ratio at 1.1-1.2; a person walking on round a corner
    # while the robot turns after it from where it stopped draws 1.8-2.4.
    max_arc_ratio: float = 1.5
    # A person leading the robot holds the cube past the corner until the robot stands there,
    # then swings it round: once past the pivot the cube only draws away from it before the
    # turn (the arc's start brought it back at most 0.072 m in 620 guided corners of the
    # development set and the evaluation's seeds). One who overshot the corner and came back
    # brings it back towards the robot (0.08-0.22 m where such a turn passed the other rules).
    max_retreat_m: float = 0.1
    # A person who led the robot round a corner leads it on along the next edge, so the cube
    # draws away from the pivot: in 929 guided corners of the three seed sets the trail went on
    # at least 0.66 m after the turn. A robot turning after a person who ends the recording
    # (walked on past the start of a triangle, round the end of a thin strip) has no next edge:
    # there the trail went on 0-0.07 m.
    min_lead_on_m: float = 0.15
    # Where the robot's path runs within ``blend_full_m`` of the fused path the two are averaged,
    # tapering to nothing at ``blend_m`` (0: off): two observations of one line, each with the
    # localization error of its own moment. Chosen on a development set (the evaluation's trials
    # with other seeds, ``vborders evaluate --seed-offset 7000``): against 0.08 m with no full
    # band it raised guide's mean region IoU by 0.009 and lowered walk's by 0.001, novice's by 0.002.
    blend_m: float = 0.12
    blend_full_m: float = 0.06
    # Once at least ``led_blend_min_corners`` corners were read as led, the person leads the
    # robot: it drives each edge behind a cube held on the line, so its path is the better
    # observation there (only its own localization error; the trail adds the heading error
    # times the cube's range, and the hand's). Then each point within ``led_blend_full_m`` of
    # the robot's path moves ``led_blend_weight`` of the way to it, tapering to nothing at
    # ``led_blend_m`` (0: off). A walked border has no led corner and keeps the midpoint: the
    # follower's lagging path is the worse one beyond a few centimetres. A person who leads,
    # leads round every corner (every guided recording of three seed sets had at least 4); one
    # led-looking turn in a walked recording is a follower that stalled at a corner (with one
    # enough, such `novice` trials fell by 0.012-0.029). Chosen on the development set (seed
    # offset 7000, `guide` mean region IoU 0.9325 -> 0.9387, min 0.862 -> 0.876) and held on
    # the untouched seeds (13000: 0.9345 -> 0.9397, min 0.866 -> 0.889).
    led_blend_m: float = 0.2
    led_blend_full_m: float = 0.14
    led_blend_weight: float = 0.8
    led_blend_min_corners: int = 2
    search_m: float = 1.0
    # The trail observed during the turn is cut, less this fraction of the turn at either end.
    turn_trim: float = 0.05
    # The path ends where the robot stood when recording ended, if the cube passed within this.
    end_snap_m: float = 0.3

    def __post_init__(self) -> None:
        _check_positive(self, allow_zero=("turn_trim", "blend_m", "blend_full_m", "led_blend_m", "led_blend_full_m"))
        for band, full in (("blend_m", "blend_full_m"), ("led_blend_m", "led_blend_full_m")):
            if getattr(self, band) > 0 and getattr(self, full) > getattr(self, band):
                raise ConfigError(
                    f"FusionConfig.{full}: expected <= {band} = {getattr(self, band)}, got {getattr(self, full)!r}"
                )
        if not 0.0 < self.led_blend_weight <= 1.0:
            raise ConfigError(
                f"FusionConfig.led_blend_weight: expected a fraction in (0, 1], got {self.led_blend_weight!r}"
            )
        if not 0.0 <= self.turn_trim < 0.5:
            raise ConfigError(f"FusionConfig.turn_trim: expected a fraction in [0, 0.5), got {self.turn_trim!r}")
        for name in ("min_in_place_fraction", "far_in_place_fraction", "min_sweep_fraction"):
            v = getattr(self, name)
            if not 0.0 < v <= 1.0:
                raise ConfigError(f"FusionConfig.{name}: expected a fraction in (0, 1], got {v!r}")
        if self.far_on_trail_m < self.on_trail_m:
            raise ConfigError(
                f"FusionConfig.far_on_trail_m: expected >= on_trail_m = {self.on_trail_m}, got {self.far_on_trail_m!r}"
            )


@dataclass(frozen=True)
class TeachingConfig:
    """Settings of one teaching session (lengths in metres, times in seconds)."""

    keep_off_method: KeepOffMethod = KeepOffMethod.EXACT
    border_source: BorderSource = BorderSource.FUSED
    # The paper: teaching is done once the robot has not moved for 10 s in Keep Off.
    done_after_still_s: float = 10.0
    # "Not moved": commanded |v|, |omega| below these and the pose within still_distance_m /
    # still_angle_rad of where the still period began (tolerates a few cm of localization jitter).
    still_speed_eps: float = 0.01
    still_omega_eps: float = 0.05
    still_distance_m: float = 0.05
    still_angle_rad: float = 0.1
    # The robot keeps heading for the last seen target this long, then stops.
    target_lost_timeout_s: float = 0.5
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    fusion: FusionConfig = field(default_factory=FusionConfig)
    # Extraction: RDP tolerance and recorder step, in map cells (the paper's 2.5 cm grid -> 1.25 cm).
    simplify_tolerance_cells: float = 0.5
    record_min_step_cells: float = 0.5
    # Smaller enclosed areas are a failed recording, not a border: the smallest teachable area,
    # at most 0.5 m². 0.1 m² is the TurtleBot 2's own footprint (a disc 0.36 m wide).
    min_area_m2: float = 0.1
    # Where the recorded path crosses itself, a loop smaller than this is a wobble (the usual
    # overlap where a loop closes, a curl at a corner) and is cut off; a larger one makes the
    # border genuinely self-intersecting, and the teaching fails.
    max_crossing_loop_m2: float = 0.05
    # Out-and-back excursions (a corner overshot and walked back, a step back, shuffling on the
    # spot) are cut from the recorded path before simplification: a sub-path that returns to
    # within ``retrace_width_m`` of where it left, its return leg that close to its outgoing one,
    # each leg at most ``max_retrace_leg_m``. The width is about 2 sigma of the trail's noise
    # (3 cm localization plus a few cm detection), well below a narrow border (a 0.3 m strip);
    # the leg bounds what a person plausibly overshoots. 0 switches it off.
    retrace_width_m: float = 0.08
    max_retrace_leg_m: float = 1.0
    # The keep-off point must lie at least this far from the border, or the side is uncertain and
    # the teaching fails: about 3 sigma of amcl-like localization (3 cm) plus the cube's detected
    # position (a few cm at 1-2 m) plus half a map cell.
    side_margin_m: float = 0.10
    # Pose plausibility: a step between consecutive poses faster than these (plus the slack)
    # is a localization jump. It pauses recording (never recorded) and, unless the pose comes
    # back within ``jump_grace_s``, ends the teaching FAILED. Sized for a TurtleBot 2 (0.7 m/s,
    # 180 deg/s) with room for amcl's corrections.
    max_speed_m_s: float = 1.0
    max_turn_rate_rad_s: float = 3.0
    jump_slack_m: float = 0.08
    jump_slack_rad: float = 0.15
    jump_grace_s: float = 1.0
    # Stall: no progress (the robot within still_distance_m) for this long while following is
    # shown as ``StepResult.stalled``; it never ends a recording.
    stall_after_s: float = 3.0
    # Round an obstacle along the cube's trail: while recording, where the obstacle guard leaves
    # the robot no straight way to the cube (it cut a corner after the person and faces a
    # pillar, or the cube went on round a table's corner), the robot drives to the newest point
    # of the cube's own trail, within its last ``detour_search_m``, that it can reach straight,
    # and on from there: the person walked there. A point counts as reached within
    # ``detour_reach_m``. 0 switches it off (the robot waits for a straight way, as before).
    detour_search_m: float = 3.0
    detour_reach_m: float = 0.1
    # Leaving the border: after the side is decided the robot backs off until its disc is this
    # far (robot radius + this margin) clear of the keep-off side, at ``back_off_speed_m_s``;
    # it gives up (and says why in the outcome) after ``back_off_timeout_s``.
    # ``back_off`` False merges at once (a robot that is moved by hand, a test feeding poses).
    back_off: bool = True
    back_off_margin_m: float = 0.05
    back_off_speed_m_s: float = 0.1
    back_off_timeout_s: float = 15.0
    # A recording that runs past its start and retraces the beginning is cut where it came
    # closest to the start, if the cut-off tail stays this close to the path's beginning.
    close_loop_distance_m: float = 0.5
    border_value: int = 100
    # Open curves (a recording whose end is ``lines.open_distance_m`` or more from its start):
    # walls and splits, see ``teaching.curves``.
    lines: LineRules = field(default_factory=LineRules)

    def __post_init__(self) -> None:
        if not isinstance(self.keep_off_method, KeepOffMethod):
            raise ConfigError(
                f"TeachingConfig.keep_off_method: expected a KeepOffMethod, got {self.keep_off_method!r}"
            )
        if not isinstance(self.border_source, BorderSource):
            raise ConfigError(
                f"TeachingConfig.border_source: expected a BorderSource, got {self.border_source!r}"
            )
        if not isinstance(self.fusion, FusionConfig):
            raise ConfigError(f"TeachingConfig.fusion: expected a FusionConfig, got {self.fusion!r}")
        if not isinstance(self.controller, ControllerConfig):
            raise ConfigError(
                f"TeachingConfig.controller: expected a ControllerConfig, got {self.controller!r}"
            )
        _check_positive(
            self,
            allow_zero=(
                "close_loop_distance_m",
                "jump_slack_m",
                "jump_slack_rad",
                "back_off_margin_m",
                "retrace_width_m",
                "max_retrace_leg_m",
                "detour_search_m",
            ),
        )
        if self.min_area_m2 > 0.5:
            raise ConfigError(
                f"TeachingConfig.min_area_m2: expected at most 0.5 m² (the smallest teachable area), "
                f"got {self.min_area_m2!r}"
            )
        if not (isinstance(self.border_value, int) and 1 <= self.border_value <= 100):
            raise ConfigError(
                f"TeachingConfig.border_value: expected an integer in 1..100, got {self.border_value!r}"
            )
