"""The built-in lab: size, walls, unknown outside, furniture against the walls, free middle."""

from __future__ import annotations

import numpy as np

from virtual_borders.core.geometry import point_in_polygon
from virtual_borders.core.grid import FREE, OCCUPIED, UNKNOWN
from virtual_borders.sim.lab import LAB_DEPTH_M, LAB_WIDTH_M, build_lab
from virtual_borders.sim.world import CollisionChecker, lab_world


def test_lab_geometry_matches_the_paper() -> None:
    lab = build_lab()
    g = lab.grid
    assert g.resolution == 0.025
    # 6.1 m x 3.5 m of floor plus 10 cm walls and 10 cm unknown on each side.
    assert (g.width, g.height) == (244 + 16, 140 + 16)
    assert np.allclose(lab.interior.max(axis=0), [LAB_WIDTH_M, LAB_DEPTH_M])


def test_lab_cells_walls_unknown_and_floor() -> None:
    g = build_lab().grid
    # Outside the walls: unknown; the walls: occupied; the middle of the room: free.
    assert g.values_at([[-0.15, 1.0], [6.25, 1.0], [3.0, -0.15], [3.0, 3.65]]).tolist() == [UNKNOWN] * 4
    assert g.values_at([[-0.05, 1.0], [6.15, 1.0], [3.0, -0.05], [3.0, 3.55]]).tolist() == [OCCUPIED] * 4
    assert g.values_at([[3.0, 1.7], [1.0, 1.0], [5.0, 2.5]]).tolist() == [FREE] * 3
    assert set(np.unique(g.data).tolist()) == {UNKNOWN, FREE, OCCUPIED}


def test_lab_is_deterministic() -> None:
    assert build_lab().grid == build_lab().grid


def test_furniture_leaves_a_large_free_middle() -> None:
    """Borders of up to 13 m perimeter must fit: a 4.4 m x 2.3 m rectangle of robot-clear floor."""
    lab = build_lab()
    checker = CollisionChecker(lab.grid, 0.18)
    xs = np.linspace(0.7, 5.1, 45)
    ys = np.linspace(0.3, 2.6, 24)
    ring = [(x, 0.3) for x in xs] + [(x, 2.6) for x in xs] + [(0.7, y) for y in ys] + [(5.1, y) for y in ys]
    assert not any(checker.collides(x, y) for x, y in ring)


def test_carpet_is_free_floor_inside_the_room() -> None:
    w = lab_world()
    assert w.carpet is not None
    centre = w.carpet.mean(axis=0)
    assert point_in_polygon(centre, w.carpet)
    assert int(w.prior.values_at(centre.reshape(1, 2))[0]) == FREE
