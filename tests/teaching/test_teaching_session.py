"""Whole teaching sessions with a scripted teacher and a unicycle robot."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from teaching_helpers import MOUNT, simulate_teaching, square, target_for

from virtual_borders.core.border import KeepOffSide
from virtual_borders.core.geometry import Pose2D, point_in_polygon
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.core.metrics import border_deviation
from virtual_borders.errors import TeachingError
from virtual_borders.interfaces.base import HumanRobotInterface
from virtual_borders.interfaces.scripted import ScriptedInterface
from virtual_borders.teaching.config import BorderSource, KeepOffMethod, TeachingConfig
from virtual_borders.teaching.events import Event, EventKind, OutcomeKind, TeachingState
from virtual_borders.teaching.session import TeachingSession

BORDER = square(2.0, 1.0, 1.0)
PRIOR = OccupancyGrid.filled(200, 200, 0.025)  # 5 m x 5 m, all free


def test_scripted_teaching_ends_done_with_border_and_posterior() -> None:
    inside = np.array([2.0, 2.0])
    run = simulate_teaching(BORDER, inside, prior=PRIOR)
    s = run.session
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.DONE, s.outcome
    assert s.state is TeachingState.IDLE
    assert s.border is not None and s.border.side is KeepOffSide.INSIDE
    assert s.outcome.border is s.border
    # The follower cuts the corners of the walked square but stays near it.
    dev = border_deviation(s.border.polygon, BORDER)
    assert dev.mean_m < 0.2 and dev.max_m < 0.55
    assert np.linalg.norm(s.border.seed - inside) < 0.05  # exact keep-off point (ideal target)
    assert s.posterior is not None
    assert s.posterior.values_at([[2.0, 2.0]])[0] == 100
    assert s.posterior.values_at([[4.5, 4.5]])[0] == 0
    assert np.array_equal(PRIOR.data, np.zeros((200, 200)))  # the prior is untouched
    assert s.record_started_t is not None and s.finished_t is not None
    # DONE comes done_after_still_s after the robot came to rest, not before.
    assert s.outcome.t - s.finished_t >= 10.0
    # The recorder thins the path: not one pose per step.
    assert 50 < len(s.recorded_path) < len(run.poses) / 2


def test_working_area_outside() -> None:
    outside = np.array([4.0, 2.0])
    run = simulate_teaching(BORDER, outside, prior=PRIOR)
    s = run.session
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.DONE
    assert s.border is not None and s.border.side is KeepOffSide.OUTSIDE
    assert s.posterior is not None
    assert s.posterior.values_at([[2.0, 2.0], [4.5, 4.5]]).tolist() == [0, 100]


def test_done_waits_for_still_time_from_poses() -> None:
    cfg = TeachingConfig(done_after_still_s=3.0)
    keep = np.array([2.0, 2.0])
    run = simulate_teaching(BORDER, keep, config=cfg)
    s = run.session
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.DONE
    assert s.finished_t is not None
    # The side is decided after the still time; backing off the border follows.
    assert 3.0 <= s.outcome.t - s.finished_t < 10.0 + cfg.back_off_timeout_s


def test_done_not_reached_while_pose_keeps_moving() -> None:
    """A robot pushed around (pose changes, zero command) is not still."""
    iface = ScriptedInterface()
    s = _recorded_session(iface)
    t = 20.0
    iface.push(Event(EventKind.FINISH, t))
    iface.set_target(None)
    for k in range(400):  # 40 s, the robot creeps 1 cm per step
        t += 0.1
        s.step(t, Pose2D(1.0 + 0.1 * k, 1.0, 0.0), None)
    assert s.state is TeachingState.KEEP_OFF and s.outcome is None


def _recorded_session(iface: ScriptedInterface, config: TeachingConfig | None = None) -> TeachingSession:
    s = TeachingSession(iface, MOUNT, config, prior=PRIOR)
    iface.push(Event(EventKind.RECORD, 0.0))
    ring = np.vstack([BORDER, BORDER[:1]])
    t = 0.0
    for a, b in itertools.pairwise(ring):
        for f in np.linspace(0.0, 1.0, 40, endpoint=False):
            p = a + f * (b - a)
            s.step(t, Pose2D(float(p[0]), float(p[1]), 0.0), None)
            t += 0.1
    assert s.state is TeachingState.RECORD
    return s


def test_keep_off_without_sighting_fails_and_leaves_map() -> None:
    iface = ScriptedInterface()
    s = _recorded_session(iface)
    iface.push(Event(EventKind.FINISH, 20.0))
    pose = Pose2D(1.0, 1.0, 0.0)
    for k in range(130):
        s.step(20.0 + 0.1 * k, pose, None)
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.FAILED
    assert "keep-off" in s.outcome.reason
    assert s.border is None and s.posterior is None


def test_a_cube_lost_from_view_while_showing_the_side_is_no_keep_off_point() -> None:
    """Red is first seen outside the square (held past its start), then carried out of view to
    the side to keep off. The robot, with nothing to follow, stands still. Before, after the
    still time the stale sighting outside became the keep-off point: DONE, with the whole room
    but the square kept off. Now the teaching waits for the cube, and fails once it has been
    out of view as long as the still time, map unchanged."""
    iface = ScriptedInterface()
    s = _recorded_session(iface, TeachingConfig(max_turn_rate_rad_s=100.0, back_off=False))
    pose = Pose2D(1.0, 1.0, math.pi)
    iface.push(Event(EventKind.FINISH, 16.0))
    iface.set_target(target_for(pose, np.array([0.4, 1.0])))  # outside the square, on the way
    t = 16.0
    for _ in range(5):
        s.step(t, pose, None)
        t += 0.1
    iface.set_target(None)
    while t < 40.0 and s.outcome is None:
        s.step(t, pose, None)
        t += 0.1
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.FAILED, s.outcome
    assert "out of the robot's view" in s.outcome.reason and "where the robot sees it" in s.outcome.reason
    assert s.outcome.t - 16.4 >= 10.0
    assert s.border is None and s.posterior is None


def test_a_cube_briefly_hidden_when_the_still_time_ends_is_waited_for() -> None:
    """The cube put down inside the square, hidden for a moment just as the still time ends
    (a leg): the decision waits for the next sighting, and the side comes from it."""
    iface = ScriptedInterface()
    s = _recorded_session(iface, TeachingConfig(done_after_still_s=3.0, max_turn_rate_rad_s=100.0, back_off=False))
    pose = Pose2D(1.0, 1.0, math.pi / 4)
    inside = np.array([1.6, 1.6])
    iface.push(Event(EventKind.FINISH, 16.0))
    iface.set_target(target_for(pose, inside))
    t = 16.0
    while t < 18.5:
        s.step(t, pose, None)
        t += 0.1
    iface.set_target(None)
    while t < 21.0:
        s.step(t, pose, None)
        t += 0.1
    assert s.outcome is None and s.state is TeachingState.KEEP_OFF
    iface.set_target(target_for(pose, inside))
    s.step(t, pose, None)
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.DONE, s.outcome
    assert s.border is not None and s.border.side is KeepOffSide.INSIDE
    assert np.linalg.norm(s.border.seed - inside) < 0.05


def test_too_short_recording_fails_at_finish() -> None:
    iface = ScriptedInterface()
    s = TeachingSession(iface, MOUNT, prior=PRIOR)
    iface.push(Event(EventKind.RECORD, 0.0))
    s.step(0.0, Pose2D(1.0, 1.0), None)
    s.step(0.1, Pose2D(1.5, 1.0), None)
    iface.push(Event(EventKind.FINISH, 0.2))
    s.step(0.2, Pose2D(2.0, 1.0), None)
    assert s.state is TeachingState.IDLE
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.FAILED
    assert "distinct" in s.outcome.reason or "area" in s.outcome.reason


@pytest.mark.parametrize("state", [TeachingState.START, TeachingState.RECORD, TeachingState.KEEP_OFF])
def test_injected_cancel_from_each_state(state: TeachingState) -> None:
    iface = ScriptedInterface()
    if state is TeachingState.START:
        s = TeachingSession(iface, MOUNT, prior=PRIOR)
        iface.push(Event(EventKind.GUIDE, 0.0))
        s.step(0.0, Pose2D(), None)
    else:
        s = _recorded_session(iface)
        if state is TeachingState.KEEP_OFF:
            iface.push(Event(EventKind.FINISH, 16.0))
            s.step(16.0, Pose2D(1.0, 1.0), None)
    assert s.state is state
    s.inject(Event(EventKind.CANCEL, 30.0, "ros service"))
    res = s.step(30.0, Pose2D(1.0, 1.0), None)
    assert res.state is TeachingState.IDLE and res.command.is_zero
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.CANCELLED
    assert s.border is None and s.posterior is None and len(s.recorded_path) == 0


def test_green_cancels_and_keeps_following() -> None:
    iface = ScriptedInterface()
    s = _recorded_session(iface)
    pose = Pose2D(1.0, 1.0, 0.0)
    iface.set_target(target_for(pose, np.array([3.0, 1.0])))
    iface.push(Event(EventKind.GUIDE, 16.0))
    res = s.step(16.0, pose, None)
    assert res.state is TeachingState.START
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.CANCELLED
    res = s.step(16.1, pose, None)
    assert res.command.v > 0  # still following the green marker
    # Blue starts a fresh recording: the cancelled outcome is cleared.
    iface.push(Event(EventKind.RECORD, 16.2))
    s.step(16.2, pose, None)
    assert s.outcome is None and len(s.recorded_path) == 1


def test_no_pose_gives_zero_command_and_no_recording() -> None:
    iface = ScriptedInterface()
    s = TeachingSession(iface, MOUNT)
    pose = Pose2D()
    iface.set_target(target_for(pose, np.array([2.0, 0.0])))
    iface.push(Event(EventKind.RECORD, 0.0))
    s.step(0.0, pose, None)
    for k in range(1, 5):
        res = s.step(0.1 * k, pose, None)
    assert res.command.v > 0
    res = s.step(0.5, None, None)
    assert res.command.is_zero
    assert len(s.recorded_path) == 1


def test_follows_lost_target_briefly_then_stops() -> None:
    iface = ScriptedInterface()
    s = TeachingSession(iface, MOUNT)
    pose = Pose2D()
    iface.set_target(target_for(pose, np.array([2.0, 0.0])))
    iface.push(Event(EventKind.GUIDE, 0.0))
    t = 0.0
    for _ in range(20):
        res = s.step(t, pose, None)
        t += 0.1
    v_seen = res.command.v
    iface.set_target(None)
    res = s.step(t, pose, None)
    assert res.command.v >= v_seen - 1e-9  # within the timeout: still heading for it
    for _ in range(20):
        t += 0.1
        res = s.step(t, pose, None)
    assert res.command.is_zero


def test_time_going_backwards_is_an_error() -> None:
    s = TeachingSession(ScriptedInterface(), MOUNT)
    s.step(1.0, Pose2D(), None)
    with pytest.raises(TeachingError, match=r"expected t >= 1\.0"):
        s.step(0.5, Pose2D(), None)


def test_border_variants_from_one_recording() -> None:
    keep = np.array([2.0, 2.0])
    run = simulate_teaching(BORDER, keep, prior=PRIOR)
    variants = run.session.border_variants()
    assert set(variants) == {(b, m) for b in BorderSource for m in KeepOffMethod}
    for (source, method), border in variants.items():
        assert not isinstance(border, str), (source, method, border)
        assert border.meta["border_source"] == source.value
        assert border.meta["keep_off_method"] == method.value
        assert border.side is KeepOffSide.INSIDE
    # The marker trail is the path the teacher walked: closer to the true square.
    trail = variants[(BorderSource.MARKER_TRAIL, KeepOffMethod.EXACT)]
    robot = variants[(BorderSource.ROBOT_PATH, KeepOffMethod.EXACT)]
    assert not isinstance(trail, str) and not isinstance(robot, str)
    assert border_deviation(trail.polygon, BORDER).mean_m < border_deviation(robot.polygon, BORDER).mean_m


def test_marker_trail_source() -> None:
    cfg = TeachingConfig(border_source=BorderSource.MARKER_TRAIL, keep_off_method=KeepOffMethod.PAPER)
    run = simulate_teaching(BORDER, np.array([2.0, 2.0]), config=cfg, prior=PRIOR)
    s = run.session
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.DONE
    assert s.border is not None and s.border.meta["border_source"] == "marker_trail"
    assert border_deviation(s.border.polygon, BORDER).max_m < 0.05
    assert point_in_polygon(s.border.seed, BORDER)


def test_iterative_teaching_accumulates_borders() -> None:
    first = simulate_teaching(BORDER, np.array([2.0, 2.0]), prior=PRIOR).session
    assert first.posterior is not None
    second_border = square(1.2, 3.5, 0.3)
    second = simulate_teaching(second_border, np.array([4.1, 0.9]), prior=first.posterior, lead=0.7)
    assert second.session.posterior is not None, second.session.outcome
    v = second.session.posterior.values_at([[2.0, 2.0], [4.1, 0.9], [0.3, 4.5]])
    assert v.tolist() == [100, 100, 0]

    # reset(prior) starts the same session afresh from that map.
    first.reset(second.session.posterior)
    assert first.state is TeachingState.IDLE and first.outcome is None
    assert first.prior is second.session.posterior


def test_a_third_interface_needs_no_change_elsewhere() -> None:
    """A keyboard-like adapter written here: keys are events, the target is always 1 m ahead."""
    from virtual_borders.interfaces.base import InterfaceOutput, Target

    class KeyboardInterface:
        def __init__(self) -> None:
            self.keys = {"g": EventKind.GUIDE, "r": EventKind.RECORD, "f": EventKind.FINISH, "x": EventKind.CANCEL}

        def observe(self, t: float, observation: object) -> InterfaceOutput:
            key = observation if isinstance(observation, str) else ""
            events = tuple(Event(self.keys[k], t, f"key {k}") for k in key if k in self.keys)
            return InterfaceOutput(events, Target(np.array([1.0, 0.0]), 1.1))

        def reset(self) -> None:
            pass

    kb = KeyboardInterface()
    assert isinstance(kb, HumanRobotInterface)
    # Poses fed by hand turn 45° in one step and never follow the commands (no plausibility
    # check, no backing off); the fake target 1 m ahead is no trail (the robot path is the border).
    cfg = TeachingConfig(
        done_after_still_s=1.0, max_turn_rate_rad_s=100.0, back_off=False, border_source=BorderSource.ROBOT_PATH
    )
    s = TeachingSession(kb, MOUNT, cfg, prior=PRIOR)
    pose = Pose2D(1.0, 1.0, 0.0)
    s.step(0.0, pose, "r")
    t = 0.0
    # Drive a 1 m square by hand (the poses), keys only for the events.
    for k in range(1, 41):
        t = 0.1 * k
        side, f = divmod((k - 1) / 10.0, 1.0)
        corners = [(1, 1), (2, 1), (2, 2), (1, 2), (1, 1)]
        a, b = np.array(corners[int(side)]), np.array(corners[int(side) + 1])
        p = a + f * (b - a)
        s.step(t, Pose2D(float(p[0]), float(p[1]), math.pi / 4), None)
    # Turned towards (1.5, 1.5): the target 1 m ahead of (1.1, 1.1) at 45° is inside the square.
    pose = Pose2D(1.1, 1.1, math.pi / 4)
    s.step(t + 0.1, pose, "f")
    for k in range(30):
        s.step(t + 0.2 + 0.1 * k, pose, None)
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.DONE, s.outcome
    assert s.border is not None and s.border.side is KeepOffSide.INSIDE


def test_next_teaching_in_the_same_session_starts_from_the_posterior() -> None:
    iface = ScriptedInterface()
    s = _recorded_session(iface, TeachingConfig(done_after_still_s=1.0, max_turn_rate_rad_s=100.0, back_off=False))
    pose = Pose2D(1.0, 1.0, math.pi / 4)  # facing the keep-off point, so it need not turn
    iface.push(Event(EventKind.FINISH, 16.0))
    iface.set_target(target_for(pose, np.array([2.0, 2.0])))
    for k in range(30):
        s.step(16.0 + 0.1 * k, pose, None)
    assert s.outcome is not None and s.outcome.kind is OutcomeKind.DONE
    first = s.posterior
    assert first is not None and s.prior is PRIOR  # the prior stays the prior until the next teaching
    iface.set_target(None)
    iface.push(Event(EventKind.GUIDE, 20.0))
    s.step(20.0, pose, None)
    assert s.prior is first and s.outcome is None and s.posterior is None


def test_step_result_lists_events_but_not_ticks() -> None:
    iface = ScriptedInterface()
    s = TeachingSession(iface, MOUNT)
    iface.push(Event(EventKind.GUIDE, 0.0, "a"))
    iface.push(Event(EventKind.GUIDE, 0.0, "b"))
    res = s.step(0.0, Pose2D(), None)
    assert [(e.kind, e.detail) for e in res.events] == [(EventKind.GUIDE, "a"), (EventKind.GUIDE, "b")]
    assert s.step(0.1, Pose2D(), None).events == ()
    assert [entry.event.detail for entry in s.log] == ["a", "b"]
