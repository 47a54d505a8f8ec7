"""The side is never silently wrong, following is safe near obstacles, stalls and localization
jumps are states, and the robot leaves the border it taught."""

from __future__ import annotations

import dataclasses
import itertools
import math
import re

import numpy as np
import pytest
from teaching_helpers import MOUNT, simulate_teaching, square, target_for

from virtual_borders.core.border import KeepOffSide
from virtual_borders.core.geometry import Pose2D, point_in_polygon, point_segment_distances, signed_area
from virtual_borders.core.grid import OCCUPIED, OccupancyGrid
from virtual_borders.errors import ConfigError, TeachingError
from virtual_borders.interfaces.scripted import ScriptedInterface
from virtual_borders.teaching.config import BorderSource, ControllerConfig, FusionConfig, TeachingConfig
from virtual_borders.teaching.controller import VelocityCommand
from virtual_borders.teaching.events import ACTIVE_STATES, Event, EventKind, OutcomeKind, TeachingState
from virtual_borders.teaching.extraction import extract_polygon, remove_small_loops
from virtual_borders.teaching.fusion import _travel_before, find_swings, fuse_border_path
from virtual_borders.teaching.safety import ObstacleGuard
from virtual_borders.teaching.session import TeachingSession

BORDER = square(2.0, 1.0, 1.0)
PRIOR = OccupancyGrid.filled(200, 200, 0.025)  # 5 m x 5 m, all free


# ------------------------------------------------------------------ the side is certain or failed


def test_keep_off_point_too_close_to_the_border_fails_and_leaves_the_map() -> None:
    near = np.array([2.0, 1.05])  # 5 cm inside the bottom edge, below the 10 cm margin
    run = simulate_teaching(BORDER, near, prior=PRIOR)
    s = run.session
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.FAILED, s.outcome
    assert "from the border" in s.outcome.reason and "at least 0.1 m" in s.outcome.reason
    assert s.border is None and s.posterior is None


def test_keep_off_point_beyond_the_margin_is_accepted() -> None:
    ok = np.array([2.0, 1.2])
    run = simulate_teaching(BORDER, ok, prior=PRIOR)
    assert run.session.outcome is not None and run.session.outcome.kind is OutcomeKind.DONE, run.session.outcome


def test_red_shown_before_the_loop_is_closed_fails_instead_of_closing_it_with_a_straight_line() -> None:
    """Red (a false colour, or a person who stops early) three edges round a 2 m square: the
    recording ends about 2 m from its start. Before, the gap was closed with a straight line, a
    border nobody walked, and the side judged against it."""
    square2 = square(2.0, 1.5, 1.5)
    run = simulate_teaching(square2, np.array([2.5, 2.5]), prior=PRIOR, overshoot=-2.0)
    s = run.session
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.FAILED, s.outcome
    assert "from where it began" in s.outcome.reason and "walk on round the area" in s.outcome.reason
    assert s.border is None and s.posterior is None


def test_margin_is_a_config_value() -> None:
    near = np.array([2.0, 1.05])
    run = simulate_teaching(BORDER, near, config=TeachingConfig(side_margin_m=0.02), prior=PRIOR)
    assert run.session.outcome is not None and run.session.outcome.kind is OutcomeKind.DONE


def _recorded(iface: ScriptedInterface, config: TeachingConfig) -> tuple[TeachingSession, float]:
    """A session that recorded BORDER walked by the robot with the cube on the line ahead."""
    s = TeachingSession(iface, MOUNT, config, prior=PRIOR)
    iface.push(Event(EventKind.RECORD, 0.0))
    ring = np.vstack([BORDER, BORDER[:1]])
    t = 0.0
    for a, b in itertools.pairwise(ring):
        heading = math.atan2(*(b - a)[::-1])
        for f in np.linspace(0.0, 1.0, 40, endpoint=False):
            p = a + f * (b - a)
            pose = Pose2D(float(p[0]), float(p[1]), heading)
            iface.set_target(target_for(pose, p))
            s.step(t, pose, None)
            t += 0.1
        # turn on the spot at the corner, within a TurtleBot's turn rate
        for k in range(1, 11):
            pose = Pose2D(float(b[0]), float(b[1]), heading + k * math.pi / 20)
            iface.set_target(target_for(pose, b))
            s.step(t, pose, None)
            t += 0.1
    assert s.state is TeachingState.RECORD
    return s, t


def test_disagreeing_keep_off_indications_fail() -> None:
    """The exact point lies inside, the paper's heading-distance point far outside."""
    iface = ScriptedInterface()
    cfg = TeachingConfig(done_after_still_s=1.0, back_off=False)
    s, t = _recorded(iface, cfg)
    pose = Pose2D(1.0, 1.0, math.pi / 4)  # turned during the last corner to face the inside
    iface.push(Event(EventKind.FINISH, t))
    inside = target_for(pose, np.array([1.5, 1.5]))
    # A reported camera distance of 4 m puts the paper's point 4 m ahead, beyond the square.
    from virtual_borders.interfaces.base import Target

    iface.set_target(Target(inside.position_robot, 4.0))
    for k in range(40):
        s.step(t + 0.1 * k, pose, None)
        if s.outcome is not None:
            break
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.FAILED, s.outcome
    assert "disagree" in s.outcome.reason
    assert s.posterior is None


def test_agreeing_indications_are_done() -> None:
    iface = ScriptedInterface()
    cfg = TeachingConfig(done_after_still_s=1.0, back_off=False)
    s, t = _recorded(iface, cfg)
    pose = Pose2D(1.0, 1.0, math.pi / 4)
    iface.push(Event(EventKind.FINISH, t))
    iface.set_target(target_for(pose, np.array([1.5, 1.5])))
    for k in range(40):
        s.step(t + 0.1 * k, pose, None)
        if s.outcome is not None:
            break
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.DONE, s.outcome
    assert s.border is not None and s.border.side is KeepOffSide.INSIDE


def test_keep_off_backs_away_from_a_close_cube_and_ends_when_the_robot_cannot_move() -> None:
    """The cube put down 0.4 m ahead: the robot is told to back away from it. A robot blocked
    behind stays where it is; that counts as standing still, so the keep-off still ends (before,
    the backing command alone kept it 'moving' for ever)."""
    iface = ScriptedInterface()
    cfg = TeachingConfig(done_after_still_s=1.0, back_off=False)
    s, t = _recorded(iface, cfg)
    pose = Pose2D(1.0, 1.0, math.pi / 4)
    iface.push(Event(EventKind.FINISH, t))
    iface.set_target(target_for(pose, np.array([1.0 + 0.4 * math.cos(math.pi / 4), 1.0 + 0.4 * math.sin(math.pi / 4)])))
    speeds = []
    for k in range(60):
        speeds.append(s.step(t + 0.1 * k, pose, None).command.v)
        if s.outcome is not None:
            break
    assert min(speeds) < -0.01  # backing away
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.DONE, s.outcome


