"""The teaching state machine as an explicit table: (state, event) -> (next state, action).

The table is the whole of the paper's rules; the session carries out the actions (start the
recorder, extract the border, …). Every (state, event) pair has an entry, so nothing a person
does can crash the machine: an event that makes no sense in a state maps to ``Action.IGNORE``
with a note that the session logs and reports.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum
from types import MappingProxyType

from ..errors import TeachingError
from .events import ACTIVE_STATES, Event, EventKind, OutcomeKind, TeachingState


class Action(Enum):
    """What the session must do when a transition fires."""

    NONE = "none"  # accepted, nothing to do (e.g. RECORD while recording)
    IGNORE = "ignore"  # refused: logged and reported, state unchanged
    BEGIN_FOLLOW = "begin_follow"  # IDLE -> START
    BEGIN_RECORD = "begin_record"  # clear the recorder and record from now on
    END_RECORD = "end_record"  # stop recording, extract the polygon, wait for the keep-off side
    CANCEL = "cancel"  # discard the recording, map unchanged, stop
    CANCEL_AND_FOLLOW = "cancel_and_follow"  # green during a teaching: cancel, keep following
    CHECK_DONE = "check_done"  # KEEP_OFF tick: finished once the robot stood still long enough
    CHECK_BACKED_OFF = "check_backed_off"  # BACK_OFF tick: merged once the robot is clear


@dataclass(frozen=True)
class Transition:
    source: TeachingState
    kind: EventKind
    target: TeachingState
    action: Action
    note: str = ""

    @property
    def accepted(self) -> bool:
        return self.action is not Action.IGNORE


def _build_table() -> Mapping[tuple[TeachingState, EventKind], Transition]:
    S, E, A = TeachingState, EventKind, Action
    rows: list[tuple[TeachingState, EventKind, TeachingState, Action, str]] = [
        (S.IDLE, E.GUIDE, S.START, A.BEGIN_FOLLOW, "follow to the start position"),
        # Blue without green first: the robot already stands where the border starts.
        (S.IDLE, E.RECORD, S.RECORD, A.BEGIN_RECORD, "record from the current position"),
        (S.IDLE, E.FINISH, S.IDLE, A.IGNORE, "nothing is being recorded"),
        (S.IDLE, E.CANCEL, S.IDLE, A.IGNORE, "no teaching to cancel"),
        (S.IDLE, E.TARGET, S.IDLE, A.NONE, ""),
        (S.IDLE, E.TICK, S.IDLE, A.NONE, ""),
        (S.START, E.GUIDE, S.START, A.NONE, "already following"),
        (S.START, E.RECORD, S.RECORD, A.BEGIN_RECORD, "record the border"),
        (S.START, E.FINISH, S.START, A.IGNORE, "nothing recorded yet: show blue first"),
        (S.START, E.CANCEL, S.IDLE, A.CANCEL, "cancelled while guiding"),
        (S.START, E.TARGET, S.START, A.NONE, ""),
        (S.START, E.TICK, S.START, A.NONE, ""),
        (S.RECORD, E.GUIDE, S.START, A.CANCEL_AND_FOLLOW, "green while recording cancels"),
        (S.RECORD, E.RECORD, S.RECORD, A.NONE, "already recording"),
        (S.RECORD, E.FINISH, S.KEEP_OFF, A.END_RECORD, "recording ended: show the keep-off side"),
        (S.RECORD, E.CANCEL, S.IDLE, A.CANCEL, "cancelled while recording"),
        (S.RECORD, E.TARGET, S.RECORD, A.NONE, ""),
        (S.RECORD, E.TICK, S.RECORD, A.NONE, ""),
        (S.KEEP_OFF, E.GUIDE, S.START, A.CANCEL_AND_FOLLOW, "green in keep-off cancels"),
        (S.KEEP_OFF, E.RECORD, S.KEEP_OFF, A.IGNORE, "recording has ended: show green to cancel"),
        (S.KEEP_OFF, E.FINISH, S.KEEP_OFF, A.NONE, "already waiting for the keep-off side"),
        (S.KEEP_OFF, E.CANCEL, S.IDLE, A.CANCEL, "cancelled while showing the keep-off side"),
        (S.KEEP_OFF, E.TARGET, S.KEEP_OFF, A.NONE, ""),
        (S.KEEP_OFF, E.TICK, S.KEEP_OFF, A.CHECK_DONE, ""),
        # The side is decided; the robot leaves the border. Green or a cancel still discards it.
        (S.BACK_OFF, E.GUIDE, S.START, A.CANCEL_AND_FOLLOW, "green while backing off cancels"),
        (S.BACK_OFF, E.RECORD, S.BACK_OFF, A.IGNORE, "recording has ended: show green to cancel"),
        (S.BACK_OFF, E.FINISH, S.BACK_OFF, A.NONE, "the side is decided"),
        (S.BACK_OFF, E.CANCEL, S.IDLE, A.CANCEL, "cancelled while backing off"),
        (S.BACK_OFF, E.TARGET, S.BACK_OFF, A.NONE, ""),
        (S.BACK_OFF, E.TICK, S.BACK_OFF, A.CHECK_BACKED_OFF, ""),
    ]
    table = {(s, e): Transition(s, e, t, a, n) for s, e, t, a, n in rows}
    missing = [(s, e) for s in S for e in E if (s, e) not in table]
    if missing:  # a new state or event must get a row, never a silent default
        raise AssertionError(f"transition table incomplete: {missing}")
    return MappingProxyType(table)


TRANSITIONS: Mapping[tuple[TeachingState, EventKind], Transition] = _build_table()


def transition(state: TeachingState, kind: EventKind) -> Transition:
    """The table entry for ``state`` and ``kind`` (total: every pair has one)."""
    return TRANSITIONS[(state, kind)]


class TeachingMachine:
    """Holds the current state and applies the table; knows nothing of poses or interfaces."""

    def __init__(self, state: TeachingState = TeachingState.IDLE) -> None:
        self.state = state

    def handle(self, event: Event) -> Transition:
        """Apply ``event``; returns the transition taken (``accepted`` False when ignored)."""
        tr = transition(self.state, event.kind)
        self.state = tr.target
        return tr

    def back_off(self) -> None:
        """KEEP_OFF -> BACK_OFF: the side is decided, the robot leaves the border next."""
        if self.state is not TeachingState.KEEP_OFF:
            raise TeachingError(f"machine back_off: expected KEEP_OFF, got state {self.state.name}")
        self.state = TeachingState.BACK_OFF

    def end(self, kind: OutcomeKind) -> None:
        """Finish the current teaching internally (DONE after the still time, FAILED when no
        border can be made): back to IDLE. Cancellation goes through the table instead."""
        if kind is OutcomeKind.CANCELLED:
            raise TeachingError("machine end: expected DONE or FAILED, got CANCELLED (send CANCEL)")
        if self.state not in ACTIVE_STATES:
            raise TeachingError(f"machine end: expected an active teaching, got state {self.state.name}")
        self.state = TeachingState.IDLE
