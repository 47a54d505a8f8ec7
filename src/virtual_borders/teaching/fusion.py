"""The fused border path: the marker trail, with the corners a person led the robot round taken
from the robot's path.

While recording the session sees two time-stamped curves: where the cube was (the trail) and
where the robot was (its pose track). Which of them is the border depends on how the person
teaches:

* a person who *walks the line* carries the cube along the border; the robot chases it, lags and
  cuts every corner. The trail is the border; the robot's path is a rounded, shrunk copy.
* a person who *leads the robot* drives it onto each corner (the cube held past the corner) and
  then carries the cube round the robot onto the next edge while the robot turns on the spot.
  The robot's path is the border; the trail bulges out in a lobe at every corner.

On the straight parts both agree: the cube is on the line, ahead of the robot. They differ only
at corners, and there the robot's own motion tells the two apart. A robot that was led round a
corner *turned on the spot at a place the cube itself had passed*, while the cube went round
it on an arc (its distance from the robot kept within ``max_arc_ratio``): most of its turn was
made standing (``min_in_place_fraction`` of it below ``still_speed_m_s``) within ``on_trail_m``
of the trail, or up to ``far_on_trail_m`` off it when it stood through ``far_in_place_fraction``
of the turn (a guided corner after an edge shorter than the swing's radius). Either evidence
that is weak on its own (less than ``far_in_place_fraction`` standing, or the pivot off the
trail) needs the cube on a tight arc (``far_max_arc_ratio``).
A robot chasing a person who walks the line turns as it drives and cuts inside the corner, away
from the trail; one that stopped short of a walked corner turns after the person off the trail.

The cube was held there before: a person leading holds it past the corner until the robot
stands on it, then swings it (in the ``held_window_s`` before the turn it moved at most
``max_held_travel_m``, and at most ``max_held_pace_fraction`` of what it covers in that time at
the recording's median speed); a person walking the line walks on at their pace.

So the fused path is the trail, except at each such corner (``find_swings``): from the trail
point nearest the pivot before the turn (within ``search_m`` back along the trail), through the
pivot, to the first trail point after the turn and the cube's arc round the pivot. The held cube
past the corner and the arc round the robot, the lobe, fall into the cut. A person who overshot
a corner and came back to it, bringing the cube back towards the robot before it turned
(``max_retreat_m``), did not lead it there; nor did one after whose turn the cube was not led on
along a next edge (``min_lead_on_m``: the recording ended there). The path's tail, where
the cube was still ahead of the robot when the recording ended, is cut where the path passes
nearest to the robot's final position, if the robot got onto it.

Last, where the robot's path runs along the fused path the two are averaged: the midpoint
within ``blend_full_m``; once ``led_blend_min_corners`` corners were led, the person leads the
robot along the edges too and its path is trusted more (``led_blend_weight`` of the way, within
``led_blend_full_m``).

Limits (docs/teaching.md): a person who swings the cube round a robot that keeps driving is read
as walking, so that corner comes from the trail (a lobe); a robot that stalls and turns on the
spot at a corner of a walked line, after a person who slowed down or stopped just before it,
is read as led there, so that corner is where it stood (within ``on_trail_m`` of the trail, or
``far_on_trail_m``, but at an acute corner well short of it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..core.geometry import FloatArray, point_segment_distances
from .config import FusionConfig


@dataclass(frozen=True)
class Swing:
    """One corner the robot was led round: the trail indices [first, last] observed while it
    turned, where it stood (``pivot``, (2,) m) and how far it turned (rad)."""

    first: int
    last: int
    pivot: FloatArray
    turn_rad: float


def find_swings(trail: FloatArray, trail_t: FloatArray, track: FloatArray, config: FusionConfig) -> list[Swing]:
    """The corners the person led the robot round: where the robot's heading turned by at least
    ``min_turn_rad`` within ``pivot_travel_m`` of travel, at a place the cube itself had passed
    (within ``on_trail_m`` of the trail). ``track`` (M, 4): t, x, y, theta of the robot."""
    n = len(trail)
    if n < 3 or len(track) < 3:
        return []
    t, x, y = track[:, 0], track[:, 1], track[:, 2]
    th = np.unwrap(track[:, 3])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    ahead = np.minimum(len(t) - 1, np.searchsorted(s, s + config.pivot_travel_m, side="right") - 1)
    turn = th[ahead] - th
    turning = np.abs(turn) >= config.min_turn_rad
    swings: list[Swing] = []
    # Held before the turn: it moved less than this in ``held_window_s`` (a fixed bound, and a
    # share of what the cube covers at this recording's own pace, so a slow walker is told too).
    at_pace = _pace(trail, trail_t) * config.held_window_s
    held_max = min(config.max_held_travel_m, config.max_held_pace_fraction * at_pace)
    i, m = 0, len(t)
    while i < m:
        if not turning[i]:
            i += 1
            continue
        j = i
        while j + 1 < m and turning[j + 1] and np.sign(turn[j + 1]) == np.sign(turn[i]):
            j += 1
        lo, hi = i, int(ahead[j])
        # The pivot: where the robot stood halfway through the turn.
        half = 0.5 * (th[lo] + th[hi])
        k = lo + int(np.argmin(np.abs(th[lo : hi + 1] - half)))
        pivot = np.array([x[k], y[k]])
        near = float(point_segment_distances(pivot.reshape(1, 2), trail, closed=False)[0])
        # The turn itself, less ``turn_trim`` of the heading change at either end: the window
        # also holds the drive onto the corner and away from it, when the cube was on the edges.
        cum = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(th[lo : hi + 1])))])
        t_on = t[lo + int(np.searchsorted(cum, config.turn_trim * cum[-1]))]
        t_off = t[lo + min(len(cum) - 1, int(np.searchsorted(cum, (1.0 - config.turn_trim) * cum[-1])))]
        first = min(n - 1, int(np.searchsorted(trail_t, t_on)))
        last = max(first, min(n - 1, int(np.searchsorted(trail_t, t_off, side="right")) - 1))
        # The robot finishes turning a little after the cube finished its arc, or before: go on
        # while the cube still moves round the pivot rather than away from it (leading along
        # the next edge), within the window.
        step = 3  # compare over a few trail points: one 1.25 cm step is mostly noise
        while last + step < n and trail_t[last + step] <= t[hi]:
            d = trail[last + step] - trail[last]
            r = trail[last] - pivot
            r_len = float(np.hypot(*r))
            if r_len == 0.0 or float(np.dot(d, r)) / r_len > abs(float(r[0] * d[1] - r[1] * d[0])) / r_len:
                break
            last += 1
        # The cube went round the robot: it stayed within reach, and its bearing from the pivot
        # turned with the robot (a person walking on along the next edge leaves it behind).
        rel = trail[first : last + 1] - pivot
        bearing = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
        sweep = float(abs(bearing[-1] - bearing[0])) if len(bearing) > 1 else 0.0
        ranges = np.hypot(*rel.T)
        reach = float(np.max(ranges)) if len(rel) else math.inf
        # Carried round the robot, the cube keeps about its distance from it (an arc); a person
        # walking on along the next edge while the robot turns after it (it stopped short of a
        # corner, or the person overshot one and came back) draws away from it instead.
        arc_ratio = (
            float(np.percentile(ranges, 90)) / max(float(np.percentile(ranges, 10)), 1e-9)
            if len(rel) >= 3 else math.inf
        )
        robot_turn = float(abs(th[hi] - th[lo]))
        held = _travel_before(trail, trail_t, first, config.held_window_s)
        retreat = _retreat(trail, first, pivot, config.search_m)
        lead_on = _lead_on(trail, last, pivot, config.search_m)
        # Of the turn, the part made standing (a follower that cuts a corner turns as it drives).
        ds = np.diff(s[lo : hi + 1])
        dth = np.abs(np.diff(th[lo : hi + 1]))
        standing = ds / np.maximum(np.diff(t[lo : hi + 1]), 1e-6) < config.still_speed_m_s
        in_place = float(np.sum(dth[standing])) / max(float(np.sum(dth)), 1e-12)
        mostly_standing = in_place >= config.far_in_place_fraction
        tight_arc = arc_ratio <= config.far_max_arc_ratio
        led = (
            in_place >= config.min_in_place_fraction
            and arc_ratio <= config.max_arc_ratio
            and retreat <= config.max_retreat_m
            and lead_on >= config.min_lead_on_m
            and held <= held_max
        ) and (
            # Each of these is weak evidence alone: a pivot off the trail, a turn made barely a
            # third standing, a loose arc (a follower that stopped short of a walked corner turns
            # after the person walking round it, the cube's distance changing as it goes).
            # Off the trail both others must be strong; on it, one of them.
            (near <= config.on_trail_m and (mostly_standing or tight_arc))
            or (near <= config.far_on_trail_m and mostly_standing and tight_arc)
        )
        round_it = reach <= config.max_reach_m and sweep >= config.min_sweep_fraction * robot_turn
        if led and round_it:
            if swings and first <= swings[-1].last:  # overlapping turns: one corner
                prev = swings.pop()
                first = prev.first
            swings.append(Swing(first, last, pivot, robot_turn))
        i = j + 1
    return swings


def fuse_border_path(
    trail: ArrayLike, trail_t: ArrayLike, track: ArrayLike, config: FusionConfig | None = None
) -> FloatArray:
    """The fused border path (K, 2): the trail with every led corner replaced by its pivot.

    ``trail`` (N, 2), ``trail_t`` (N,): the cube's map positions and times while recording;
    ``track`` (M, 4): t, x, y, theta of the robot at every step while recording.
    """
    cfg = config or FusionConfig()
    p = np.asarray(trail, dtype=np.float64).reshape(-1, 2)
    tt = np.asarray(trail_t, dtype=np.float64).reshape(-1)
    tr = np.asarray(track, dtype=np.float64).reshape(-1, 4)
    swings = find_swings(p, tt, tr, cfg)
    fused = _cut_swings(p, swings, cfg) if swings else p.copy()
    fused = _end_where_the_robot_stopped(fused, tr, cfg)
    # A person seen leading the robot round its corners leads it along the edges too: its path
    # is then trusted more (``led_blend_*``); a walked border keeps the midpoint (weight 0.5).
    if len(swings) >= cfg.led_blend_min_corners:
        blend, full, weight = cfg.led_blend_m, cfg.led_blend_full_m, cfg.led_blend_weight
    else:
        blend, full, weight = cfg.blend_m, cfg.blend_full_m, 0.5
    return _blend_with_track(fused, tr[:, 1:3], blend, full, weight) if blend > 0 else fused


def _blend_with_track(path: FloatArray, track: FloatArray, blend_m: float, full_m: float, weight: float) -> FloatArray:
    """Where the robot's path runs along the fused path, the two are two observations of one
    line: the cube's, with the person's hand wandering, and the robot's, which follows the cube
    with a lag that smooths that wander out; each carries the localization error of its own
    moment. Each point within ``full_m`` of the robot's path moves ``weight`` of the way to its
    nearest point (0.5: the midpoint), and the move tapers to nothing at ``blend_m``, so the
    corners where the two part (a follower cutting a walked corner) stay the trail's."""
    if len(track) < 2 or len(path) == 0:
        return path
    a, b = track[:-1], track[1:]
    ab = b - a
    den = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
    out = path.copy()
    chunk = max(1, 2_000_000 // max(len(a), 1))
    for lo in range(0, len(path), chunk):
        p = path[lo : lo + chunk]
        f = np.clip(np.einsum("nmj,mj->nm", p[:, None, :] - a[None, :, :], ab) / den, 0.0, 1.0)
        q = a[None, :, :] + f[:, :, None] * ab[None, :, :]
        d = np.hypot(q[:, :, 0] - p[:, None, 0], q[:, :, 1] - p[:, None, 1])
        k = np.argmin(d, axis=1)
        rows = np.arange(len(p))
        near, dist = q[rows, k], d[rows, k]
        w = weight * np.clip((blend_m - dist) / max(blend_m - full_m, 1e-9), 0.0, 1.0)
        out[lo : lo + chunk] = p + w[:, None] * (near - p)
    return out


def _retreat(trail: FloatArray, first: int, pivot: FloatArray, search_m: float) -> float:
    """How far (m) the cube came back towards ``pivot`` before the turn began (trail index
    ``first``), after it last passed the pivot (within ``search_m`` back along the trail).

    Leading the robot round a corner, a person holds the cube past the corner until the robot
    stands there and then swings it round, so from the pivot the cube only draws away. A person
    who overshot the corner and walks back to it brings the cube back towards the robot, which
    stopped short of the corner and turns after it on the spot there."""
    seg = np.hypot(*np.diff(trail[: first + 1], axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    lo = int(np.searchsorted(s, s[-1] - search_m))
    dist = np.hypot(*(trail[lo : first + 1] - pivot).T)
    passed = int(np.argmin(dist))
    return float(np.max(dist[passed:]) - dist[-1])


def _pace(trail: FloatArray, trail_t: FloatArray) -> float:
    """The cube's typical speed (m/s) while recording: the median over the trail's steps that
    follow each other within half a second (a hidden cube's gaps left out)."""
    dt = np.diff(trail_t)
    ok = (dt > 0) & (dt < 0.5)
    if not ok.any():
        return math.inf
    return float(np.median(np.hypot(*np.diff(trail, axis=0).T)[ok] / dt[ok]))


def _travel_before(trail: FloatArray, trail_t: FloatArray, first: int, window_s: float) -> float:
    """How far (m) the cube travelled in the ``window_s`` before trail index ``first``."""
    lo = int(np.searchsorted(trail_t, trail_t[first] - window_s))
    return float(np.sum(np.hypot(*np.diff(trail[lo : first + 1], axis=0).T)))


def _lead_on(trail: FloatArray, last: int, pivot: FloatArray, search_m: float) -> float:
    """How much farther (m) from ``pivot`` the cube went after the turn (trail index ``last``),
    within ``search_m`` along the trail.

    Round a led corner the person leads the robot on along the next edge: the cube draws away
    from the pivot. A robot that turned after a person who then ended the recording (red shown
    past the start, with the robot still across a thin strip or short of a walked corner) has no
    next edge, and the trail stops there."""
    seg = np.hypot(*np.diff(trail[last:], axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    hi = int(np.searchsorted(s, search_m, side="right"))
    dist = np.hypot(*(trail[last : last + hi] - pivot).T)
    return float(np.max(dist) - dist[0])


def _end_where_the_robot_stopped(path: FloatArray, track: FloatArray, cfg: FusionConfig) -> FloatArray:
    """End the path where the robot stood when the recording ended, if the cube had passed there.

    Either way of teaching ends with the robot on the border's start: led onto it, or following
    a person who walked on past it. The cube is then still ahead of the robot (held past the last
    corner, or carried along the first edge again); that tail is not border. It is cut at the
    trail point nearest the robot's final position within the last ``search_m`` of the path, when
    that point lies within ``end_snap_m`` of it (the robot's own position may be off the line:
    a follower that cut the last corner)."""
    if len(path) < 3 or len(track) == 0:
        return path
    end = track[-1, 1:3]
    seg = np.hypot(*np.diff(path, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    first = max(0, int(np.searchsorted(s, s[-1] - cfg.search_m)) - 1)
    # The nearest point on the tail's segments (a cut corner's pivot-to-trail segment may pass
    # right by the robot with no trail point near it).
    a, b = path[first:-1], path[first + 1 :]
    ab = b - a
    den = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
    f = np.clip(np.einsum("ij,ij->i", end - a, ab) / den, 0.0, 1.0)
    near = a + f[:, None] * ab
    d = np.hypot(*(near - end).T)
    k = int(np.argmin(d))
    if float(d[k]) > cfg.end_snap_m:
        return path
    if first > 0 and k == 0 and f[0] == 0.0:
        # Nearest at the window's own start: the robot is nearer still to the path before it,
        # so it never got onto the tail. A follower lagging round an acute last corner ends
        # more than ``search_m`` of path behind the cube; cutting there would cut that corner.
        return path
    out: FloatArray = np.vstack([path[: first + k + 1], near[k].reshape(1, 2)])
    return out


def _cut_swings(p: FloatArray, swings: list[Swing], cfg: FusionConfig) -> FloatArray:
    """The trail ``p`` with each led corner cut out and replaced by the robot's pivot."""
    seg = np.hypot(*np.diff(p, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    out: list[FloatArray] = []
    cursor = 0
    for sw in swings:
        lo = max(cursor, int(np.searchsorted(s, s[sw.first] - cfg.search_m)))
        before = np.arange(min(lo, sw.first), sw.first + 1)
        a = int(before[np.argmin(np.hypot(*(p[before] - sw.pivot).T))])
        b = min(len(p) - 1, sw.last + 1)
        out.append(p[cursor : a + 1])
        out.append(sw.pivot.reshape(1, 2))
        cursor = b
    out.append(p[cursor:])
    fused: FloatArray = np.vstack(out)
    return fused
