"""The ROS-free parts of the node's hardening: steady-clock staleness and /clock detection, the
per-kind warning throttle, grid value checks, output checks, parameter names, the bridge's
localization jump, and ``TeachCore.remove``."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from test_ros_teach_core import ready_core, teach_square

from virtual_borders.app.simbridge import jump_active
from virtual_borders.cli.ros import parse_localization_jump
from virtual_borders.errors import ConfigError
from virtual_borders.io.registry import load_registry, registry_path_for
from virtual_borders.ros.convert import MessageError, grid_from_msg
from virtual_borders.ros.node import (
    KindThrottle,
    SteadyWatch,
    check_output_writable,
    private_param_names,
    warning_kind,
)
from virtual_borders.teaching.events import TeachingState

# ------------------------------------------------------------- the steady clock


def test_image_staleness_on_the_steady_clock() -> None:
    w = SteadyWatch(stale_timeout=0.4)
    assert w.stale(100.0) == "no camera image"  # nothing yet
    w.image(100.0)
    assert w.stale(100.39) == ""
    assert w.next_deadline(100.2) == pytest.approx(100.4)  # the watchdog wakes right then
    assert w.stale(100.41) == "no camera image"
    assert w.next_deadline(100.41) is None


def test_tf_that_stops_advancing_is_stale_a_static_one_is_not() -> None:
    w = SteadyWatch(stale_timeout=0.4)
    w.image(0.0)
    w.tf(5.0, 0.0)
    w.tf(5.0, 0.3)  # the same stamp again: no newer transform
    w.image(0.3)
    assert w.stale(0.35) == ""
    w.image(0.45)
    assert w.stale(0.45).startswith("tf stalled: no newer transform for 0.45 s")
    w.tf(5.1, 0.5)
    assert w.stale(0.5) == ""
    static = SteadyWatch(stale_timeout=0.4)
    static.tf(0.0, 0.0)
    static.image(10.0)
    assert static.stale(10.0) == ""


def test_stopped_clock_is_detected() -> None:
    w = SteadyWatch(stale_timeout=0.4, clock_silent_s=1.0)
    assert w.clock(0.0, 0.0) == ""  # just started, no /clock yet
    assert w.clock(0.0, 1.5) == "no /clock message in 1.5 s"
    assert w.clock(7.0, 2.0) == ""  # /clock arrived
    assert w.clock(7.5, 2.5) == ""
    assert w.clock(7.5, 3.2) == ""
    assert w.clock(7.5, 3.6) == "no /clock message for 1.1 s"
    assert w.clock(7.6, 3.7) == ""  # back


# ------------------------------------------------------------- warnings


def test_throttle_is_per_kind() -> None:
    t = KindThrottle(5.0)
    enc = warning_kind("dropping frames", "image encoding: expected one of mono8, got 'bgr16'")
    enc2 = warning_kind("dropping frames", "image encoding: expected one of mono8, got 'yuv422'")
    step = warning_kind("dropping frames", "image step: expected >= width x channels = 640 bytes, got 639")
    assert enc == enc2 != step
    assert t.allow(enc, 0.0)
    assert not t.allow(enc2, 1.0)  # the same kind of error: throttled
    assert t.allow(step, 1.0)  # a different one right after: shown
    assert t.allow(enc, 5.0)


# ------------------------------------------------------------- grids


def grid_msg(data: list[int], w: int = 3, h: int = 2) -> SimpleNamespace:
    origin = SimpleNamespace(position=SimpleNamespace(x=0.0, y=0.0, z=0.0),
                             orientation=SimpleNamespace(x=0.0, y=0.0, z=0.0, w=1.0))
    return SimpleNamespace(info=SimpleNamespace(width=w, height=h, resolution=0.05, origin=origin), data=data)


@pytest.mark.parametrize("bad", [101, 127, -2, -128])
def test_grid_values_outside_the_occupancy_range_are_refused(bad: int) -> None:
    expected = rf"expected values -1\.\.100, got 1 cell\(s\) outside, first {bad} at row 1 column 2"
    with pytest.raises(MessageError, match=expected):
        grid_from_msg(grid_msg([0, 100, -1, 50, 0, bad]))
    raw = np.array([0, 100, -1, 50, 0, bad], dtype=np.int8).tobytes()  # genpy gives bytes too
    with pytest.raises(MessageError, match=r"expected values -1\.\.100"):
        grid_from_msg(grid_msg(raw))  # type: ignore[arg-type]


def test_grid_values_in_range_pass() -> None:
    grid = grid_from_msg(grid_msg([0, 100, -1, 50, 0, 1]))
    assert grid.data.ravel().tolist() == [0, 100, -1, 50, 0, 1]


# ------------------------------------------------------------- outputs and parameters


def test_unwritable_output_folder_is_one_line(tmp_path: Path) -> None:
    expected = r"^parameter ~output_yaml: cannot write /proc/vb_x/t\.yaml: /proc is not writable"
    with pytest.raises(ConfigError, match=expected):
        check_output_writable(Path("/proc/vb_x/t.yaml"))
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(ConfigError, match="is not a folder"):
        check_output_writable(blocker / "t.yaml")
    (tmp_path / "t.borders.json").mkdir()
    with pytest.raises(ConfigError, match=r"cannot write .*t\.borders\.json: it is a folder"):
        check_output_writable(tmp_path / "t.yaml")
    check_output_writable(tmp_path / "new" / "deeper" / "ok.yaml")  # folders are made on save
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "t.borders.json"]  # the probe is gone


def test_private_param_names() -> None:
    args = ["_rate:=0", "__name:=x", "cmd_vel:=/a", "_output_yaml:=/o.yaml", "__ns:=r1", "_:=1"]
    assert private_param_names(args) == ["rate", "output_yaml"]


def test_localization_jump_argument() -> None:
    assert parse_localization_jump("25:2") == (25.0, 2.0, None)
    assert parse_localization_jump("25:-2:0.3") == (25.0, -2.0, 0.3)
    for bad in ("25", "a:2", "25:2:0", "-1:2", "25:nan", "1:2:3:4"):
        with pytest.raises(ConfigError, match="argument --localization-jump"):
            parse_localization_jump(bad)
    assert not jump_active((25.0, 2.0, None), 24.9)
    assert jump_active((25.0, 2.0, None), 1e6)
    assert jump_active((25.0, 2.0, 0.3), 25.2) and not jump_active((25.0, 2.0, 0.3), 25.3)


# ------------------------------------------------------------- TeachCore.remove


def test_remove_by_id(tmp_path: Path) -> None:
    core, teacher = ready_core(tmp_path, auto_save=True)
    teach_square(core, teacher, 0.0)
    teach_square(core, teacher, 100.0)
    assert core.registry is not None and core.registry.ids() == ["b1", "b2"]
    unknown = core.remove("b9")
    assert not unknown.success and "no border with id 'b9'" in unknown.message
    result = core.remove("b1")
    assert result.success and result.map_changed and result.message == "removed border b1; 1 border left; saved"
    assert core.registry.ids() == ["b2"]
    out = tmp_path / "out" / "taught.yaml"
    assert load_registry(registry_path_for(out)).ids() == ["b2"]
    assert core.state is TeachingState.IDLE
    assert core.remove("b2").message == "removed border b2; 0 borders left; saved"
    assert core.posterior == core.base_prior


def test_remove_is_refused_while_teaching() -> None:
    from virtual_borders.teaching.events import Event, EventKind

    core, teacher = ready_core()
    teach_square(core, teacher, 0.0)
    teacher.iface.push(Event(EventKind.RECORD, 200.0, "blue"))
    from virtual_borders.core.geometry import Pose2D

    core.on_frame(200.0, None, Pose2D(0.0, 0.0, 0.0))
    assert core.state is TeachingState.RECORD
    refused = core.remove("b1")
    assert not refused.success and "cancel it first" in refused.message
    assert core.registry is not None and core.registry.ids() == ["b1"]
