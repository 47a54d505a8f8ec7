"""Border kinds wall, split and zone: fusion on the lab (with a doorway) and on real maps, the
registry round trip of every kind, old registries, summaries and drawings."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from kinds_helpers import DOOR_Y, LEFT_ROOM, RIGHT_ROOM, connected, free_component, lab_with_door
from scipy import ndimage

from virtual_borders import (
    Border,
    KeepOffSide,
    SpeedLimit,
    Split,
    Wall,
    Zone,
    apply_borders,
    kind_names,
    load_map,
    make_split,
    make_wall,
    spec_of,
    virtual_mask,
)
from virtual_borders.core.grid import OCCUPIED, OCCUPIED_THRESHOLD
from virtual_borders.core.kinds.zone import SpeedUnit, speed_zones
from virtual_borders.core.lines import Extension, line_cells, passable_cells, split_region, wall_cells
from virtual_borders.errors import BorderError, RegistryError
from virtual_borders.io.registry import Registry, borders_summary, load_registry, save_registry
from virtual_borders.ros.convert import MarkerShape, border_marker_specs
from virtual_borders.sim.lab import build_lab

DATA = Path(__file__).resolve().parents[1] / "data"
MAPS = DATA / "maps"
DOOR_LINE = np.array([[3.05, 1.4], [3.05, 1.9]])  # drawn inside the doorway, short of both jambs


def test_the_kind_table_names_every_kind() -> None:
    assert kind_names() == ("polygon", "wall", "split", "zone")


# --------------------------------------------------------------------------------------- walls


def test_a_wall_across_the_lab_doorway_closes_it_only_when_extended_to_the_jambs() -> None:
    grid = lab_with_door()
    assert connected(grid, LEFT_ROOM, RIGHT_ROOM)
    short = make_wall(grid, DOOR_LINE, 0.1)
    assert short.extension is None
    assert connected(apply_borders(grid, [short]), LEFT_ROOM, RIGHT_ROOM)  # gaps at both jambs
    wall = make_wall(grid, DOOR_LINE, 0.1, extend_m=1.0)
    assert wall.extension is not None and wall.extend_max_m == 1.0
    # Each end reaches the jamb 0.2 m away (the doorway is y 1.2 .. 2.1).
    assert wall.extension.start == pytest.approx(1.4 - DOOR_Y[0], abs=0.03)
    assert wall.extension.end == pytest.approx(DOOR_Y[1] - 1.9, abs=0.03)
    np.testing.assert_allclose(wall.drawn, DOOR_LINE)
    post = apply_borders(grid, [wall])
    assert not connected(post, LEFT_ROOM, RIGHT_ROOM)
    # Exactly the wall's cells changed, to the wall's value; every other cell kept its prior value.
    changed = post.data != grid.data
    cells = wall_cells(grid, wall.polyline, wall.width)
    assert (changed <= cells).all() and (post.data[cells] >= OCCUPIED).all()
    np.testing.assert_array_equal(virtual_mask(grid, [wall]), cells)


def test_an_end_that_finds_no_wall_stays_and_reports_none() -> None:
    grid = lab_with_door()
    wall = make_wall(grid, [[1.0, 1.5], [2.0, 1.5]], 0.1, extend_m=0.5)  # 1 m from the walls
    assert wall.extension == Extension(None, None)
    np.testing.assert_allclose(wall.polyline, [[1.0, 1.5], [2.0, 1.5]])
    assert "no wall within 0.5 m" in spec_of(wall).summary(wall)["detail"]


def test_a_wall_across_a_gap_of_the_depot_map_closes_it() -> None:
    grid = load_map(MAPS / "nav2_bringup" / "depot.yaml")
    # Between two shelf blocks of the real warehouse map, drawn short of both.
    wall = make_wall(grid, [[16.6, 3.2], [17.6, 3.2]], 0.1, extend_m=1.0)
    assert wall.extension is not None and wall.extension.start is not None and wall.extension.end is not None
    below, above = (17.1, 2.9), (17.1, 3.5)
    post = apply_borders(grid, [wall])
    # Within the gap's box (the blocks left and right of it, 0.5 m either side of the wall), no
    # free 4-connected path leads from below the wall to above it any more.
    box = grid.cell_from_world(np.array([[wall.polyline[0, 0], 2.7], [wall.polyline[-1, 0], 3.7]]))
    (c0, r0), (c1, r1) = box.min(axis=0), box.max(axis=0) + 1
    for g, joined in ((grid, True), (post, False)):
        sub = g.data[r0:r1, c0:c1]
        labels, _ = ndimage.label((sub >= 0) & (sub < OCCUPIED_THRESHOLD))
        (bx, by), (ax, ay) = grid.cell_from_world(np.array([below, above])) - np.array([c0, r0])
        assert bool(labels[by, bx] == labels[ay, ax] != 0) is joined


def test_wall_validation() -> None:
    with pytest.raises(BorderError, match="width"):
        Wall(np.array([[0.0, 0.0], [1.0, 0.0]]), width=0.0)
    with pytest.raises(BorderError, match="at least 2 distinct"):
        Wall(np.array([[0.0, 0.0], [0.0, 0.0]]))
    with pytest.raises(BorderError, match="value"):
        Wall(np.array([[0.0, 0.0], [1.0, 0.0]]), value=0)
    with pytest.raises(BorderError, match="both"):
        Wall(np.array([[0.0, 0.0], [1.0, 0.0]]), extend_max_m=1.0)


# -------------------------------------------------------------------------------------- splits


def test_a_split_of_the_lab_keeps_off_the_seed_side_only() -> None:
    grid = build_lab().grid
    # Across the room at x = 2 m, drawn 0.3 m short of the walls: the ends are extended to them.
    split = make_split(grid, [[2.0, 0.3], [2.0, 3.2]], (1.0, 1.5), extend_m=1.0)
    assert split.extension is not None and split.extension.start == pytest.approx(0.3, abs=0.03)
    region = split.region(grid)
    centres = grid.world_from_cell(np.argwhere(region)[:, ::-1])
    assert (centres[:, 0] < 2.0).all() and region.sum() > 4000
    # The region is the seed's whole side: with the other side and the line, all the room's free cells.
    other = make_split(grid, [[2.0, 0.3], [2.0, 3.2]], (4.0, 1.5), extend_m=1.0).region(grid)
    room = free_component(grid, (1.0, 1.5))
    np.testing.assert_array_equal(region | other | (line_cells(grid, split.polyline) & room), room)
    assert not (region & other).any()
    post = apply_borders(grid, [split])
    assert (post.data[region] == OCCUPIED).all()
    np.testing.assert_array_equal(post.data[~region], grid.data[~region])


def test_a_split_that_does_not_reach_the_walls_is_the_leak_error() -> None:
    grid = build_lab().grid
    with pytest.raises(BorderError, match="leaks round an end") as exc:
        make_split(grid, [[2.0, 0.3], [2.0, 3.2]], (1.0, 1.5), extend_m=0.1)
    assert "found no occupied cell within 0.1 m" in str(exc.value)
    # Stored (e.g. in a registry) and fused later, the same split fails the same way.
    loose = Split(np.array([[2.0, 0.3], [2.0, 3.2]]), np.array([1.0, 1.5]))
    with pytest.raises(BorderError, match="leaks"):
        apply_borders(grid, [loose])


def test_a_split_whose_region_reaches_the_map_edge_is_refused() -> None:
    grid = lab_with_door()
    data = grid.data.copy()
    data[:, 0:12] = 0  # knock the left wall and the unknown margin down, to the map's edge
    open_edge = grid.with_data(data)
    with pytest.raises(BorderError, match="edge of the map"):
        make_split(open_edge, [[0.5, 0.3], [0.5, 3.2]], (0.2, 2.2), extend_m=1.0)


def test_a_split_of_the_tb3_sandbox_arena() -> None:
    grid = load_map(MAPS / "nav2_bringup" / "tb3_sandbox.yaml")
    split = make_split(grid, [[-0.5, -0.5], [0.5, -0.5]], (0.0, -1.8), extend_m=5.0)
    region = split.region(grid)
    np.testing.assert_array_equal(region, split_region(grid, split.polyline, split.seed))
    post = apply_borders(grid, [split])
    assert (post.data[region] == OCCUPIED).all() and region.sum() > 2000
    assert connected(post, (0.0, 1.8), (-1.6, 0.6))  # the other side stays one free area


def test_a_split_of_a_willow_corridor_is_the_component_or_says_why_not() -> None:
    grid = load_map(MAPS / "willow_garage" / "willow-2010-02-18-0.10.yaml")
    ys, xs = np.nonzero(passable_cells(grid))
    seed = grid.world_from_cell([[xs[len(xs) // 2], ys[len(ys) // 2]]])[0]
    line = np.array([seed + np.array([-0.5, 0.6]), seed + np.array([0.5, 0.6])])
    try:
        split = make_split(grid, line, seed, extend_m=5.0)
    except BorderError as exc:
        assert "leaks" in str(exc) or "edge" in str(exc)
        return
    post = apply_borders(grid, [split])
    region = split.region(grid)
    assert (post.data[region] == OCCUPIED).all()
    np.testing.assert_array_equal(post.data[~region], grid.data[~region])


# ---------------------------------------------------------------------------------------- zones


def test_a_speed_zone_leaves_the_posterior_and_the_keepout_mask_unchanged() -> None:
    grid = lab_with_door()
    zone = Zone(np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]]), SpeedLimit.parse("30%"))
    post = apply_borders(grid, [zone])
    np.testing.assert_array_equal(post.data, grid.data)
    assert not virtual_mask(grid, [zone]).any()
    (cells, limit), = speed_zones(grid, [zone])
    assert limit == SpeedLimit(30.0, SpeedUnit.PERCENT)
    assert cells.sum() == spec_of(zone).cell_count(grid, zone) == 40 * 40
    assert speed_zones(grid, [zone.replace(enabled=False)]) == []


def test_zone_validation() -> None:
    with pytest.raises(BorderError, match="non-zero area"):
        Zone(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]), SpeedLimit.parse("30%"))
    with pytest.raises(BorderError, match="SpeedLimit"):
        Zone(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), "30%")  # type: ignore[arg-type]
    with pytest.raises(BorderError, match="percentage"):
        SpeedLimit.parse("130%")


# ------------------------------------------------------------------------------------ registry


def every_kind(grid: object) -> list[object]:
    lab = lab_with_door()
    return [
        Border.with_side(np.array([[0.5, 0.5], [1.5, 0.5], [1.5, 1.0]]), KeepOffSide.INSIDE, id="b1"),
        make_wall(lab, DOOR_LINE, 0.15, extend_m=1.0, id="b2", label="door", created=1.5e9, meta={"by": "t"}),
        make_split(lab, [[4.5, 0.3], [4.5, 3.2]], (5.0, 1.5), extend_m=1.0, id="b3", value=90),
        Zone(np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0]]), SpeedLimit.parse("0.25m/s"), id="b4", enabled=False),
        make_wall(lab, [[1.0, 1.5], [2.0, 1.5]], 0.1, extend_m=0.2, id="b5"),  # ends found nothing
    ]


def test_every_kind_round_trips_through_the_registry(tmp_path: Path) -> None:
    grid = lab_with_door()
    borders = every_kind(grid)
    reg = Registry(prior=tmp_path / "lab.yaml")
    for b in borders:
        reg = reg.add(b)  # type: ignore[arg-type]
    path = save_registry(reg, tmp_path / "post.borders.json")
    back = load_registry(path)
    assert [b.kind for b in back.borders] == ["polygon", "wall", "split", "zone", "wall"]
    for a, b in zip(reg.borders, back.borders):
        assert type(a) is type(b)
        assert spec_of(a).to_json(a) == spec_of(b).to_json(b)
        assert (a.id, a.value, a.enabled, a.label, a.created, a.meta) == (b.id, b.value, b.enabled, b.label,
                                                                         b.created, b.meta)
    assert isinstance(back.borders[1], Wall) and back.borders[1].extension == borders[1].extension  # type: ignore[attr-defined]
    assert isinstance(back.borders[4], Wall) and back.borders[4].extension == Extension(None, None)
    np.testing.assert_array_equal(back.posterior(grid).data, reg.posterior(grid).data)
    # Saved again, the file is byte-identical (nothing is lost or reformatted on the way).
    again = save_registry(back, tmp_path / "again.borders.json")
    assert again.read_text() == path.read_text()


@pytest.mark.parametrize(
    ("kind", "edit", "message"),
    [
        ("wall", {"width": -1}, "width"),
        ("wall", {"polyline": [[0, 0]]}, "polyline"),
        ("wall", {"extend": {"max_m": 1.0, "start_m": -2, "end_m": None}}, "start_m"),
        ("split", {"seed": [1]}, "seed"),
        ("zone", {"speed_limit": "fast"}, "speed_limit"),
        ("zone", {"speed_limit": None}, "speed_limit"),
    ],
)
def test_bad_registry_entries_name_the_entry_and_key(
    tmp_path: Path, kind: str, edit: dict[str, object], message: str
) -> None:
    reg = Registry(prior=tmp_path / "lab.yaml")
    for b in every_kind(None):
        reg = reg.add(b)  # type: ignore[arg-type]
    path = save_registry(reg, tmp_path / "post.borders.json")
    doc = json.loads(path.read_text())
    index = next(i for i, e in enumerate(doc["borders"]) if e["kind"] == kind)
    doc["borders"][index].update(edit)
    path.write_text(json.dumps(doc))
    with pytest.raises(RegistryError, match=rf"borders\[{index}\]") as exc:
        load_registry(path)
    assert message in str(exc.value)


def test_a_format_2_registry_written_before_the_kinds_still_loads(tmp_path: Path) -> None:
    shutil.copy(MAPS / "nav2_bringup" / "tb3_sandbox.yaml", tmp_path)
    shutil.copy(MAPS / "nav2_bringup" / "tb3_sandbox.pgm", tmp_path)
    old = tmp_path / "post.borders.json"
    shutil.copy(DATA / "registry" / "format2_before_kinds.borders.json", old)
    reg = load_registry(old)
    assert reg.notes == ()  # same format version: nothing to migrate
    assert [b.kind for b in reg.borders] == ["polygon", "polygon"]
    a, b = reg.borders
    assert isinstance(a, Border) and a.side is KeepOffSide.INSIDE and a.value == 100
    assert isinstance(b, Border) and b.side is KeepOffSide.OUTSIDE and b.value == 60
    grid = load_map(tmp_path / "tb3_sandbox.yaml")
    # New kinds are added beside the old polygons and everything saves and loads again.
    reg = reg.add(make_wall(grid, [[-0.6, -0.05], [-0.5, -0.05]], 0.1, extend_m=1.5))
    back = load_registry(save_registry(reg, tmp_path / "post2.borders.json"))
    assert [x.kind for x in back.borders] == ["polygon", "polygon", "wall"]
    np.testing.assert_array_equal(back.posterior(grid).data, reg.posterior(grid).data)


# ----------------------------------------------------------------------------- listing, drawing


def test_summaries_say_what_each_kind_does() -> None:
    rows = borders_summary(every_kind(None))  # type: ignore[arg-type]
    by_id = {r["id"]: r for r in rows}
    assert by_id["b1"]["side"] == "inside" and by_id["b1"]["detail"].startswith("seed (")
    assert by_id["b2"]["side"] == "line" and "width 0.15 m" in by_id["b2"]["detail"]
    assert "ends extended 0.20 m / 0.20 m" in by_id["b2"]["detail"]
    assert by_id["b3"]["side"] == "seed" and by_id["b3"]["area_m2"] is None
    assert "side of (5.00, 1.50)" in by_id["b3"]["detail"]
    assert by_id["b4"]["side"] == "inside" and by_id["b4"]["detail"] == "speed limit 0.25m/s"
    assert by_id["b4"]["enabled"] is False


def test_ros_markers_draw_every_kind() -> None:
    borders = every_kind(None)
    specs = border_marker_specs(borders)
    lines = [s for s in specs if s.ns == "borders"]
    assert [s.shape for s in lines] == [MarkerShape.LINE_STRIP] * len(borders)
    # The polygon and the zone are closed again; walls and splits stay open; a wall has its width.
    assert np.array_equal(lines[0].points[0], lines[0].points[-1])
    assert np.array_equal(lines[3].points[0], lines[3].points[-1])
    assert not np.array_equal(lines[1].points[0], lines[1].points[-1])
    assert lines[1].scale == pytest.approx(0.15)
    np.testing.assert_allclose(lines[2].points, borders[2].polyline)  # type: ignore[attr-defined]
    seeds = {s.id for s in specs if s.ns == "border_seeds"}
    assert seeds == {0, 2}  # the polygon's and the split's; walls and zones have none
    assert lines[3].rgba != lines[0].rgba  # a zone is not drawn as a keep-off area


def test_every_kind_replaces_its_fields_keeps_its_own_meta_and_is_checked_again() -> None:
    line = np.array([[0.0, 0.0], [1.0, 0.0]])
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    kinds = [
        Border(square, np.array([0.5, 0.5]), meta={"note": "a"}),
        Wall(line, meta={"note": "a"}),
        Split(line, np.array([0.5, 0.5]), meta={"note": "a"}),
        Zone(square, SpeedLimit.parse("50%"), meta={"note": "a"}),
    ]
    for item in kinds:
        copy = item.replace(id="b9", label="new")
        assert type(copy) is type(item) and copy.id == "b9" and copy.label == "new" and item.id == ""
        copy.meta["note"] = "b"
        assert item.meta == {"note": "a"}
        with pytest.raises(BorderError, match="value"):
            item.replace(value=0)
