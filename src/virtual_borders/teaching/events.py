"""The interface-agnostic vocabulary of teaching: states, events and outcomes.

Every human-robot interface (markers, a remote control, a laser pointer …) speaks only these
events; the state machine never learns which interface produced them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..core.kinds import TaughtBorder


class TeachingState(Enum):
    """The paper's three states (Start, Record, Keep Off), IDLE before and after a teaching, and
    BACK_OFF: the side is decided and the robot backs off the new border before it is merged."""

    IDLE = "idle"
    START = "start"
    RECORD = "record"
    KEEP_OFF = "keep_off"
    BACK_OFF = "back_off"


# States in which a teaching is under way and will end with an outcome: the one home of this set
# (front ends use it to tell "teaching" from "idle").
ACTIVE_STATES = frozenset({TeachingState.START, TeachingState.RECORD, TeachingState.KEEP_OFF, TeachingState.BACK_OFF})


class OutcomeKind(Enum):
    """How a teaching ended: a border, a cancellation (map unchanged), or a failure with a reason."""

    DONE = "done"
    CANCELLED = "cancelled"
    FAILED = "failed"


@dataclass(frozen=True)
class Outcome:
    """The end of one teaching. ``border`` is set only for DONE; ``t`` is the session time (s)."""

    kind: OutcomeKind
    border: TaughtBorder | None
    reason: str
    t: float


class EventKind(Enum):
    """What a person (through any interface) or the robot's own loop can say to the machine.

    GUIDE: follow me, do not record (green). RECORD: follow and record (blue). FINISH: end the
    recording, the keep-off indication follows (red). CANCEL: abandon the teaching (also what
    GUIDE means during RECORD and KEEP_OFF). TARGET: the shown position appeared or was lost.
    TICK: time passed (the session sends one per step).
    """

    GUIDE = "guide"
    RECORD = "record"
    FINISH = "finish"
    CANCEL = "cancel"
    TARGET = "target"
    TICK = "tick"


@dataclass(frozen=True)
class Event:
    """One event at session time ``t`` (s); ``detail`` says where it came from or, for an event the
    machine refused, why it was ignored (it then starts with ``IGNORED_PREFIX``)."""

    kind: EventKind
    t: float
    detail: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.kind, EventKind):
            raise TypeError(f"event kind: expected an EventKind, got {self.kind!r}")
        if not math.isfinite(self.t):
            raise ValueError(f"event time: expected a finite number, got {self.t}")

    @property
    def ignored(self) -> bool:
        return self.detail.startswith(IGNORED_PREFIX)


IGNORED_PREFIX = "ignored: "