def test_genuine_self_intersection_fails_with_the_crossing_named() -> None:
    eight = np.array([[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]])  # a bow tie of two 1 m² lobes
    path = np.vstack([np.linspace(a, b, 50) for a, b in zip(eight, np.roll(eight, -1, axis=0))])
    with pytest.raises(TeachingError, match=r"crosses itself at \(1.00, 1.00\)"):
        extract_polygon(path, 0.0125, 0.1, close_distance_m=0.0, max_loop_m2=0.05)


def test_closing_overlap_is_trimmed_before_judging() -> None:
    """A loop that runs on past its start and curls back across the first edge is not a bow tie."""
    ring = np.vstack([np.linspace(a, b, 40, endpoint=False) for a, b in zip(BORDER, np.roll(BORDER, -1, axis=0))])
    tail = np.array([[1.05, 0.97], [1.15, 0.93], [1.2, 1.05], [1.1, 1.08]])  # past the start and back
    poly = extract_polygon(np.vstack([ring, tail]), 0.0125, 0.25, close_distance_m=0.5, max_loop_m2=0.05)
    assert abs(abs(signed_area(poly)) - 4.0) < 0.05


def test_small_crossing_loop_is_cut_off() -> None:
    """The person overshot the corner (2, 0) by 10 cm and came back across the edge: the 40 cm²
    curl is cut off, the square stays."""
    curl = np.array([[0.0, 0.0], [2.1, 0.0], [2.05, -0.08], [1.95, 0.1], [2.0, 2.0], [0.0, 2.0]])
    out = remove_small_loops(curl, 0.05)
    assert abs(abs(signed_area(out)) - 4.0) < 0.1
    assert float(np.max(out[:, 0])) < 2.05 and float(np.min(out[:, 1])) > -0.01
    with pytest.raises(TeachingError, match="crosses itself"):
        remove_small_loops(curl, 0.001)


def test_area_below_the_smallest_teachable_area_fails() -> None:
    small = square(0.3, 1.0, 1.0)  # 0.09 m², below the default 0.1 m² (the robot's footprint)
    run = simulate_teaching(small, np.array([1.15, 1.15]), prior=PRIOR, lead=0.6)
    s = run.session
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.FAILED, s.outcome
    assert "at least 0.1 m²" in s.outcome.reason
    assert s.posterior is None


def test_smallest_teachable_area_is_at_most_half_a_square_metre() -> None:
    assert TeachingConfig().min_area_m2 <= 0.5
    with pytest.raises(ConfigError, match="min_area_m2"):
        TeachingConfig(min_area_m2=0.6)


# ------------------------------------------------------------------ the fused border


def test_fused_path_keeps_the_trail_of_a_person_walking_the_line() -> None:
    trail = np.array([[x, 0.0] for x in np.linspace(0, 2, 41)] + [[2.0, y] for y in np.linspace(0.05, 2, 40)])
    tt = np.arange(len(trail)) * 0.1
    # The robot lags 0.5 m and cuts the corner, turning gradually while it drives.
    lag = np.clip(tt - 1.5, 0, None)
    track = []
    for k, t in enumerate(tt):
        s = 0.3 * lag[k]
        if s < 1.7:
            track.append((t, s, 0.0, 0.0))
        else:
            a = min(1.0, (s - 1.7) / 0.6)
            track.append(
                (
                    t,
                    1.7 + 0.3 * math.sin(a * math.pi / 2),
                    0.3 * (1 - math.cos(a * math.pi / 2)) + max(0.0, s - 2.3),
                    a * math.pi / 2,
                )
            )
    # No corner is read as led: without the blend the fused path is the trail itself.
    assert np.array_equal(fuse_border_path(trail, tt, np.array(track), FusionConfig(blend_m=0.0)), trail)
    # The blend only nudges it where the robot's path runs along it; the corner stays the trail's.
    out = fuse_border_path(trail, tt, np.array(track))
    assert out.shape == trail.shape and float(np.max(np.hypot(*(out - trail).T))) < 0.04
    assert float(np.min(np.hypot(out[:, 0] - 2.0, out[:, 1]))) < 0.01


def test_fused_path_takes_the_corner_a_robot_was_led_round() -> None:
    """The cube is held 0.5 m past the corner (2, 0), then swung round the robot standing on it."""
    edge1 = [(x, 0.0) for x in np.linspace(0.0, 2.5, 51)]
    arc = [(2.0 + 0.5 * math.cos(a), 0.5 * math.sin(a)) for a in np.linspace(0.05, math.pi / 2, 20)]
    edge2 = [(2.0, y) for y in np.linspace(0.55, 2.0, 30)]
    trail = np.array(edge1 + arc + edge2)
    n1, n2 = len(edge1), len(arc)
    tt = np.concatenate(
        [np.arange(n1) * 0.1, n1 * 0.1 + 2.0 + np.arange(n2) * 0.1, (n1 + n2) * 0.1 + 2.0 + np.arange(len(edge2)) * 0.1]
    )
    track = []
    for t in np.arange(0.0, tt[-1] + 0.05, 0.05):
        if t < tt[n1 - 1] + 2.0:  # driving onto the corner
            track.append((t, min(2.0, 0.4 * t), 0.0, 0.0))
        elif t < tt[n1 + n2 - 1]:  # turning on the spot
            f = (t - tt[n1 - 1] - 2.0) / (tt[n1 + n2 - 1] - tt[n1 - 1] - 2.0)
            track.append((t, 2.0, 0.0, f * math.pi / 2))
        else:
            track.append((t, 2.0, min(2.0, 0.4 * (t - tt[n1 + n2 - 1])), math.pi / 2))
    out = fuse_border_path(trail, tt, np.array(track))
    # The overshoot past the corner and the arc are gone; the corner is where the robot turned.
    assert float(np.max(out[:, 0])) < 2.05
    assert float(np.min(np.hypot(out[:, 0] - 2.0, out[:, 1]))) < 0.02
    assert np.all(point_segment_distances(out, np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]]), closed=False) < 0.03)


