"""Interfaces by name, the ideal interface, the typed observations and the reset contract."""

from __future__ import annotations

import numpy as np
import pytest

from virtual_borders.core.camera import CameraIntrinsics, CameraMount
from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.errors import ConfigError, TeachingError
from virtual_borders.interfaces.base import HumanRobotInterface as ReExported
from virtual_borders.interfaces.cube import FaceColour
from virtual_borders.interfaces.ideal import GroundTruthObservation, IdealConfig, IdealInterface
from virtual_borders.interfaces.registry import InterfaceContext, interface_spec, make_interface, names
from virtual_borders.teaching.config import TeachingConfig
from virtual_borders.teaching.events import EventKind, TeachingState
from virtual_borders.teaching.hri import HumanRobotInterface, ImageObservation
from virtual_borders.teaching.session import TeachingSession

MOUNT = CameraMount()
CTX = InterfaceContext(CameraIntrinsics(), MOUNT)
# A cube 1 m in front of the camera, on the optical axis.
AHEAD = np.array([0.0, 0.0, 1.0])


def test_registry_knows_markers_and_ideal_and_names_the_choices() -> None:
    assert {"markers", "ideal"} <= set(names())
    assert interface_spec("markers").needs is ImageObservation
    assert interface_spec("ideal").needs is GroundTruthObservation
    with pytest.raises(ConfigError, match=r"scenario.yaml: key 'interface': expected one of .*ideal.*'idael'.*ideal"):
        interface_spec("idael", "scenario.yaml: key 'interface'")


def test_every_registered_interface_honours_the_contract() -> None:
    assert ReExported is HumanRobotInterface  # interfaces.base re-exports the teaching layer's contract
    for name in names():
        assert isinstance(make_interface(name, CTX), HumanRobotInterface)


def test_ideal_colour_becomes_an_event_once_and_target_goes_through_the_mount() -> None:
    iface = IdealInterface(MOUNT, IdealConfig(position_noise_m=0.0))
    out = iface.observe(0.0, GroundTruthObservation(AHEAD, FaceColour.BLUE))
    assert [e.kind for e in out.events] == [EventKind.RECORD]
    assert out.target is not None
    expected = (MOUNT.base_from_camera() @ np.array([0.0, 0.0, 1.0, 1.0]))[:2]
    assert np.allclose(out.target.position_robot, expected)
    assert out.target.distance == pytest.approx(1.0)
    # The same colour again is no new event; an unseen cube is no target and no event.
    assert iface.observe(0.1, GroundTruthObservation(AHEAD, FaceColour.BLUE)).events == ()
    unseen = iface.observe(0.2, GroundTruthObservation(None, FaceColour.RED))
    assert unseen.target is None and unseen.events == ()
    # After reset the shown colour counts again.
    iface.reset()
    assert [e.kind for e in iface.observe(0.3, GroundTruthObservation(AHEAD, FaceColour.BLUE)).events] == [
        EventKind.RECORD
    ]


def test_ideal_noise_is_seeded_and_of_the_documented_size() -> None:
    def positions(seed: int) -> np.ndarray:
        iface = IdealInterface(MOUNT, IdealConfig(position_noise_m=0.01), seed=seed)
        rows = []
        for k in range(400):
            out = iface.observe(k * 0.1, GroundTruthObservation(AHEAD, FaceColour.GREEN))
            assert out.target is not None and out.target.position_camera is not None
            rows.append(out.target.position_camera)
        return np.array(rows)

    a, b = positions(3), positions(3)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, positions(4))
    assert 0.008 < float(np.std(a - AHEAD)) < 0.012


def test_ideal_debounce_and_bad_settings() -> None:
    iface = IdealInterface(MOUNT, IdealConfig(debounce_frames=2, position_noise_m=0.0))
    assert iface.observe(0.0, GroundTruthObservation(AHEAD, FaceColour.GREEN)).events == ()
    assert len(iface.observe(0.1, GroundTruthObservation(AHEAD, FaceColour.GREEN)).events) == 1
    with pytest.raises(ConfigError, match="debounce_frames"):
        IdealConfig(debounce_frames=0)
    with pytest.raises(ConfigError, match="position_noise_m"):
        IdealConfig(position_noise_m=-1.0)
    with pytest.raises(TeachingError, match="GroundTruthObservation"):
        iface.observe(0.2, np.zeros((4, 4), np.uint8))


def test_markers_take_an_image_observation_and_report_marks() -> None:
    iface = make_interface("markers", CTX)
    blank = np.full((CTX.intrinsics.height, CTX.intrinsics.width), 128, np.uint8)
    out = iface.observe(0.0, ImageObservation(blank))
    assert out.target is None and out.events == () and out.marks == ()


def test_session_reset_resets_the_interface_debounce() -> None:
    """Before the fix, ``TeachingSession.reset`` left the interface's debounced colour: the same
    colour shown again after the reset was no event, so the next teaching never started."""
    grid = OccupancyGrid.filled(200, 200, 0.05)
    iface = IdealInterface(MOUNT, IdealConfig(position_noise_m=0.0))
    session = TeachingSession(iface, MOUNT, TeachingConfig(), prior=grid)
    pose = Pose2D(5.0, 5.0, 0.0)
    session.step(0.0, pose, GroundTruthObservation(AHEAD, FaceColour.GREEN))
    assert session.state is TeachingState.START
    session.reset(grid)
    assert session.state is TeachingState.IDLE
    session.step(1.0, pose, GroundTruthObservation(AHEAD, FaceColour.GREEN))
    assert session.state is TeachingState.START
