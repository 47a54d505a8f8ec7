"""The simulator's fast paths answer exactly what the plain computations they replace answer:
the occluder's box test against sampling every ray, the single-point cell look-ups against the
grid's own, the floor view reused for a robot standing still against rendering it afresh.
(Speed itself is measured by benchmarks/bench_sim.py, not here.)"""

from __future__ import annotations

import math

import numpy as np
import pytest

from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OCCUPIED_THRESHOLD, OccupancyGrid
from virtual_borders.interfaces.cube import cube_face_markers
from virtual_borders.sim.camera import (
    CameraRenderer,
    CubePose,
    Occluder,
    SimCameraConfig,
    build_floor_texture,
    cube_model_from_layout,
)
from virtual_borders.sim.world import CollisionChecker, FreeCells, PointCells


def _sampled(grid: OccupancyGrid, height: float, origin: np.ndarray, points: np.ndarray) -> list[bool]:
    """Every ray sampled every half cell (the occluder's rule without its box test)."""
    occupied = np.asarray(grid.data) >= OCCUPIED_THRESHOLD
    step = 0.5 * grid.resolution
    d = points - origin
    horiz = np.hypot(d[:, 0], d[:, 1])
    n = max(2, math.ceil(float(horiz.max()) / step) + 1)
    stop = np.clip(1.0 - step / np.maximum(horiz, 1e-9), 0.0, 1.0)
    f = np.linspace(0.0, 1.0, n)[None, :] * stop[:, None]
    samples = origin[None, None, :] + f[:, :, None] * d[:, None, :]
    low = samples[:, :, 2] < height
    cells = grid.cell_from_world(samples[:, :, :2].reshape(-1, 2))
    inside = grid.in_bounds(cells)
    occ = np.zeros(len(cells), dtype=bool)
    occ[inside] = occupied[cells[inside, 1], cells[inside, 0]]
    return [bool(v) for v in (occ.reshape(low.shape) & low).any(axis=1)]


def _cluttered(seed: int, origin: Pose2D) -> OccupancyGrid:
    """A 5 x 4 m map at 5 cm with walls round it and a few random blocks, some of them thin."""
    rng = np.random.default_rng(seed)
    data = np.zeros((80, 100), dtype=np.int8)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = 100
    for _ in range(6):
        r, c = rng.integers(5, 70), rng.integers(5, 90)
        data[r : r + rng.integers(1, 8), c : c + rng.integers(1, 8)] = rng.choice([65, 100])
    data[rng.integers(0, 80, 30), rng.integers(0, 100, 30)] = 50  # below the threshold: no block
    return OccupancyGrid(data, 0.05, origin)


@pytest.mark.parametrize("origin", [Pose2D(), Pose2D(-1.3, 0.7, 0.0), Pose2D(0.4, -0.2, 0.6)])
def test_occluder_answers_what_sampling_every_ray_answers(origin: Pose2D) -> None:
    rng = np.random.default_rng(7)
    grid = _cluttered(3, origin)
    lo, hi = grid.extent().min(axis=0) - 0.3, grid.extent().max(axis=0) + 0.3
    occ = Occluder(grid, 0.5)
    blocked = clear = 0
    for _ in range(300):
        cam = np.array([*rng.uniform(lo, hi), 0.45])
        # A cube's worth of corners near one spot, or points scattered over the map.
        if rng.random() < 0.5:
            pts = np.column_stack([rng.uniform(lo, hi, (12, 2)), rng.uniform(0.0, 0.9, 12)])
        else:
            pts = np.column_stack([rng.uniform(lo, hi) + rng.uniform(-0.05, 0.05, (12, 2)),
                                   rng.uniform(0.0, 0.6, 12)])
        want = _sampled(grid, 0.5, cam, pts)
        assert occ.blocked(cam, pts).tolist() == want
        blocked += sum(want)
        clear += len(want) - sum(want)
    assert blocked > 100 and clear > 100  # both answers were exercised


def test_occluder_in_the_open_and_above_the_blocks_is_clear() -> None:
    grid = _cluttered(4, Pose2D())
    occ = Occluder(grid, 0.5)
    cam = np.array([2.5, 2.0, 0.45])
    near = np.array([[2.6, 2.0, 0.05], [2.5, 2.1, 0.3]])
    assert occ.blocked(cam, near).tolist() == _sampled(grid, 0.5, cam, near)
    high = np.array([[0.05, 0.05, 0.8], [4.9, 3.9, 1.0]])  # over the walls' corners
    assert occ.blocked(np.array([2.5, 2.0, 0.9]), high).tolist() == [False, False]
    assert _sampled(grid, 0.5, np.array([2.5, 2.0, 0.9]), high) == [False, False]