def test_a_robot_turning_after_a_person_who_walks_on_round_the_corner_is_not_a_led_corner() -> None:
    """The person overshoots the corner (2, 0) by 0.4 m, comes back to it and walks on up the next
    edge; the robot, stopped 0.14 m short of the line inside the corner, turns on the spot after
    the cube, which draws away from it along the edge. Before, that read as a corner the robot
    was led round: the fused path took the robot's spot for the corner and cut it."""
    edge1 = [(x, 0.0) for x in np.linspace(0.0, 2.4, 49)]
    back = [(x, 0.0) for x in np.linspace(2.35, 2.0, 8)]
    edge2 = [(2.0, y) for y in np.linspace(0.05, 2.0, 40)]
    trail = np.array(edge1 + back + edge2)
    n0 = len(edge1) + len(back)
    # 0.5 m/s along the first edge, 0.25 m/s up the second (0.05 m per 0.2 s).
    tt = np.concatenate([np.arange(n0) * 0.1, n0 * 0.1 + np.arange(len(edge2)) * 0.2])
    pivot = (1.86, 0.1)  # 0.14 m from both edges' lines: within on_trail_m of the trail
    track = []
    for t in np.arange(0.0, tt[-1] + 0.05, 0.05):
        if t < tt[n0]:
            track.append((t, min(pivot[0], 0.4 * t), min(pivot[1], 0.1 * max(0.0, 0.4 * t - 1.46)), 0.0))
        elif t < tt[n0] + 3.0:  # turning on the spot after the cube walking up the edge
            track.append((t, pivot[0], pivot[1], (t - tt[n0]) / 3.0 * math.pi / 2))
        else:
            track.append((t, pivot[0], min(2.0, pivot[1] + 0.4 * (t - tt[n0] - 3.0)), math.pi / 2))
    out = fuse_border_path(trail, tt, np.array(track), FusionConfig(blend_m=0.0))  # the swing rule alone
    # The corner stays the trail's: some point of the path lies on it.
    assert float(np.min(np.hypot(out[:, 0] - 2.0, out[:, 1]))) < 0.03
    assert float(np.min(np.hypot(out[:, 0] - pivot[0], out[:, 1] - pivot[1]))) > 0.1


def test_a_robot_turning_after_a_person_who_overshot_and_came_back_is_not_a_led_corner() -> None:
    """The person carries the cube 0.4 m past the corner (2, 0); the follower stops 0.6 m short
    of it, at (1.8, 0.08). The person walks back towards the robot, then on round it at the
    nearest range its camera sees, while it turns on the spot after the cube: an arc round a
    robot turning standing, as when it is led. But a person leading holds the cube past the
    corner and only then swings it round; this one brought it 0.18 m back first. Before, that
    read as led and the corner was cut through the robot's spot, 0.2 m inside it."""
    pivot = np.array([1.8, 0.08])
    edge1 = [(x, 0.0) for x in np.linspace(0.0, 2.4, 97)]
    back = [(x, 0.0) for x in np.linspace(2.375, 2.22, 7)]
    r0 = float(np.hypot(2.22 - pivot[0], pivot[1]))
    a0 = math.atan2(-pivot[1], 2.22 - pivot[0])
    arc = [(pivot[0] + r0 * math.cos(a), pivot[1] + r0 * math.sin(a)) for a in np.linspace(a0, math.radians(80.0), 25)]
    edge2 = [(2.0, y) for y in np.linspace(0.55, 2.0, 30)]
    trail = np.array(edge1 + back + arc + edge2)
    n1, n2, n3 = len(edge1), len(back), len(arc)
    t_back = n1 * 0.05
    t_turn = t_back + n2 * 0.25 + 0.5
    t_end = t_turn + n3 * 0.2
    tt = np.concatenate([np.arange(n1) * 0.05, t_back + np.arange(n2) * 0.25, t_turn + np.arange(n3) * 0.2,
                         t_end + np.arange(len(edge2)) * 0.1])
    track = []
    for t in np.arange(0.0, tt[-1] + 0.05, 0.05):
        if t < t_turn:
            f = min(1.0, 0.4 * t / float(np.hypot(*pivot)))
            track.append((t, f * pivot[0], f * pivot[1], 0.0))
        elif t < t_end:
            track.append((t, pivot[0], pivot[1], (t - t_turn) / (t_end - t_turn) * math.radians(80.0)))
        else:
            track.append((t, pivot[0], pivot[1] + min(1.5, 0.3 * (t - t_end)), math.radians(80.0)))
    track_a = np.array(track)
    out = fuse_border_path(trail, tt, track_a, FusionConfig(blend_m=0.0))
    assert float(np.min(np.hypot(*(out - pivot).T))) > 0.05
    # The same turn with the cube held where it came to, never brought back: led.
    held = FusionConfig(blend_m=0.0, max_retreat_m=1.0)
    assert float(np.min(np.hypot(*(fuse_border_path(trail, tt, track_a, held) - pivot).T))) < 1e-9


