"""The transition table, checked exhaustively against an independent copy of the paper's rules,
and driven through a real session for every (state, event) pair."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from teaching_helpers import MOUNT, square, target_for

from virtual_borders.core.geometry import Pose2D
from virtual_borders.errors import TeachingError
from virtual_borders.interfaces.scripted import ScriptedInterface
from virtual_borders.teaching.events import Event, EventKind, OutcomeKind, TeachingState
from virtual_borders.teaching.machine import (
    TRANSITIONS,
    Action,
    TeachingMachine,
    transition,
)
from virtual_borders.teaching.session import TeachingSession

S, E = TeachingState, EventKind

# The rules written out again by hand: state after (state, event), and whether it is refused.
EXPECTED: dict[tuple[TeachingState, EventKind], tuple[TeachingState, bool]] = {
    (S.IDLE, E.GUIDE): (S.START, True),
    (S.IDLE, E.RECORD): (S.RECORD, True),
    (S.IDLE, E.FINISH): (S.IDLE, False),
    (S.IDLE, E.CANCEL): (S.IDLE, False),
    (S.IDLE, E.TARGET): (S.IDLE, True),
    (S.IDLE, E.TICK): (S.IDLE, True),
    (S.START, E.GUIDE): (S.START, True),
    (S.START, E.RECORD): (S.RECORD, True),
    (S.START, E.FINISH): (S.START, False),
    (S.START, E.CANCEL): (S.IDLE, True),
    (S.START, E.TARGET): (S.START, True),
    (S.START, E.TICK): (S.START, True),
    (S.RECORD, E.GUIDE): (S.START, True),
    (S.RECORD, E.RECORD): (S.RECORD, True),
    (S.RECORD, E.FINISH): (S.KEEP_OFF, True),
    (S.RECORD, E.CANCEL): (S.IDLE, True),
    (S.RECORD, E.TARGET): (S.RECORD, True),
    (S.RECORD, E.TICK): (S.RECORD, True),
    (S.KEEP_OFF, E.GUIDE): (S.START, True),
    (S.KEEP_OFF, E.RECORD): (S.KEEP_OFF, False),
    (S.KEEP_OFF, E.FINISH): (S.KEEP_OFF, True),
    (S.KEEP_OFF, E.CANCEL): (S.IDLE, True),
    (S.KEEP_OFF, E.TARGET): (S.KEEP_OFF, True),
    (S.KEEP_OFF, E.TICK): (S.KEEP_OFF, True),
    (S.BACK_OFF, E.GUIDE): (S.START, True),
    (S.BACK_OFF, E.RECORD): (S.BACK_OFF, False),
    (S.BACK_OFF, E.FINISH): (S.BACK_OFF, True),
    (S.BACK_OFF, E.CANCEL): (S.IDLE, True),
    (S.BACK_OFF, E.TARGET): (S.BACK_OFF, True),
    (S.BACK_OFF, E.TICK): (S.BACK_OFF, True),
}

CANCELS = {
    (S.START, E.CANCEL),
    (S.RECORD, E.GUIDE),
    (S.RECORD, E.CANCEL),
    (S.KEEP_OFF, E.GUIDE),
    (S.KEEP_OFF, E.CANCEL),
    (S.BACK_OFF, E.GUIDE),
    (S.BACK_OFF, E.CANCEL),
}


def test_table_is_total() -> None:
    assert set(TRANSITIONS) == set(itertools.product(S, E))
    assert len(EXPECTED) == len(S) * len(E)


@pytest.mark.parametrize(("state", "kind"), list(itertools.product(S, E)))
def test_table_entry(state: TeachingState, kind: EventKind) -> None:
    tr = transition(state, kind)
    target, accepted = EXPECTED[(state, kind)]
    assert tr.target is target
    assert tr.accepted is accepted
    assert (tr.action in (Action.CANCEL, Action.CANCEL_AND_FOLLOW)) is ((state, kind) in CANCELS)
    if not accepted:
        assert tr.note  # a refused event says why


def test_machine_end_rules() -> None:
    m = TeachingMachine()
    with pytest.raises(TeachingError, match="active teaching"):
        m.end(OutcomeKind.DONE)
    m.handle(Event(E.GUIDE, 0.0))
    with pytest.raises(TeachingError, match="CANCELLED"):
        m.end(OutcomeKind.CANCELLED)
    m.end(OutcomeKind.FAILED)
    assert m.state is S.IDLE


def _session_in(state: TeachingState) -> tuple[TeachingSession, ScriptedInterface, float, Pose2D]:
    """A session driven into ``state`` by real steps (KEEP_OFF after recording a 2 m square)."""
    iface = ScriptedInterface()
    sess = TeachingSession(iface, MOUNT)
    pose = Pose2D(1.0, 1.0, 0.0)
    t = 0.0
    if state is S.IDLE:
        sess.step(t, pose, None)
        return sess, iface, t, pose
    iface.push(Event(E.GUIDE, t))
    sess.step(t, pose, None)
    if state is S.START:
        return sess, iface, t, pose
    t += 0.1
    iface.push(Event(E.RECORD, t))
    sess.step(t, pose, None)
    ring = square(2.0)
    for s in np.linspace(0.0, 8.0, 161):
        t += 0.1
        x, y = _along(ring, s)
        pose = Pose2D(x, y, 0.0)
        sess.step(t, pose, None)
    if state is S.RECORD:
        return sess, iface, t, pose
    t += 0.1
    iface.push(Event(E.FINISH, t))
    sess.step(t, pose, None)
    assert sess.state is S.KEEP_OFF, sess.outcome
    if state is S.KEEP_OFF:
        return sess, iface, t, pose
    # BACK_OFF: show the keep-off point inside the square and stand still until the side is decided.
    for k in range(1, 5):  # turn towards it as fast as a TurtleBot can
        t += 0.1
        pose = Pose2D(1.0, 1.0, k * np.pi / 16)
        iface.set_target(target_for(pose, np.array([2.0, 2.0])))
        sess.step(t, pose, None)
    while sess.state is S.KEEP_OFF:
        t += 0.1
        sess.step(t, pose, None)
    assert sess.state is S.BACK_OFF, sess.outcome
    return sess, iface, t, pose


def _along(ring: np.ndarray, s: float) -> tuple[float, float]:
    closed = np.vstack([ring, ring[:1]])
    i = min(int(s // 2.0), 3)
    f = (s - 2.0 * i) / 2.0
    p = closed[i] + f * (closed[i + 1] - closed[i])
    return float(p[0]), float(p[1])


@pytest.mark.parametrize(("state", "kind"), list(itertools.product(S, E)))
def test_session_follows_table(state: TeachingState, kind: EventKind) -> None:
    sess, iface, t, pose = _session_in(state)
    assert sess.state is state
    iface.push(Event(kind, t + 0.1, "from test"))
    res = sess.step(t + 0.1, pose, None)
    expected_state, accepted = EXPECTED[(state, kind)]
    assert res.state is expected_state
    assert sess.state is expected_state
    reported = [e for e in res.events if e.kind is kind and e.detail not in ("seen", "lost")]
    assert len(reported) == 1
    assert reported[0].ignored is (not accepted)
    assert sess.log[-1].event.kind is kind and sess.log[-1].accepted is accepted
    if (state, kind) in CANCELS:
        assert sess.outcome is not None and sess.outcome.kind is OutcomeKind.CANCELLED
        assert sess.border is None and sess.posterior is None
        assert len(sess.recorded_path) == 0  # the recording is discarded


def test_ignored_event_detail_names_state() -> None:
    sess, iface, t, pose = _session_in(S.START)
    iface.push(Event(E.FINISH, t + 0.1))
    res = sess.step(t + 0.1, pose, None)
    (ev,) = [e for e in res.events if e.kind is E.FINISH]
    assert ev.detail.startswith("ignored: FINISH in START")


def test_target_events_report_seen_and_lost() -> None:
    iface = ScriptedInterface()
    sess = TeachingSession(iface, MOUNT)
    pose = Pose2D()
    iface.set_target(target_for(pose, np.array([1.0, 0.0])))
    r0 = sess.step(0.0, pose, None)
    assert [(e.kind, e.detail) for e in r0.events] == [(E.TARGET, "seen")]
    iface.set_target(None)
    assert sess.step(0.3, pose, None).events == ()  # within the lost timeout
    r2 = sess.step(0.6, pose, None)
    assert [(e.kind, e.detail) for e in r2.events] == [(E.TARGET, "lost")]