@pytest.mark.filterwarnings("ignore:invalid value encountered")  # the grid's own NaN cells
@pytest.mark.parametrize("origin", [Pose2D(), Pose2D(-1.3, 0.7, 0.0), Pose2D(0.4, -0.2, 0.6)])
def test_single_point_cells_match_the_grid(origin: Pose2D) -> None:
    grid = _cluttered(5, origin)
    rng = np.random.default_rng(1)
    lo, hi = grid.extent().min(axis=0) - 0.5, grid.extent().max(axis=0) + 0.5
    pts = rng.uniform(lo, hi, (3000, 2))
    # Points on cell edges too, where rounding decides the cell.
    edges = grid.world_from_grid(rng.integers(-2, 102, (500, 2)).astype(np.float64))
    pts = np.vstack([pts, edges, [[math.nan, 1.0], [1.0, math.inf]]])
    cells, free = PointCells(grid), FreeCells(grid)
    want_uv = grid.grid_from_world(pts)
    want_free = grid.values_at(pts, outside=100) == 0
    for p, uv, f in zip(pts, want_uv, want_free):
        got = cells.uv(float(p[0]), float(p[1]))
        assert (got[0] == uv[0] or (math.isnan(got[0]) and math.isnan(uv[0]))) and (
            got[1] == uv[1] or (math.isnan(got[1]) and math.isnan(uv[1]))
        )
        assert free(p) is bool(f)
    assert 0 < int(want_free.sum()) < len(pts)


def _collides_reference(grid: OccupancyGrid, radius: float, x: float, y: float) -> bool:
    """The disc against every occupied cell's square (no distance-transform shortcut)."""
    occupied = np.argwhere(np.asarray(grid.data) >= OCCUPIED_THRESHOLD)
    u, v = grid.grid_from_world(np.array([[x, y]]))[0]
    du = np.maximum(np.maximum(occupied[:, 1] - u, u - (occupied[:, 1] + 1)), 0.0)
    dv = np.maximum(np.maximum(occupied[:, 0] - v, v - (occupied[:, 0] + 1)), 0.0)
    return bool(np.any(np.hypot(du, dv) * grid.resolution < radius))


@pytest.mark.parametrize("origin", [Pose2D(), Pose2D(0.4, -0.2, 0.6)])
def test_collision_check_matches_the_disc_against_every_cell(origin: Pose2D) -> None:
    grid = _cluttered(6, origin)
    checker = CollisionChecker(grid, 0.18)
    rng = np.random.default_rng(2)
    lo, hi = grid.extent().min(axis=0) - 0.3, grid.extent().max(axis=0) + 0.3
    hits = 0
    for x, y in rng.uniform(lo, hi, (800, 2)):
        want = _collides_reference(grid, 0.18, float(x), float(y))
        assert checker.collides(float(x), float(y)) is want
        hits += want
    assert 50 < hits < 750


def test_the_floor_view_of_a_robot_standing_still_is_the_one_rendered_afresh() -> None:
    grid = _cluttered(8, Pose2D())
    config = SimCameraConfig()
    cube = cube_model_from_layout(cube_face_markers())
    floor = build_floor_texture(grid, None, np.array([[1.0, 1.0], [4.0, 3.0]]), config, np.random.default_rng(0))
    kept = CameraRenderer(config, floor, cube, np.random.default_rng(1), Occluder(grid, 0.5))
    fresh_rng = np.random.default_rng(1)
    poses = [Pose2D(1.0, 2.0, 0.1), Pose2D(1.0, 2.0, 0.1), Pose2D(1.0, 2.0, 0.1), Pose2D(1.2, 2.0, 0.1),
             Pose2D(1.2, 2.0, 0.1)]
    fresh = CameraRenderer(config, floor, cube, fresh_rng, Occluder(grid, 0.5))
    previous: np.ndarray | None = None
    for k, pose in enumerate(poses):
        t = k / 15.0
        cube_pose = CubePose(pose.x + 0.9, pose.y, 0.05)
        a = kept.render(t, pose, cube_pose)
        fresh._floor_key = b""  # forget the last view: render it from the texture again
        b = fresh.render(t, pose, cube_pose)
        assert np.array_equal(a, b)
        # The lighting changes from frame to frame; only the view of the floor is reused.
        if k in (1, 2):
            assert previous is not None and not np.array_equal(a, previous)
        previous = a


def test_a_faces_mip_level_is_chosen_as_from_numpys_edge_lengths() -> None:
    """The face's longest edge on Python floats picks the same mip level as numpy's einsum of
    the edges, also for quadrilaterals whose longest edge is a level's size to the last bits."""
    levels = [np.zeros((s, s), np.uint8) for s in (256, 128, 64, 32, 16)]

    def level(side: float) -> int:
        k = 0
        while k + 1 < len(levels) and levels[k + 1].shape[0] >= side:
            k += 1
        return k

    rng = np.random.default_rng(3)
    quads = [rng.uniform(-100, 700, (4, 2)) * rng.uniform(0.02, 1.0) for _ in range(3000)]
    for size in (16.0, 32.0, 64.0, 128.0):  # squares and rotated squares of exactly a level's side
        for angle in rng.uniform(0, 2 * math.pi, 50):
            c, s = math.cos(angle), math.sin(angle)
            sq = np.array([[0, 0], [size, 0], [size, size], [0, size]]) @ np.array([[c, s], [-s, c]])
            quads.append(sq + rng.uniform(0, 600, 2))
    for q in quads:
        edges = q[[1, 2, 3, 0]] - q
        want = float(np.sqrt(np.max(np.einsum("ij,ij->i", edges, edges))))
        got = CameraRenderer._side_px([(float(u), float(v)) for u, v in q], levels)
        assert level(got) == level(want)
        assert got == pytest.approx(want, rel=1e-12)
