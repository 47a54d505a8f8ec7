"""The teaching node's logic without ROS: parameters, iterative teaching, cancel, undo, save,
and when commands are (not) sent."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from virtual_borders.core.border import KeepOffSide
from virtual_borders.core.camera import CameraIntrinsics, CameraMount
from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.errors import ConfigError
from virtual_borders.interfaces.base import Target
from virtual_borders.interfaces.scripted import ScriptedInterface
from virtual_borders.io.mapfile import load_map
from virtual_borders.io.registry import load_registry
from virtual_borders.ros.teach import (
    FrameResult,
    TeachCore,
    TeachParams,
    param_table_markdown,
    teach_param_specs,
    teach_params,
)
from virtual_borders.teaching.config import BorderSource, KeepOffMethod, TeachingConfig
from virtual_borders.teaching.events import Event, EventKind, OutcomeKind, TeachingState

DT = 0.1


def params(**overrides: Any) -> TeachParams:
    # The scripted robot below is moved by hand, faster than any real one and without obeying
    # the commands: the pose-jump guard and the back-off would (rightly) refuse it.
    values = {"done_after_still": 1.0, "max_pose_speed": 100.0, "max_pose_turn_rate": 100.0,
              "back_off": False, **overrides}
    return teach_params(lambda name, default: values.get(name, default))


def prior_grid() -> OccupancyGrid:
    return OccupancyGrid.filled(80, 80, 0.05, origin=Pose2D(-1.0, -1.0, 0.0))


class Teacher:
    """Scripted events and targets, and a robot pose that the test moves by hand: around the
    unit square (0,0)-(1,1) counter-clockwise while recording, then facing into it."""

    def __init__(self) -> None:
        self.iface = ScriptedInterface(targets=lambda t, obs: self.target)
        self.target: Target | None = None

    def factory(self, intrinsics: CameraIntrinsics, mount: CameraMount) -> ScriptedInterface:
        return self.iface


def square_pose(s: float) -> Pose2D:
    """The pose at arc length s (m) along the unit square's perimeter, heading along it."""
    corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
    k = min(int(s), 3)
    f = s - k
    (x0, y0), (x1, y1) = corners[k], corners[(k + 1) % 4]
    return Pose2D(x0 + f * (x1 - x0), y0 + f * (y1 - y0), math.atan2(y1 - y0, x1 - x0))


def ready_core(tmp: Path | None = None, **overrides: Any) -> tuple[TeachCore, Teacher]:
    teacher = Teacher()
    if tmp is not None:
        overrides.setdefault("output_yaml", str(tmp / "out" / "taught.yaml"))
    core = TeachCore(params(**overrides), interface_factory=teacher.factory)
    core.set_prior(prior_grid())
    core.set_intrinsics(CameraIntrinsics())
    assert core.ready
    return core, teacher


def teach_square(core: TeachCore, teacher: Teacher, t0: float, inside: bool = True) -> list[FrameResult]:
    """Record the unit square, finish, show the keep-off point, stand still until DONE."""
    results = []
    teacher.iface.push(Event(EventKind.RECORD, t0, "blue"))
    teacher.target = Target(np.array([1.0, 0.0]), 1.1)
    t = t0
    for i in range(41):
        results.append(core.on_frame(t, None, square_pose(min(4.0, i * 0.1))))
        t += DT
    teacher.iface.push(Event(EventKind.FINISH, t, "red"))
    # Face into the square (or out of it) with the keep-off marker straight ahead: the robot
    # has no turning to do, stands still and the teaching ends after done_after_still.
    final = Pose2D(0.5, 0.0, math.pi / 2 if inside else -math.pi / 2)
    teacher.target = Target(np.array([0.5, 0.0]), 0.7)
    for _ in range(40):
        r = core.on_frame(t, None, final)
        results.append(r)
        t += DT
        if r.outcome is not None:
            break
    return results


# --- parameters --------------------------------------------------------------------------------


