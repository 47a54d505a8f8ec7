"""The scripted interface: timed events, timed or computed targets, live pushes."""

from __future__ import annotations

import numpy as np

from virtual_borders.interfaces.base import HumanRobotInterface, Target
from virtual_borders.interfaces.scripted import ScriptedInterface, TimedTarget
from virtual_borders.teaching.events import Event, EventKind

T1 = Target(np.array([1.0, 0.0]), 1.1)
T2 = Target(np.array([0.5, 0.5]), 0.8, np.array([0.1, 0.2, 0.7]))


def test_events_once_each_in_time_order() -> None:
    s = ScriptedInterface([Event(EventKind.RECORD, 2.0), Event(EventKind.GUIDE, 1.0), Event(EventKind.FINISH, 5.0)])
    assert isinstance(s, HumanRobotInterface)
    assert s.observe(0.5, None).events == ()
    assert [e.kind for e in s.observe(2.5, None).events] == [EventKind.GUIDE, EventKind.RECORD]
    assert s.observe(3.0, None).events == ()
    assert [e.kind for e in s.observe(5.0, None).events] == [EventKind.FINISH]
    assert s.pending == ()


def test_timed_targets() -> None:
    s = ScriptedInterface(targets=[TimedTarget(0.0, 1.0, T1), TimedTarget(1.0, 2.0, None), TimedTarget(2.0, 3.0, T2)])
    assert s.observe(0.5, None).target is T1
    assert s.observe(1.5, None).target is None
    assert s.observe(2.0, None).target is T2
    assert s.observe(3.0, None).target is None


def test_target_function_sees_the_observation() -> None:
    s = ScriptedInterface(targets=lambda t, obs: Target(np.array([t, float(obs)]), 1.0))  # type: ignore[arg-type]
    out = s.observe(2.0, 3)
    assert out.target is not None and out.target.position_robot.tolist() == [2.0, 3.0]


def test_live_push_and_target_override() -> None:
    s = ScriptedInterface(targets=[TimedTarget(0.0, 10.0, T1)])
    s.push(Event(EventKind.CANCEL, 1.0, "joystick"))
    s.set_target(T2)
    out = s.observe(1.0, None)
    assert [e.detail for e in out.events] == ["joystick"] and out.target is T2
    s.set_target(None)
    assert s.observe(1.1, None).target is None
    s.clear_target()
    assert s.observe(1.2, None).target is T1


def test_target_validates_shapes() -> None:
    import pytest

    with pytest.raises(ValueError, match="position_robot"):
        Target(np.array([1.0, 2.0, 3.0]), 1.0)
    with pytest.raises(ValueError, match="position_camera"):
        Target(np.array([1.0, 2.0]), 1.0, np.array([1.0]))
    t = Target([1, 2], 3)  # type: ignore[arg-type]
    assert t.position_robot.dtype == np.float64 and not t.position_robot.flags.writeable
