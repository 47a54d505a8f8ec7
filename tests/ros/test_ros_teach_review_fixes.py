"""Regression tests for review findings in the node's ROS-free core (no rospy needed)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from virtual_borders.core.camera import CameraIntrinsics
from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.errors import ConfigError, RegistryError
from virtual_borders.interfaces.base import InterfaceOutput, Target
from virtual_borders.io.mapfile import save_map
from virtual_borders.ros.teach import TeachCore, teach_params
from virtual_borders.teaching.events import Event, EventKind, TeachingState

GRID = OccupancyGrid(np.zeros((80, 80), np.int8), 0.05, Pose2D(-2.0, -2.0, 0.0))
INTRINSICS = CameraIntrinsics(640, 480, 500.0, 500.0, 320.0, 240.0)


class FakeInterface:
    """Observation = (event kinds, target in the robot frame or None)."""

    def reset(self) -> None:
        """Nothing to forget (the session resets its interface with the teaching)."""

    def observe(self, t: float, observation: object) -> InterfaceOutput:
        kinds, target = observation  # type: ignore[misc]
        events = tuple(Event(k, t, "test") for k in kinds)
        return InterfaceOutput(events, None if target is None else Target(np.array(target), 1.0))


def make_core(params: dict[str, Any]) -> TeachCore:
    return TeachCore(teach_params(params.get), lambda i, m: FakeInterface())


def test_output_whose_image_is_the_prior_image_is_refused(tmp_path: Path) -> None:
    prior = save_map(GRID, tmp_path / "prior.yaml")
    before = (tmp_path / "prior.pgm").read_bytes()
    with pytest.raises(ConfigError, match="prior"):
        teach_params({"prior_map_yaml": str(prior), "output_yaml": str(tmp_path / "prior.yml")}.get)
    assert (tmp_path / "prior.pgm").read_bytes() == before


def test_mask_output_that_would_be_the_prior_is_refused(tmp_path: Path) -> None:
    prior = save_map(GRID, tmp_path / "p2_keepout.yaml")
    with pytest.raises(ConfigError, match="prior"):
        teach_params({"prior_map_yaml": str(prior), "output_yaml": str(tmp_path / "p2.yaml")}.get)


def test_ros_time_jumping_back_resets_the_teaching_instead_of_freezing_it(tmp_path: Path) -> None:
    core = make_core({"output_yaml": str(tmp_path / "out.yaml")})
    core.set_prior(GRID)
    core.set_intrinsics(INTRINSICS)
    pose = Pose2D(0.0, 0.0, 0.0)
    result = core.on_frame(100.0, ((EventKind.GUIDE,), (1.5, 0.0)), pose)
    for k in range(5):
        result = core.on_frame(100.1 + 0.1 * k, ((), (1.5, 0.0)), pose)
    assert result.state is TeachingState.START
    # A simulator reset: time starts again at 0, and the marker is gone.
    for k in range(20):
        result = core.on_frame(0.1 * k, ((), None), pose)
    assert result.state is TeachingState.IDLE
    assert core.session is not None and core.session.state is TeachingState.IDLE


def test_unreadable_registry_on_resume_changes_nothing(tmp_path: Path) -> None:
    out = tmp_path / "out.yaml"
    (tmp_path / "out.borders.json").write_text("{bad json")
    core = make_core({"output_yaml": str(out), "resume": True, "auto_save": True})
    with pytest.raises(RegistryError):
        core.set_prior(GRID)
    assert core.registry is None and core.base_prior is None
    core.set_intrinsics(INTRINSICS)  # must not trip over a half-set prior
    assert not core.ready
    assert (tmp_path / "out.borders.json").read_text() == "{bad json"