def test_default_parameters() -> None:
    p = teach_params(lambda name, default: default)
    assert (p.map_frame, p.base_frame, p.stale_timeout) == ("map", "base_link", 0.4)
    assert p.prior_map_yaml is None and p.output_yaml is None and p.camera_frame == ""
    assert p.teaching.keep_off_method is KeepOffMethod.EXACT
    # The ROS default is the teaching layer's default source.
    assert p.teaching.border_source is TeachingConfig().border_source
    assert p.teaching.back_off and p.teaching.max_speed_m_s == 1.0
    assert p.teaching.done_after_still_s == 10.0
    assert p.mount == CameraMount()


def test_parameters_reach_the_configs() -> None:
    p = params(
        camera_z=0.6, camera_pitch=0.3, green_id=5, blue_id=6, red_id=7, keep_off_method="paper",
        border_source="MARKER_TRAIL", max_linear_speed=0.25, stale_timeout=1, auto_save="true",
        output_yaml="/tmp/x/out.yaml", keep_off_range=0.7, obstacle_margin=0.12, detour_search=0.0,
    )
    assert p.teaching.detour_search_m == 0.0  # the way round along the trail switched off
    assert params().teaching.detour_search_m == TeachingConfig().detour_search_m
    assert p.teaching.controller.keep_off_range_m == 0.7
    assert p.teaching.controller.obstacle_margin_m == 0.12
    assert p.mount.z == 0.6 and p.mount.pitch == 0.3
    assert p.marker.ids == (5, 6, 7)
    assert p.teaching.keep_off_method is KeepOffMethod.PAPER
    assert p.teaching.border_source is BorderSource.MARKER_TRAIL
    assert p.teaching.controller.v_max == 0.25
    assert p.stale_timeout == 1.0 and p.auto_save is True


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"stale_timeout": -1.0}, r"~stale_timeout: expected a number > 0"),
        ({"rate": "fast"}, r"~rate: expected a finite number"),
        ({"keep_off_range": -0.1}, r"~keep_off_range: expected a number >= 0"),
        ({"obstacle_margin": -0.01}, r"~obstacle_margin: expected a number >= 0"),
        ({"stop_distance": -0.5}, r"~stop_distance: expected a number >= 0"),
        ({"green_id": 1.5}, r"~green_id: expected an integer"),
        ({"keep_off_method": "guess"}, r"~keep_off_method: expected one of paper, exact"),
        ({"map_frame": "/map"}, r"~map_frame: expected a frame id"),
        ({"auto_save": "maybe"}, r"~auto_save: expected true or false"),
        ({"output_yaml": "out.pgm"}, r"~output_yaml: expected a .yaml path"),
        ({"output_yaml": "/m/a.yaml", "prior_map_yaml": "/m/a.yaml"}, r"must not be the prior"),
        ({"resume": True}, r"expected ~output_yaml"),
        ({"green_id": 1}, r"marker parameters.*three different ids"),
    ],
)
def test_bad_parameters_name_the_parameter(overrides: dict[str, Any], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        params(**overrides)


def test_param_table_lists_every_parameter() -> None:
    table = param_table_markdown()
    for spec in teach_param_specs():
        assert f"`~{spec.name}`" in table
    assert "| `~stale_timeout` | `0.4` | s |" in table
    # Every row has exactly the table's four columns (no stray pipes in the texts).
    assert all(row.count("|") == 5 for row in table.splitlines())


# --- life cycle --------------------------------------------------------------------------------


def test_waits_for_prior_and_intrinsics_then_for_the_mount_from_tf() -> None:
    teacher = Teacher()
    core = TeachCore(params(camera_frame="camera_optical"), interface_factory=teacher.factory)
    assert core.state_text() == "waiting"
    assert core.on_frame(0.0, None, Pose2D()).command is None
    core.set_intrinsics(CameraIntrinsics())
    assert core.waiting_for() == ["the prior map", "tf base_link -> camera_optical"]
    core.set_prior(prior_grid())
    assert not core.ready
    core.set_mount(CameraMount(z=0.3))
    assert core.ready and core.state_text() == "idle" and core.mount == CameraMount(z=0.3)
    assert core.posterior == prior_grid()
    assert not core.set_intrinsics(CameraIntrinsics(width=320, height=240))  # the first one stays
    assert core.check_frame_size(640, 480) == ""
    assert "expected 640 x 480" in core.check_frame_size(320, 240)


def test_teaching_done_adds_a_border_and_chains() -> None:
    core, teacher = ready_core()
    results = teach_square(core, teacher, 0.0)
    done = results[-1]
    assert done.outcome is not None and done.outcome.kind is OutcomeKind.DONE, done.outcome
    assert done.map_changed and done.state is TeachingState.IDLE
    assert core.registry is not None and core.registry.ids() == ["b1"]
    border = core.registry.borders[0]
    assert border.side is KeepOffSide.INSIDE
    assert core.posterior is not None
    inside = core.posterior.values_at([[0.5, 0.5], [0.2, 0.8]])
    assert inside.tolist() == [100, 100]
    assert core.posterior.values_at([[1.5, 1.5], [-0.5, 0.5]]).tolist() == [0, 0]
    mask = core.keepout()
    assert mask is not None and mask.values_at([[0.5, 0.5], [1.5, 1.5]]).tolist() == [100, 0]
    # The session starts over from the posterior: a second border on top of the first.
    assert core.session is not None and core.session.prior == core.posterior
    results = teach_square(core, teacher, 20.0, inside=False)
    assert results[-1].outcome is not None and results[-1].outcome.kind is OutcomeKind.DONE
    assert core.registry.ids() == ["b1", "b2"]
    assert core.registry.borders[1].side is KeepOffSide.OUTSIDE
    assert core.posterior.values_at([[1.5, 1.5]]).tolist() == [100]


def test_markers_show_borders_and_recording() -> None:
    core, teacher = ready_core()
    teacher.iface.push(Event(EventKind.RECORD, 0.0, "blue"))
    teacher.target = Target(np.array([1.0, 0.0]), 1.1)
    first = core.on_frame(0.0, None, square_pose(0.0))
    assert first.state is TeachingState.RECORD and first.markers_changed and first.state_changed
    for i in range(1, 8):
        core.on_frame(i * DT, None, square_pose(i * 0.1))
    specs = core.marker_specs()
    assert [s.ns for s in specs] == ["recording"]
    assert len(specs[0].points) >= 5


def test_commands_are_sent_only_while_teaching() -> None:
    core, teacher = ready_core()
    idle = core.on_frame(0.0, None, Pose2D())
    assert idle.command is None  # idle and still: leave cmd_vel to the navigation stack
    assert core.stop_for_stale() is None
    teacher.iface.push(Event(EventKind.GUIDE, 0.1, "green"))
    teacher.target = Target(np.array([2.0, 0.0]), 2.05)
    moving = [core.on_frame(0.1 + i * DT, None, Pose2D()).command for i in range(5)]
    assert all(c is not None for c in moving) and not moving[-1].is_zero  # type: ignore[union-attr]
    stop = core.stop_for_stale()
    assert stop is not None and stop.is_zero
    # Frames without a pose (stale tf) make the session stop the robot.
    no_pose = core.on_frame(1.0, None, None)
    assert no_pose.command is not None and no_pose.command.is_zero


def test_cancel_leaves_the_map_unchanged() -> None:
    core, teacher = ready_core()
    assert not core.cancel().success  # nothing to cancel yet
    teacher.iface.push(Event(EventKind.RECORD, 0.0, "blue"))
    teacher.target = Target(np.array([1.0, 0.0]), 1.1)
    for i in range(20):
        core.on_frame(i * DT, None, square_pose(i * 0.1))
    before = core.posterior
    answer = core.cancel()
    assert answer.success and "cancelled" in answer.message
    assert answer.command is not None and answer.command.is_zero
    assert not answer.map_changed and core.posterior is before
    assert core.state is TeachingState.IDLE
    assert core.session is not None and core.session.outcome is not None
    assert core.session.outcome.kind is OutcomeKind.CANCELLED
    # Finishing what was cancelled does nothing either.
    teacher.iface.push(Event(EventKind.FINISH, 2.1, "red"))
    later = [core.on_frame(2.1 + i * DT, None, Pose2D(0.5, 0.0, math.pi / 2)) for i in range(30)]
    assert not any(r.map_changed for r in later)
    assert core.registry is not None and core.registry.borders == ()


def test_undo_and_refusals() -> None:
    core, teacher = ready_core()
    assert not core.undo().success
    teach_square(core, teacher, 0.0)
    assert core.registry is not None and len(core.registry.borders) == 1
    teacher.iface.push(Event(EventKind.GUIDE, 20.0, "green"))
    core.on_frame(20.0, None, Pose2D())
    refused = core.undo()
    assert not refused.success and "cancel it first" in refused.message
    assert core.cancel().success
    answer = core.undo()
    assert answer.success and answer.map_changed and "removed border b1" in answer.message
    assert core.posterior == prior_grid()
    assert core.session is not None and core.session.prior == prior_grid()
    empty = core.undo()
    assert not empty.success and "no border" in empty.message


def test_save_writes_posterior_registry_mask_and_prior(tmp_path: Path) -> None:
    core, teacher = ready_core(tmp_path)
    teach_square(core, teacher, 0.0)
    written = core.save()
    out = tmp_path / "out"
    names = sorted(p.name for p in written)
    assert names == [
        "taught.borders.json", "taught.pgm", "taught.yaml", "taught_keepout.pgm", "taught_keepout.yaml",
        "taught_keepout_params.yaml", "taught_prior.pgm", "taught_prior.yaml",
    ]
    assert str(out / "taught_keepout.yaml") in (out / "taught_keepout_params.yaml").read_text()
    assert load_map(out / "taught.yaml") == core.posterior
    assert load_map(out / "taught_prior.yaml") == prior_grid()
    mask = load_map(out / "taught_keepout.yaml")
    assert mask == core.keepout()
    registry = load_registry(out / "taught.borders.json")
    assert registry.ids() == ["b1"]
    # The registry names the saved prior, so the posterior can be rebuilt from files alone.
    assert registry.posterior(load_map(registry.prior)) == core.posterior


def test_save_needs_output_yaml() -> None:
    core, _ = ready_core()
    with pytest.raises(ConfigError, match="~output_yaml"):
        core.save()


def test_auto_save_and_resume(tmp_path: Path) -> None:
    core, teacher = ready_core(tmp_path, auto_save=True)
    done = teach_square(core, teacher, 0.0)[-1]
    assert len(done.saved) == 8 and done.save_error == ""
    again, _ = ready_core(tmp_path, resume=True)
    assert again.registry is not None and again.registry.ids() == ["b1"]
    assert again.posterior == core.posterior
    # A new id follows the resumed ones.
    assert again.registry.next_id == 2


def test_prior_from_file_is_named_by_the_registry(tmp_path: Path) -> None:
    from virtual_borders.io.mapfile import save_map

    prior_yaml = save_map(prior_grid(), tmp_path / "maps" / "lab.yaml")
    teacher = Teacher()
    core = TeachCore(
        params(prior_map_yaml=str(prior_yaml), output_yaml=str(tmp_path / "out" / "t.yaml")),
        interface_factory=teacher.factory,
    )
    core.set_prior(load_map(prior_yaml), prior_yaml)
    core.set_intrinsics(CameraIntrinsics())
    teach_square(core, teacher, 0.0)
    written = core.save()
    assert not any(p.name.endswith("_prior.yaml") for p in written)  # the prior file is never copied
    registry = load_registry(tmp_path / "out" / "t.borders.json")
    assert registry.prior.resolve() == prior_yaml.resolve()
