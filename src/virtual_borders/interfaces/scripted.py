"""A scripted interface: timed events and targets from lists, or pushed live.

For tests, for the simulator's ideal-perception mode, and for remote-control-style teaching in
which a joystick or a GUI sends "record"/"finish" and steers the target directly.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

from ..teaching.events import Event
from .base import InterfaceOutput, Target

TargetFunction = Callable[[float, object], "Target | None"]


@dataclass(frozen=True)
class TimedTarget:
    """``target`` is shown during [t_start, t_end) (s); None there means "explicitly not seen"."""

    t_start: float
    t_end: float
    target: Target | None


class ScriptedInterface:
    """Implements ``HumanRobotInterface`` from a script.

    ``events`` are delivered once each, on the first ``observe`` whose time reaches theirs, in
    time order. ``targets`` is either a list of ``TimedTarget`` (the first one covering ``t``
    counts) or a function ``(t, observation) -> Target | None``, e.g. one that computes the
    target from a simulated robot pose passed as the observation. ``push`` and ``set_target``
    feed it live.
    """

    def __init__(
        self,
        events: Iterable[Event] = (),
        targets: Iterable[TimedTarget] | TargetFunction = (),
    ) -> None:
        self._pending: list[Event] = sorted(events, key=lambda e: e.t)
        self._target_fn: TargetFunction | None = None
        self._timed: tuple[TimedTarget, ...] = ()
        if callable(targets):
            self._target_fn = targets
        else:
            self._timed = tuple(targets)
        self._live_target: Target | None = None
        self._live_set = False

    def reset(self) -> None:
        """Nothing carries over between teachings: the script runs on."""

    def push(self, event: Event) -> None:
        """Queue an event for the next ``observe`` at or after ``event.t``."""
        self._pending.append(event)
        self._pending.sort(key=lambda e: e.t)

    def set_target(self, target: Target | None) -> None:
        """Override the scripted targets from now on (None = target not seen)."""
        self._live_target = target
        self._live_set = True

    def clear_target(self) -> None:
        """Return to the scripted targets."""
        self._live_target = None
        self._live_set = False

    @property
    def pending(self) -> tuple[Event, ...]:
        return tuple(self._pending)

    def observe(self, t: float, observation: object) -> InterfaceOutput:
        due = [e for e in self._pending if e.t <= t]
        self._pending = [e for e in self._pending if e.t > t]
        return InterfaceOutput(tuple(due), self._target_at(t, observation))

    def _target_at(self, t: float, observation: object) -> Target | None:
        if self._live_set:
            return self._live_target
        if self._target_fn is not None:
            return self._target_fn(t, observation)
        for item in self._timed:
            if item.t_start <= t < item.t_end:
                return item.target
        return None
