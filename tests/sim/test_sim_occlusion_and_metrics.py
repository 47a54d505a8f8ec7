"""Occlusion by the map's extruded occupied cells, and the region IoU."""

from __future__ import annotations

import numpy as np
import pytest

from virtual_borders.core.border import Border, KeepOffSide
from virtual_borders.core.fusion import apply_border
from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.interfaces.cube import cube_face_markers
from virtual_borders.sim.camera import (
    CameraRenderer,
    CubePose,
    Occluder,
    SimCameraConfig,
    build_floor_texture,
    cube_model_from_layout,
)
from virtual_borders.sim.metrics import region_iou

RES = 0.05


def _room_with_a_cupboard() -> OccupancyGrid:
    """A free 6 x 4 m room with a 0.4 m thick cupboard across x = 2.0..2.4, y = 0..4."""
    g = OccupancyGrid.filled(120, 80, RES)
    data = g.data.copy()
    data[:, 40:48] = 100
    return g.with_data(data)


def test_occluder_blocks_rays_through_the_cupboard_below_its_top() -> None:
    occ = Occluder(_room_with_a_cupboard(), 0.5)
    cam = np.array([1.0, 2.0, 0.45])
    pts = np.array([[3.0, 2.0, 0.05], [1.8, 2.0, 0.05], [3.0, 2.0, 2.0]])
    # Behind the cupboard on the floor: hidden; in front of it: seen; high above it: seen.
    assert occ.blocked(cam, pts).tolist() == [True, False, False]
    assert not Occluder(_room_with_a_cupboard(), 0.0).blocked(cam, pts).any()


@pytest.mark.parametrize("height", [0.0, 0.5])
def test_a_cube_behind_the_cupboard_is_not_drawn(height: float) -> None:
    grid = _room_with_a_cupboard()
    config = SimCameraConfig(pixel_noise_std=0.0, lighting_gain_std=0.0, lighting_offset_std=0.0,
                             occlusion_height_m=height)
    cube = cube_model_from_layout(cube_face_markers())
    floor = build_floor_texture(grid, None, np.array([[1.0, 2.0], [3.0, 2.0]]), config, np.random.default_rng(0))
    robot = Pose2D(1.0, 2.0, 0.0)
    behind = CubePose(2.9, 2.0, 0.05)

    def render(c: CubePose | None) -> np.ndarray:
        r = CameraRenderer(config, floor, cube, np.random.default_rng(1), Occluder(grid, height))
        return r.render(0.0, robot, c)

    hidden = np.array_equal(render(behind), render(None))
    assert hidden is (height > 0)
    r = CameraRenderer(config, floor, cube, np.random.default_rng(1), Occluder(grid, height))
    assert r.sees_cube(robot, behind) is (height == 0)
    assert r.sees_cube(robot, CubePose(1.8, 2.0, 0.05))


def test_region_iou_shows_failure_where_the_whole_map_jaccard_does_not() -> None:
    prior = OccupancyGrid.filled(120, 80, RES)
    square = np.array([[2.0, 1.0], [3.0, 1.0], [3.0, 2.0], [2.0, 2.0]])
    for side in KeepOffSide:
        truth = apply_border(prior, Border.with_side(square, side))
        assert region_iou(prior, truth, truth, side) == 1.0
        unchanged = region_iou(prior, prior, truth, side)
        if side is KeepOffSide.INSIDE:
            assert unchanged == 0.0
        else:
            # The working area's cells over all free cells: 1 m² of 24 m².
            assert unchanged == pytest.approx(1.0 / 24.0, rel=0.05)
        shifted = apply_border(prior, Border.with_side(square + np.array([0.5, 0.0]), side))
        assert region_iou(prior, shifted, truth, side) == pytest.approx(1.0 / 3.0, rel=0.05)