def _led_round(pivot: tuple[float, float], arc_end_deg: float, creep_m_s: float = 0.0,
               standing_s: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A cube carried along y = 0 to 0.5 m past ``pivot``, where the robot has stopped, then swung
    round the robot at 0.5 m (to ``arc_end_deg``) and carried up x = 2. During the 4 s turn the
    robot first turns ``standing_s`` on the spot, then creeps forward at ``creep_m_s``."""
    px, py = pivot
    edge1 = [(x, 0.0) for x in np.linspace(0.0, px + 0.5, 51)]
    arc = [(px + 0.5 * math.cos(a), py + 0.5 * math.sin(a))
           for a in np.linspace(0.05, math.radians(arc_end_deg), 20)]
    y0 = arc[-1][1] + 0.05
    edge2 = [(2.0, y) for y in np.linspace(y0, y0 + 1.5, 30)]
    trail = np.array(edge1 + arc + edge2)
    n1, n2 = len(edge1), len(arc)
    t_turn = n1 * 0.1 + 2.0
    tt = np.concatenate([np.arange(n1) * 0.1, t_turn + np.arange(n2) * 0.2,
                         t_turn + n2 * 0.2 + np.arange(len(edge2)) * 0.1])
    t_end = t_turn + n2 * 0.2
    track = []
    x, y, th = 0.0, 0.0, 0.0
    for t in np.arange(0.0, tt[-1] + 0.05, 0.05):
        if t < t_turn:  # driving onto the spot
            f = min(1.0, 0.4 * t / math.hypot(px, py))
            x, y = f * px, f * py
        elif t < t_end:
            th = (t - t_turn) / (t_end - t_turn) * math.pi / 2
            if t - t_turn > standing_s:
                x += creep_m_s * 0.05 * math.cos(th)
                y += creep_m_s * 0.05 * math.sin(th)
        else:
            y = min(y + 0.02, y0 + 1.5)
        track.append((t, x, y, th))
    return trail, tt, np.array(track)


def test_a_follower_standing_off_the_trail_that_turned_after_the_cube_is_not_a_led_corner() -> None:
    """The robot stopped 0.15 m off the line short of a walked corner (a T's bar end) and turned
    after the cube going round it, a third of the turn standing: before, within 0.2 m of the
    trail that read as led and the fused path cut the corner through the robot's spot."""
    pivot = (1.85, 0.15)
    trail, tt, track = _led_round(pivot, 72.0, creep_m_s=0.05, standing_s=1.5)
    out = fuse_border_path(trail, tt, track, FusionConfig(blend_m=0.0))
    assert float(np.min(np.hypot(out[:, 0] - pivot[0], out[:, 1] - pivot[1]))) > 0.1
    # Standing through the whole turn there, it is a led corner (a guided corner after a short edge).
    led = fuse_border_path(trail, tt, _led_round(pivot, 72.0)[2], FusionConfig(blend_m=0.0))
    assert float(np.max(led[:, 0])) < 2.05


def test_a_follower_standing_off_the_trail_as_the_cube_passes_on_a_loose_arc_is_not_a_led_corner() -> None:
    """The robot stood 0.15 m off the trail and turned there wholly standing, while the cube's
    distance from it went from 0.42 to 0.6 m: a person walking past a follower that cut inside
    a corner (a slow walker, a zigzag), not one carrying the cube round it. Before, the far rule
    took it for led (in the pace sweep a walked trial fell to 0.62 with two such turns). The
    same turn with the cube at a steady 0.5 m (a guided corner after a short edge) is led."""
    pivot = (1.85, 0.15)
    trail, tt, track = _led_round(pivot, 72.0)
    cfg = FusionConfig()
    assert len(find_swings(trail, tt, track, cfg)) == 1
    ang = np.linspace(0.05, math.radians(72.0), 20)
    rad = np.linspace(0.42, 0.6, 20)
    loose = trail.copy()
    loose[51:71] = np.column_stack([pivot[0] + rad * np.cos(ang), pivot[1] + rad * np.sin(ang)])
    ranges = np.hypot(loose[51:71, 0] - pivot[0], loose[51:71, 1] - pivot[1])
    assert cfg.far_max_arc_ratio < np.percentile(ranges, 90) / np.percentile(ranges, 10) < cfg.max_arc_ratio
    assert not find_swings(loose, tt, track, cfg)
    assert len(find_swings(loose, tt, track, FusionConfig(far_max_arc_ratio=cfg.max_arc_ratio))) == 1


def test_a_robot_turning_after_the_cube_as_the_recording_ends_is_not_a_led_corner() -> None:
    """A turn made standing, off the trail, with the cube going round the robot: as led, except
    that the recording ends with it, so the cube never leads the robot on along a next edge (the
    person showed red past the start of a walked triangle, the robot still short of the corner).
    Before, it read as led and the border was cut through the robot's spot."""
    pivot = (1.85, 0.15)
    trail, tt, track = _led_round(pivot, 72.0)
    cfg = FusionConfig(blend_m=0.0, end_snap_m=0.01)  # the swing rule alone, no tail cut
    led = fuse_border_path(trail, tt, track, cfg)
    assert float(np.min(np.hypot(led[:, 0] - pivot[0], led[:, 1] - pivot[1]))) < 1e-9
    n = 51 + 20  # edge1 and the arc: the recording ends as the arc does
    ended = fuse_border_path(trail[:n], tt[:n], track[track[:, 0] <= tt[n - 1]], cfg)
    assert float(np.min(np.hypot(ended[:, 0] - pivot[0], ended[:, 1] - pivot[1]))) > 0.1
    assert np.allclose(ended, trail[:n])
    with pytest.raises(ConfigError, match="min_lead_on_m"):
        FusionConfig(min_lead_on_m=0.0)


def test_a_follower_lagging_round_an_acute_last_corner_keeps_that_corner() -> None:
    """A walked border whose last corner is a 40° tip: the person walks up to the tip (0, 0) and
    on down the first edge; the follower, straight-line 0.5 m behind, is still on the last edge
    0.7 m short of the tip (1.2 m of path behind the cube) when the recording ends. The path's tail is cut only where
    the robot got onto it. Before, the nearest point of the last ``search_m`` of path was that
    window's own start, 0.27 m from the robot, and the cut took the tip off."""
    half = math.radians(20.0)
    last_edge = [(-math.cos(half) * d, -math.sin(half) * d) for d in np.linspace(2.0, 0.0, 81)]
    first_edge = [(-math.cos(half) * d, math.sin(half) * d) for d in np.linspace(0.025, 0.5, 20)]
    trail = np.array(last_edge + first_edge)
    tt = np.arange(len(trail)) * 0.1
    robot = np.array([-math.cos(half) * 0.72, -math.sin(half) * 0.72 - 0.1])  # stopped short
    track = np.array([(tt[-1] - 1.0 + 0.1 * k, robot[0] - 0.01 * (10 - k), robot[1], 0.0) for k in range(11)])
    cfg = FusionConfig(blend_m=0.0)
    seg = np.hypot(*np.diff(trail, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    window_start = trail[int(np.searchsorted(s, s[-1] - cfg.search_m)) - 1]
    assert 0.2 < float(np.hypot(*(window_start - robot))) < cfg.end_snap_m  # the old cut's trigger
    out = fuse_border_path(trail, tt, track, cfg)
    assert float(np.min(np.hypot(*out.T))) < 1e-9  # the tip is kept
    assert np.array_equal(out, trail)


def test_the_fused_path_averages_the_trail_with_the_robot_path_where_they_run_together() -> None:
    """A trail wandering 3 cm either side of the line y = 0, the robot's path on the line: the
    fused path is nearer the line. Where the robot cut a corner 0.2 m inside, the trail's corner
    stays."""
    x = np.linspace(0.0, 2.0, 161)
    trail = np.column_stack([np.concatenate([x, np.full(80, 2.0)]),
                             np.concatenate([0.03 * np.sin(8 * x), np.linspace(0.0125, 1.0, 80)])])
    tt = np.arange(len(trail)) * 0.1
    track = [(t, min(1.8, 0.2 * t), 0.0, 0.0) for t in np.arange(0.0, 9.0, 0.05)]
    track += [(9.0 + t, 1.8 + 0.1 * t, min(1.0, 0.2 * t), 0.8) for t in np.arange(0.05, 8.0, 0.05)]
    on = fuse_border_path(trail, tt, np.array(track), FusionConfig(blend_m=0.08))
    off = fuse_border_path(trail, tt, np.array(track), FusionConfig(blend_m=0.0))
    straight = (off[:, 0] < 1.5) & (off[:, 1] < 0.5)
    # Half the gap where they meet, tapering to none at blend_m: here about a third less error.
    assert np.abs(on[straight, 1]).mean() < 0.7 * np.abs(off[straight, 1]).mean()
    corner = np.hypot(off[:, 0] - 2.0, off[:, 1]).argmin()
    assert np.hypot(*(on[corner] - off[corner])) < 0.005


def test_within_the_full_band_the_fused_path_is_the_midpoint_of_the_trail_and_the_robot_path() -> None:
    """A trail 5 cm beside the robot's path all along (the localization error of two moments):
    within blend_full_m the fused path runs halfway between; with no full band, a quarter."""
    x = np.linspace(0.0, 2.0, 81)
    trail = np.column_stack([x, np.full_like(x, 0.05)])
    tt = np.arange(len(trail)) * 0.1
    track = np.array([(t, min(2.0, 0.2 * t), 0.0, 0.0) for t in np.arange(0.0, 12.0, 0.05)])
    mid = fuse_border_path(trail, tt, track, FusionConfig(blend_m=0.12, blend_full_m=0.06))
    assert np.allclose(mid[:, 1], 0.025, atol=1e-9)
    taper = fuse_border_path(trail, tt, track, FusionConfig(blend_m=0.1, blend_full_m=0.0))
    assert np.allclose(taper[:, 1], 0.05 - 0.5 * 0.5 * 0.05, atol=1e-9)
    with pytest.raises(ConfigError, match="blend_full_m"):
        FusionConfig(blend_m=0.05, blend_full_m=0.06)


def test_once_corners_were_led_the_fused_path_trusts_the_robot_path_more_along_the_edges() -> None:
    """The led corner of ``_led_round`` with the robot's path 10 cm beside the trail along the
    first edge (the localization error of two moments). A person who leads the robot drives it
    behind the cube held on the line, so there the fused path goes ``led_blend_weight`` of the
    way to the robot's path. A recording with fewer led corners than ``led_blend_min_corners``
    (here one, against the default two: a walked one with a follower that stalled at a corner)
    keeps the walked blend, which at 10 cm apart moves it a sixth of the way, as does the same
    edge walked. Before, all three moved a sixth."""
    trail, tt, track = _led_round((2.0, 0.0), 90.0)
    shifted = track.copy()
    on_edge1 = (track[:, 0] < tt[50]) & (track[:, 1] > 0.3)
    shifted[on_edge1, 2] = -0.1
    cfg = FusionConfig()
    taper = 0.5 * (cfg.blend_m - 0.1) / (cfg.blend_m - cfg.blend_full_m)  # 10 cm: in the taper
    assert len(find_swings(trail, tt, shifted, cfg)) == 1  # the corner still reads as led
    one = FusionConfig(led_blend_min_corners=1)
    led = fuse_border_path(trail, tt, shifted, one)
    mid_edge = (led[:, 0] > 0.5) & (led[:, 0] < 1.0) & (np.abs(led[:, 1]) < 0.2)
    assert np.allclose(led[mid_edge, 1], -one.led_blend_weight * 0.1, atol=1e-9)
    single = fuse_border_path(trail, tt, shifted, cfg)
    assert np.allclose(single[mid_edge, 1], -taper * 0.1, atol=1e-9)
    walked = fuse_border_path(trail[:40], tt[:40], shifted[shifted[:, 0] <= tt[39]], one)
    assert not find_swings(trail[:40], tt[:40], shifted[shifted[:, 0] <= tt[39]], one)
    part = (walked[:, 0] > 0.5) & (walked[:, 0] < 1.0)
    assert np.allclose(walked[part, 1], -taper * 0.1, atol=1e-9)
    with pytest.raises(ConfigError, match="led_blend_weight"):
        FusionConfig(led_blend_weight=0.0)
    with pytest.raises(ConfigError, match="led_blend_full_m"):
        FusionConfig(led_blend_m=0.1, led_blend_full_m=0.14)
    with pytest.raises(ConfigError, match="led_blend_min_corners"):
        FusionConfig(led_blend_min_corners=0)


def test_the_far_trail_rule_is_validated() -> None:
    with pytest.raises(ConfigError, match="far_on_trail_m"):
        FusionConfig(on_trail_m=0.2, far_on_trail_m=0.1)
    with pytest.raises(ConfigError, match="far_in_place_fraction"):
        FusionConfig(far_in_place_fraction=1.5)
    with pytest.raises(ConfigError, match="max_retreat_m"):
        FusionConfig(max_retreat_m=-0.1)


def test_border_variants_include_every_source() -> None:
    run = simulate_teaching(BORDER, np.array([2.0, 2.0]), prior=PRIOR)
    variants = run.session.border_variants()
    assert {s for s, _ in variants} == set(BorderSource)
    assert TeachingConfig().border_source is BorderSource.FUSED


# ------------------------------------------------------------------ obstacles


def _wall_grid() -> OccupancyGrid:
    data = np.zeros((200, 200), dtype=np.int8)
    data[:, 120:124] = OCCUPIED  # a wall at x = 3.0 .. 3.1 m
    return OccupancyGrid(data, 0.025)


def test_robot_stops_short_of_a_mapped_obstacle_the_target_leads_it_past() -> None:
    grid = _wall_grid()
    iface = ScriptedInterface()
    cfg = TeachingConfig()
    s = TeachingSession(iface, MOUNT, cfg, prior=grid)
    target = np.array([4.5, 2.5])  # beyond the wall: the cube leads the robot straight at it
    pose = Pose2D(1.0, 2.5, 0.0)
    iface.push(Event(EventKind.GUIDE, 0.0))
    dt = 0.05
    closest = math.inf
    for k in range(600):
        t = k * dt
        iface.set_target(target_for(pose, target))
        c = s.step(t, pose, None).command
        pose = Pose2D(
            pose.x + c.v * math.cos(pose.theta) * dt,
            pose.y + c.v * math.sin(pose.theta) * dt,
            pose.theta + c.omega * dt,
        )
        closest = min(closest, 3.0 - pose.x)
    keep = cfg.controller.robot_radius_m + cfg.controller.obstacle_margin_m
    assert closest >= keep - 0.01  # never closer than the disc plus margin
    assert closest < keep + 0.15  # but it did come up to the wall
    assert s.state is TeachingState.START


def _follow_round_a_pillar(config: TeachingConfig) -> tuple[list[Pose2D], OccupancyGrid]:
    """A person walks east along y = 1 to (2.6, 1) and on north along x = 2.6, keeping 0.8 m
    ahead of the robot (waiting while it lags); a pillar stands inside the corner at
    x 2.0..2.3, y 1.35..1.65. Chasing the cube straight, the robot cuts the corner towards the
    pillar, and the guard stops it."""
    data = np.zeros((160, 160), dtype=np.int8)  # 4 m x 4 m at 0.025 m
    data[54:66, 80:92] = OCCUPIED
    grid = OccupancyGrid(data, 0.025)
    line = np.array([[1.2, 1.0], [2.6, 1.0], [2.6, 3.2]])
    iface = ScriptedInterface()
    s = TeachingSession(iface, MOUNT, config, prior=grid)
    pose = Pose2D(1.0, 1.0, 0.0)
    iface.push(Event(EventKind.RECORD, 0.0))
    dt, walked, poses = 0.05, 0.0, [pose]
    length = float(np.sum(np.hypot(*np.diff(line, axis=0).T)))
    for k in range(1600):  # 80 s
        cube = _along_line(line, walked)
        if math.dist((pose.x, pose.y), tuple(cube)) < 0.8:
            walked = min(length, walked + 0.3 * dt)
        iface.set_target(target_for(pose, cube))
        c = s.step(k * dt, pose, None).command
        pose = Pose2D(
            pose.x + c.v * math.cos(pose.theta) * dt,
            pose.y + c.v * math.sin(pose.theta) * dt,
            pose.theta + c.omega * dt,
        )
        poses.append(pose)
    return poses, grid


def _along_line(line: np.ndarray, s: float) -> np.ndarray:
    seg = np.hypot(*np.diff(line, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    i = min(int(np.searchsorted(cum, s, side="right")) - 1, len(seg) - 1)
    f = min(1.0, (s - cum[i]) / seg[i])
    out: np.ndarray = line[i] + f * (line[i + 1] - line[i])
    return out


def test_a_robot_blocked_by_a_pillar_follows_the_cubes_trail_round_it() -> None:
    cfg = TeachingConfig()
    poses, grid = _follow_round_a_pillar(cfg)
    keep = cfg.controller.robot_radius_m + cfg.controller.obstacle_margin_m
    guard = ObstacleGuard(grid, cfg.controller.robot_radius_m, cfg.controller.obstacle_margin_m)
    assert min(guard.clearance(p.x, p.y) for p in poses) >= keep - 0.01  # never too close
    assert max(p.y for p in poses) > 2.4  # round the corner and on up the next edge
    # Without the way round along the trail, the robot stands beside the pillar for good.
    stuck, _ = _follow_round_a_pillar(dataclasses.replace(cfg, detour_search_m=0.0))
    assert max(p.y for p in stuck) < 1.5


def test_guard_allows_turning_and_leaving_when_too_close() -> None:
    guard = ObstacleGuard(_wall_grid(), 0.18, 0.05)
    pose = Pose2D(2.85, 2.5, 0.0)  # 0.15 m from the wall, inside the kept clearance
    assert guard.limit(pose, VelocityCommand(0.3, 0.0), 0.5, 0.3).v == 0.0
    assert guard.limit(pose, VelocityCommand(0.0, 1.0), 0.5, 0.3).omega == 1.0
    back = guard.limit(pose, VelocityCommand(-0.2, 0.0), 0.5, 0.3)
    assert back.v == -0.2
    far = Pose2D(1.0, 2.5, 0.0)
    assert guard.limit(far, VelocityCommand(0.3, 0.0), 0.5, 0.3).v == 0.3


# ------------------------------------------------------------------ stall and acute corners


def test_stall_is_a_state_that_never_ends_the_recording() -> None:
    iface = ScriptedInterface()
    s = TeachingSession(iface, MOUNT, TeachingConfig(), prior=PRIOR)
    pose = Pose2D(1.0, 1.0, 0.0)
    iface.push(Event(EventKind.RECORD, 0.0))
    results = []
    for k in range(200):  # 20 s with the cube 0.3 m ahead and nobody moving
        iface.set_target(target_for(pose, np.array([1.3, 1.0])))
        results.append(s.step(0.1 * k, pose, None))
    assert not results[10].stalled
    assert results[-1].stalled and results[-1].state is TeachingState.RECORD
    assert s.outcome is None


def test_robot_closes_in_at_an_acute_corner_when_both_wait() -> None:
    """The cube stands 0.45 m ahead (inside the 0.5 m stop distance): after the stall time the
    robot comes closer, down to the minimum stop distance, instead of waiting forever."""
    iface = ScriptedInterface()
    cfg = TeachingConfig()
    s = TeachingSession(iface, MOUNT, cfg, prior=PRIOR)
    pose = Pose2D(1.0, 1.0, 0.0)
    cube = np.array([1.45, 1.0])
    iface.push(Event(EventKind.RECORD, 0.0))
    dt = 0.1
    for k in range(150):
        iface.set_target(target_for(pose, cube))
        c = s.step(k * dt, pose, None).command
        pose = Pose2D(pose.x + c.v * math.cos(pose.theta) * dt, pose.y, pose.theta + c.omega * dt)
    gap = float(cube[0] - pose.x)
    assert gap < 0.45 - 0.05
    assert gap >= cfg.controller.min_stop_distance_m - 0.02
    assert s.state is TeachingState.RECORD


def test_robot_does_not_close_in_on_a_cube_carried_round_it() -> None:
    """A person who overshot a corner walks back round the robot, the cube 0.42 m from it on
    an arc, slower than the stall time: no deadlock, so the robot only turns (creeping closer
    would also spoil the turn on the spot that marks a corner it was led round)."""
    iface = ScriptedInterface()
    cfg = TeachingConfig()
    s = TeachingSession(iface, MOUNT, cfg, prior=PRIOR)
    pose = Pose2D(1.0, 1.0, math.pi / 2)
    iface.push(Event(EventKind.RECORD, 0.0))
    dt = 0.1
    for k in range(150):  # 15 s for a quarter turn round the robot
        a = math.pi / 2 + (math.pi / 2) * k / 150
        cube = np.array([1.0 + 0.42 * math.cos(a), 1.0 + 0.42 * math.sin(a)])
        iface.set_target(target_for(pose, cube))
        c = s.step(k * dt, pose, None).command
        pose = Pose2D(pose.x + c.v * math.cos(pose.theta) * dt, pose.y + c.v * math.sin(pose.theta) * dt,
                      pose.theta + c.omega * dt)
    assert math.hypot(pose.x - 1.0, pose.y - 1.0) < 0.01
    assert s.state is TeachingState.RECORD


def test_target_inside_the_stop_distance_is_turned_to() -> None:
    iface = ScriptedInterface()
    s = TeachingSession(iface, MOUNT, TeachingConfig(), prior=PRIOR)
    pose = Pose2D(1.0, 1.0, 0.0)
    iface.push(Event(EventKind.GUIDE, 0.0))
    for k in range(5):
        iface.set_target(target_for(pose, np.array([1.0, 1.3])))  # 0.3 m to the left
        c = s.step(0.1 * k, pose, None).command
    assert c.v == 0.0 and c.omega > 0.0


# ------------------------------------------------------------------ leaving the border


def _recorded_like_square(seed: int) -> np.ndarray:
    """A 1.2 m square as a recording leaves it: a vertex every 3-6 cm, each off the line by up
    to 2 cm, so the polygon has short zigzag edges and small notches."""
    rng = np.random.default_rng(seed)
    pts = []
    for (ax, ay), (bx, by) in zip([(0, 0), (1.2, 0), (1.2, 1.2), (0, 1.2)], [(1.2, 0), (1.2, 1.2), (0, 1.2), (0, 0)]):
        n = int(1.2 / 0.045)
        for f in np.linspace(0.0, 1.0, n, endpoint=False):
            nx, ny = by - ay, ax - bx  # outward for this anticlockwise square, unnormalised
            off = rng.uniform(-0.02, 0.02) / 1.2
            pts.append((ax + f * (bx - ax) + off * nx, ay + f * (by - ay) + off * ny))
    return np.array(pts)


@pytest.mark.parametrize("side", [KeepOffSide.INSIDE, KeepOffSide.OUTSIDE])
def test_the_way_off_a_recorded_border_always_leads_off_it(side: KeepOffSide) -> None:
    """BACK_OFF drives along ``_way_out``: a step that way must take the robot further from the
    kept-off side, wherever it stands near the border. The nearest edge's normal did not in about
    1 in 20 places (near a vertex its orienting probe landed on or beyond the neighbouring
    edge), and the robot, sent back the way it came, oscillated until the back-off timed out (a
    rotated rectangle walked in simulation ended 'could not back off ... within 15 s')."""
    from virtual_borders.core.border import Border
    from virtual_borders.teaching.session import _way_out

    def signed(b: Border, q: np.ndarray) -> float:
        d = float(point_segment_distances(q.reshape(1, 2), b.polygon)[0])
        kept = point_in_polygon(q, b.polygon) == (b.side is KeepOffSide.INSIDE)
        return -d if kept else d

    bad = 0
    for seed in range(4):
        poly = _recorded_like_square(seed)
        seed_point = np.array([0.6, 0.6]) if side is KeepOffSide.INSIDE else np.array([2.0, 2.0])
        border = Border(poly, seed_point)
        assert border.side is side
        for x, y in itertools.product(np.linspace(-0.25, 1.45, 69), repeat=2):
            q = np.array([x, y])
            here = signed(border, q)
            if not 0.015 < abs(here) < 0.25:
                continue
            clearance, a = _way_out(border, x, y)
            bad += abs(clearance - here) > 1e-9  # the same clearance the back-off stops by
            there = signed(border, q + 0.01 * np.array([math.cos(a), math.sin(a)]))
            if here < 0 or side is KeepOffSide.INSIDE:
                # On the kept-off side: towards the line. On a free outside: further from it.
                bad += there <= here
            else:
                # A free inside has ridges (a corner's bisector) where no step gains everywhere:
                # there, at least never towards the nearest point of the border.
                a0 = border.polygon
                ab = np.roll(a0, -1, axis=0) - a0
                f = np.clip(np.einsum("ij,ij->i", q - a0, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
                foot = a0 + f[:, None] * ab
                near = foot[int(np.argmin(np.hypot(*(foot - q).T)))]
                moved = q + 0.01 * np.array([math.cos(a), math.sin(a)])
                bad += float(np.hypot(*(moved - near))) <= float(np.hypot(*(q - near)))
    assert bad == 0


def test_robot_backs_off_the_new_border_before_done() -> None:
    inside = np.array([2.0, 2.0])
    states: list[TeachingState] = []
    run = simulate_teaching(BORDER, inside, prior=PRIOR, hooks=lambda t, s: states.append(s.state))
    s = run.session
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.DONE, s.outcome
    assert s.outcome.reason == "border taught"
    assert TeachingState.BACK_OFF in states
    last = run.poses[-1]
    cfg = s.config
    clear = float(point_segment_distances(np.array([[last.x, last.y]]), s.border.polygon)[0])  # type: ignore[union-attr]
    assert not point_in_polygon((last.x, last.y), s.border.polygon)  # type: ignore[union-attr]
    assert clear >= cfg.controller.robot_radius_m + cfg.back_off_margin_m - 0.01


def test_back_off_blocked_by_an_obstacle_says_why() -> None:
    """A wall just below the square's bottom edge, where the robot stands: the way off the kept-off
    square is blocked, so the border is taught and the outcome says the robot could not leave."""
    data = np.zeros((200, 200), dtype=np.int8)
    data[:36, :] = OCCUPIED  # y < 0.9 m
    grid = OccupancyGrid(data, 0.025)
    iface = ScriptedInterface()
    s = TeachingSession(iface, MOUNT, TeachingConfig(done_after_still_s=1.0), prior=grid)
    iface.push(Event(EventKind.RECORD, 0.0))
    t = 0.0
    ring = np.vstack([BORDER, BORDER[:1]])
    for a, b in itertools.pairwise(ring):
        for f in np.linspace(0.0, 1.0, 40, endpoint=False):
            p = a + f * (b - a)
            s.step(t, Pose2D(float(p[0]), float(p[1]), 0.0), None)
            t += 0.1
    for x in np.linspace(1.0, 1.5, 11):  # on past the start to the middle of the bottom edge
        s.step(t, Pose2D(float(x), 1.0, 0.0), None)
        t += 0.1
    iface.push(Event(EventKind.FINISH, t))
    pose = Pose2D(1.5, 1.0, 0.0)
    for k in range(1, 21):  # turn to face the keep-off point inside, within the turn rate
        t += 0.1
        pose = Pose2D(1.5, 1.0, k * math.pi / 40)
        iface.set_target(target_for(pose, np.array([1.5, 2.0])))
        s.step(t, pose, None)
    for _ in range(400):
        t += 0.1
        s.step(t, pose, None)  # the robot stays: the guard allows no way out
        if s.outcome is not None:
            break
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.DONE, s.outcome
    assert "could not back off" in s.outcome.reason and "obstacle" in s.outcome.reason
    # It says how far it got: on the border, not "0.23 m of the 0.23 m needed is clear" (it
    # printed the distance reached plus the distance needed).
    got = re.search(r"\((\d\.\d\d) m clear of the border, of the 0\.23 m needed\)|still (\d\.\d\d) m inside",
                    s.outcome.reason)
    assert got is not None, s.outcome.reason
    assert float(got.group(1) or got.group(2)) < 0.05
    assert s.border is not None and s.border.side is KeepOffSide.INSIDE


# ------------------------------------------------------------------ pose plausibility


def _recording(config: TeachingConfig | None = None) -> tuple[TeachingSession, ScriptedInterface]:
    iface = ScriptedInterface()
    s = TeachingSession(iface, MOUNT, config or TeachingConfig(), prior=PRIOR)
    iface.push(Event(EventKind.RECORD, 0.0))
    return s, iface


def test_localization_jump_pauses_and_fails_without_recording_it() -> None:
    s, _iface = _recording()
    t = 0.0
    for k in range(20):
        t = 0.1 * k
        s.step(t, Pose2D(1.0 + 0.02 * k, 1.0, 0.0), None)
    n = len(s.recorded_path)
    res = None
    for k in range(1, 15):  # 2 m away, for 1.4 s
        res = s.step(t + 0.1 * k, Pose2D(3.4, 1.0, 0.0), None)
        if s.outcome is not None:
            break
        assert res.paused and res.command.is_zero
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.FAILED
    assert s.outcome.reason.startswith("localization jumped (2.0")
    assert len(s.recorded_path) == n
    assert float(np.max(s.recorded_path[:, 0])) < 1.5


def test_localization_glitch_that_comes_back_is_never_recorded() -> None:
    s, _iface = _recording()
    t = 0.0
    for k in range(20):
        t = 0.1 * k
        s.step(t, Pose2D(1.0 + 0.02 * k, 1.0, 0.0), None)
    for k in range(1, 4):  # a 0.3 s glitch of 2 m
        assert s.step(t + 0.1 * k, Pose2D(3.4, 1.0, 0.0), None).paused
    res = s.step(t + 0.4, Pose2D(1.38, 1.0, 0.0), None)
    assert not res.paused and s.state is TeachingState.RECORD and s.outcome is None
    assert float(np.max(s.recorded_path[:, 0])) < 1.5


def test_plausible_motion_is_not_a_jump() -> None:
    s, _iface = _recording()
    for k in range(50):  # 0.7 m/s and 2.5 rad/s, a fast TurtleBot
        res = s.step(0.1 * k, Pose2D(1.0 + 0.07 * k, 1.0, 0.25 * k), None)
        assert not res.paused
    assert s.outcome is None


def test_active_states_live_in_events() -> None:
    assert {TeachingState.START, TeachingState.RECORD, TeachingState.KEEP_OFF, TeachingState.BACK_OFF} == ACTIVE_STATES


def test_new_config_values_are_validated() -> None:
    with pytest.raises(ConfigError, match="side_margin_m"):
        TeachingConfig(side_margin_m=-0.1)
    with pytest.raises(ConfigError, match="jump_grace_s"):
        TeachingConfig(jump_grace_s=0.0)
    with pytest.raises(ConfigError, match="min_stop_distance_m"):
        ControllerConfig(stop_distance_m=0.4, min_stop_distance_m=0.5)
    with pytest.raises(ConfigError, match="robot_radius_m"):
        ControllerConfig(robot_radius_m=0.0)


def _drive_at_the_wall(s: TeachingSession, iface: ScriptedInterface) -> float:
    """Lead the robot at x = 3 m (the wall of ``_wall_grid``) and return how close it came."""
    target = np.array([4.5, 2.5])
    pose = Pose2D(1.0, 2.5, 0.0)
    iface.push(Event(EventKind.GUIDE, 0.0))
    dt = 0.05
    closest = math.inf
    for k in range(600):
        iface.set_target(target_for(pose, target))
        c = s.step(k * dt, pose, None).command
        pose = Pose2D(pose.x + c.v * math.cos(pose.theta) * dt, pose.y + c.v * math.sin(pose.theta) * dt,
                      pose.theta + c.omega * dt)
        closest = min(closest, 3.0 - pose.x)
    return closest


def test_taught_borders_are_not_obstacles_to_the_guard() -> None:
    # A second border is often taught along the edge of a first: the posterior (the prior the
    # next border merges into) has the first one's cells occupied, but the guard must keep the
    # robot off the physical map only, or it stalls beside the first border for good.
    posterior = _wall_grid()  # here the "wall" stands for the kept-off cells of an earlier border
    free = OccupancyGrid(np.zeros_like(posterior.data), posterior.resolution, posterior.origin)
    iface = ScriptedInterface()
    s = TeachingSession(iface, MOUNT, TeachingConfig(), prior=posterior, obstacles=free)
    assert _drive_at_the_wall(s, iface) < 0.1  # it follows the cube up to the border's edge
    iface2 = ScriptedInterface()
    guarded = TeachingSession(iface2, MOUNT, TeachingConfig(), prior=posterior)
    assert _drive_at_the_wall(guarded, iface2) >= 0.2  # without the physical map it stops short
    # A reset to the next posterior keeps the physical map.
    s.reset(posterior)
    assert _drive_at_the_wall(s, iface) < 0.1


def test_a_turn_made_barely_a_third_standing_with_the_cube_on_a_loose_arc_is_not_a_led_corner() -> None:
    """The robot stood on the trail short of an acute walked corner and turned after the person
    walking round it and back past it, a little over a third of the turn standing (the rest
    creeping on), the cube's distance from it going from 0.42 to 0.6 m. Before, that read as led
    and the fused path cut from the robot's spot to the far edge: a walked triangle lost its
    49-degree corner (region IoU 0.77). The same turn with the cube at a steady 0.5 m, or made
    standing throughout, is led."""
    pivot = (1.85, 0.0)  # on the trail
    cfg = FusionConfig()
    trail, tt, track = _led_round(pivot, 88.0, creep_m_s=0.05, standing_s=1.5)
    swings = find_swings(trail, tt, track, cfg)
    assert len(swings) == 1  # a tight arc: led
    assert float(np.hypot(*(swings[0].pivot - np.array(pivot)))) < cfg.on_trail_m
    ang = np.linspace(0.05, math.radians(88.0), 20)
    rad = np.linspace(0.42, 0.6, 20)
    loose = trail.copy()
    loose[51:71] = np.column_stack([pivot[0] + rad * np.cos(ang), pivot[1] + rad * np.sin(ang)])
    assert not find_swings(loose, tt, track, cfg)
    # Without the rule (the loose-arc limit as high as the general one) it was led.
    assert len(find_swings(loose, tt, track, FusionConfig(far_max_arc_ratio=cfg.max_arc_ratio))) == 1
    # Standing through the whole turn, the loose arc still reads as led.
    assert len(find_swings(loose, tt, _led_round(pivot, 88.0)[2], cfg)) == 1


def test_a_turn_after_a_cube_that_was_never_held_still_is_not_a_led_corner() -> None:
    """A person leading the robot holds the cube past the corner until the robot stands there,
    then swings it round. One walking the line walks on at pace: a follower standing at a walked
    star's inner corner turned after the person going out round the tip (0.42-0.5 of it
    standing, on the trail, the cube at 0.42-0.65 m), that read as led and the tip was cut off
    (region IoU 0.64-0.70). The same corner with the cube carried at 0.24 m/s right into the
    swing is not led; held still before it (``_led_round``), it is."""
    pivot = (1.85, 0.0)
    trail, tt, track = _led_round(pivot, 88.0)
    cfg = FusionConfig()
    assert len(find_swings(trail, tt, track, cfg)) == 1
    walked = tt.copy()
    n1 = 51
    walked[:n1] = tt[n1] - (n1 - np.arange(n1)) * 0.2  # 0.047 m every 0.2 s up to the swing
    assert not find_swings(trail, walked, track, cfg)
    assert len(find_swings(trail, walked, track, FusionConfig(max_held_travel_m=1.0, max_held_pace_fraction=10.0))) == 1
    with pytest.raises(ConfigError, match="held_window_s"):
        FusionConfig(held_window_s=0.0)


def test_a_turn_after_a_slow_walker_who_walked_on_into_it_is_not_a_led_corner() -> None:
    """A walker at 0.1 m/s covers only 0.15 m in the 1.5 s before the robot turns after them,
    below ``max_held_travel_m``: the walked star at that pace lost its tips again (0.57-0.66).
    Measured against the recording's own pace the cube was not held: the turn is not led. The
    same slow recording with the cube held still before the swing is led."""
    pivot = (1.85, 0.0)
    trail, tt, track = _led_round(pivot, 88.0)
    cfg = FusionConfig()
    n1 = 51
    slow = tt.copy()
    slow[:n1] = tt[n1] - 0.2 - (n1 - 1 - np.arange(n1)) * 0.45  # 0.047 m every 0.45 s into the swing
    without = find_swings(trail, slow, track, FusionConfig(max_held_pace_fraction=10.0))
    assert len(without) == 1  # led by every other rule, the fixed travel bound included
    assert _travel_before(trail, slow, without[0].first, cfg.held_window_s) < cfg.max_held_travel_m
    assert not find_swings(trail, slow, track, cfg)
    held = slow.copy()
    held[:n1] -= 2.0  # the walker stopped past the corner 2 s before the swing
    assert len(find_swings(trail, held, track, cfg)) == 1
