"""Teaching open curves in the simulator: scenarios with ``kind:``, the teacher models walking an
open line and showing red beside it (split) or where it stopped (wall), the session's decision."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from kinds_helpers import DOOR_Y, LEFT_ROOM, PARTITION_X, RIGHT_ROOM, connected, lab_with_door

from virtual_borders import Split, Wall
from virtual_borders.errors import ConfigError
from virtual_borders.sim.runner import run_scenario
from virtual_borders.sim.scenario import scenario_from_dict

# Across the lab at x = 3.5 m, 0.5 m short of the bottom wall and 0.6 m short of the top one.
LINE = [[3.5, 0.5], [3.5, 2.9]]


def scenario(kind: str, style: str = "walk", **extra: Any) -> dict[str, Any]:
    doc: dict[str, Any] = {
        "map": "lab",
        "kind": kind,
        "border": LINE,
        "start_pose": [4.5, 1.0, math.pi],
        "interface": "ideal",
        "teacher": {"style": style},
        "seed": 3,
    }
    doc.update(extra)
    return doc


@pytest.mark.parametrize("style", ["walk", "guide"])
def test_teaching_a_split_in_the_simulator(style: str) -> None:
    result = run_scenario(scenario_from_dict(scenario("split", style, keep_off="left")))
    assert result.success, result.reason
    border = result.border
    assert isinstance(border, Split) and result.side_correct
    # The learned region is the room left of the line, as the true one.
    assert result.region_iou > 0.9
    truth = result.true_border
    assert isinstance(truth, Split)
    region = border.region(result.prior)
    centres = result.prior.world_from_cell(np.argwhere(region)[:, ::-1])
    assert np.median(centres[:, 0]) < 3.5
    assert result.border_deviation_m is not None and result.border_deviation_m[0] < 0.15


def test_teaching_a_wall_in_the_simulator() -> None:
    result = run_scenario(scenario_from_dict(scenario("wall")))
    assert result.success, result.reason
    assert isinstance(result.border, Wall) and result.side_correct
    # Extended to both walls of the room: no free 4-connected path from left to right any more.
    from scipy import ndimage

    post = result.posterior.data
    labels, _ = ndimage.label((post >= 0) & (post < 65))
    (lx, ly), (rx, ry) = result.prior.cell_from_world(np.array([[2.5, 1.5], [4.5, 1.5]]))
    assert labels[ly, lx] != labels[ry, rx]


def test_a_wall_across_the_depot_shelf_gap_is_taught_and_closes_it() -> None:
    """The 1.65 m gap between two shelf blocks of the depot map, whose insides load as free behind
    a one-cell outline. Before, the person carried the cube on past the line's end into the block,
    where the jamb hid it, and the recording never ended; and the robot's part of the line (from
    its start to where it stopped short of the cube at the far jamb, about 0.45 m) was too short
    to count as an open line."""
    from virtual_borders.evaluation.lines import LINE_BORDERS, line_scenario, opening_closed

    gap = next(b for b in LINE_BORDERS if b.name == "depot_wall_shelf_gap")
    result = run_scenario(scenario_from_dict(line_scenario(gap, 0, "ideal", "walk")))
    assert result.success, result.reason
    assert isinstance(result.border, Wall)
    assert gap.probes is not None and gap.box is not None
    assert opening_closed(result.prior, result.posterior, gap.probes, gap.box)
    # The drawn part is where the robot went; the ends reach the jambs (x 16.05 and 17.7 m).
    ends = result.border.polyline[[0, -1], 0]
    assert ends.min() == pytest.approx(16.05, abs=0.06) and ends.max() == pytest.approx(17.7, abs=0.06)


@pytest.mark.parametrize("seed", [0, 3])
def test_a_wall_across_a_doorway_is_taught_with_the_cube(tmp_path: Path, seed: int) -> None:
    """A 0.9 m doorway in a partition, the real marker interface on rendered frames. Led to one
    side of the doorway, the robot hardly moves while the person carries the cube to the other
    jamb: the line runs from where the robot stood when blue was shown to where red was first
    shown, and its ends reach the jambs. Before, the recording was no open line (under 1 m) and
    the teaching failed as a path around no area."""
    from virtual_borders.io.mapfile import save_map

    prior = save_map(lab_with_door(), tmp_path / "lab_door.yaml")
    x = 0.5 * (PARTITION_X[0] + PARTITION_X[1])
    doc = {
        "name": "doorway", "map": str(prior), "kind": "wall",
        "border": [[x, DOOR_Y[0] + 0.15], [x, DOOR_Y[1] - 0.15]],
        "start_pose": [4.0, DOOR_Y[0] + 0.1 * seed - 0.05, 0.75 * math.pi],
        "interface": "markers", "teacher": {"style": "walk"}, "seed": seed, "time_limit_s": 200,
    }
    result = run_scenario(scenario_from_dict(doc))
    assert result.success, result.reason
    assert isinstance(result.border, Wall)
    assert connected(result.prior, LEFT_ROOM, RIGHT_ROOM)
    assert not connected(result.posterior, LEFT_ROOM, RIGHT_ROOM)


def test_red_between_on_the_line_and_beside_it_fails_as_ambiguous() -> None:
    doc = scenario("split", keep_off="left", teacher={"style": "walk", "line_keep_off_offset_m": 0.3})
    result = run_scenario(scenario_from_dict(doc))
    assert not result.success
    assert result.reason.startswith("failed:") and "ambiguous" in result.reason


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        ({"kind": "split"}, "left or right"),
        ({"kind": "split", "keep_off": "inside"}, "left or right"),
        ({"kind": "wall", "keep_off": "left"}, "a wall keeps off its line"),
        ({"kind": "curve"}, "polygon, wall or split"),
        ({"kind": "wall", "border": [[1.0, 1.0], [1.2, 1.1]]}, "at least 1 m from its start, or 0.3 m"),
        ({"kind": "wall", "border": [[1.0, 1.0], [1.6, 1.0], [1.6, 1.6], [1.2, 1.4]]}, "nearly straight"),
    ],
)
def test_line_scenario_errors_name_the_key(extra: dict[str, Any], words: str) -> None:
    doc = scenario("wall")
    doc.update(extra)
    with pytest.raises(ConfigError, match=words):
        scenario_from_dict(doc)


def test_the_line_border_table_scores_splits_and_walls(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from virtual_borders.cli import main
    from virtual_borders.evaluation.lines import LINE_BORDERS, evaluate_lines, line_table, opening_closed

    assert len(LINE_BORDERS) >= 5 and {b.kind for b in LINE_BORDERS} == {"split", "wall"}
    # A split of a real map, and a wall across a real gap judged within its box (the depot ships
    # in the package: a fresh clone finds it).
    picked = tuple(b for b in LINE_BORDERS if b.name in ("tb3_split_arena", "depot_wall_aisle_east"))
    assert len(picked) == 2
    rows = evaluate_lines(trials=1, borders=picked)
    by = {r.border: r for r in rows}
    assert by["tb3_split_arena"].success and by["tb3_split_arena"].region_iou > 0.8
    assert by["depot_wall_aisle_east"].success and by["depot_wall_aisle_east"].closed is True
    dev = by["depot_wall_aisle_east"].deviation_m
    assert dev is not None and dev[1] < 0.2
    table = line_table(rows)
    assert "| tb3_split_arena | split | 1 | 1 / 1 |" in table
    assert "| depot_wall_aisle_east | wall | 1 | 1 / 1 | – | 1 / 1 |" in table
    # The probe rule: an unchanged map closes nothing.
    from virtual_borders.sim.lab import build_lab

    lab = build_lab().grid
    assert not opening_closed(lab, lab, ((3.0, 1.5), (5.0, 1.5)))
    # The command writes the table and the CSV (a 1-trial run of every border is too slow here:
    # --trials 0 is refused before any work).
    assert main(["evaluate-lines", "--trials", "0", "--out", str(tmp_path)]) == 2
    assert "--trials" in capsys.readouterr().err


def test_every_wall_of_the_line_table_has_an_open_opening_on_its_prior() -> None:
    # A wall whose probes were not joined on the prior (a probe on a shelf, a box that misses the
    # gap) would score "not closed" whatever was taught; the definitions are checked here.
    from virtual_borders import load_map
    from virtual_borders.core.grid import OCCUPIED
    from virtual_borders.evaluation.lines import LINE_BORDERS, map_reference, opening_closed
    from virtual_borders.sim.lab import build_lab

    walls = [b for b in LINE_BORDERS if b.kind == "wall"]
    assert any(b.box is not None for b in walls) and any(b.box is None for b in walls)
    for b in walls:
        assert b.probes is not None, b.name
        grid = build_lab().grid if b.map == "lab" else load_map(map_reference(b.map))
        # Against a map with every cell occupied, "closed" means exactly "joined on the prior".
        blocked = grid.with_data(np.full_like(grid.data, OCCUPIED))
        assert opening_closed(grid, blocked, b.probes, b.box), b.name


def test_the_local_opening_probe_on_the_depot_shelf_gap() -> None:
    # The gap between two shelf blocks of the depot: a wall across it, extended to both jambs,
    # closes it within the gap's box, though the hall stays connected round the shelves (the
    # whole-map rule calls it open); the same wall not extended, 0.55 m short of one jamb, does
    # not close it; the unchanged map closes nothing.
    from virtual_borders import apply_borders, load_map, make_wall
    from virtual_borders.evaluation.lines import LINE_BORDERS, map_reference, opening_closed

    gap = next(b for b in LINE_BORDERS if b.name == "depot_wall_shelf_gap")
    assert gap.probes is not None and gap.box is not None
    prior = load_map(map_reference(gap.map))
    assert prior.resolution == pytest.approx(0.05)
    line = [list(p) for p in gap.line]
    wall = make_wall(prior, line, 0.1, extend_m=1.0)
    assert wall.extension is not None and wall.extension.start is not None and wall.extension.end is not None
    closed = apply_borders(prior, [wall])
    assert opening_closed(prior, closed, gap.probes, gap.box) is True
    assert opening_closed(prior, closed, gap.probes) is False
    short = apply_borders(prior, [make_wall(prior, line, 0.1)])
    assert opening_closed(prior, short, gap.probes, gap.box) is False
    assert opening_closed(prior, prior, gap.probes, gap.box) is False
    with pytest.raises(ValueError, match="box"):
        opening_closed(prior, closed, gap.probes, (20.0, 2.7, 21.0, 3.7))


def test_with_lines_off_an_open_recording_fails_instead_of_becoming_a_line() -> None:
    # Lines are opt-in: a person teaching an area who stops 1 m or more from the start must get
    # a failure, not a wall or split reported as done (six novice trials of a full evaluation
    # became lines before). A line scenario turns them on; here they are switched off again.
    doc = scenario("wall")
    sc = scenario_from_dict(doc)
    import dataclasses

    sc = dataclasses.replace(sc, teaching=dataclasses.replace(
        sc.teaching, lines=dataclasses.replace(sc.teaching.lines, enabled=False)))
    result = run_scenario(sc)
    assert not result.success
    assert result.border is None
    assert result.posterior == result.prior


@pytest.mark.parametrize("kind", ["split", "wall"])
def test_the_robot_backs_off_a_taught_line_before_it_is_merged(kind: str) -> None:
    # The robot ends a line standing at its end, on or next to the cells just kept off; it must
    # leave them (radius + margin) before the line is merged, as it does for a polygon. Before,
    # a line was merged at once with a note that the robot stood on its cells.
    from virtual_borders.core.fusion import virtual_mask

    extra = {"keep_off": "left"} if kind == "split" else {}
    result = run_scenario(scenario_from_dict(scenario(kind, **extra)))
    assert result.success, result.reason
    assert result.reason == "done: border taught", result.reason
    cfg = result.scenario.teaching
    need = cfg.controller.robot_radius_m + cfg.back_off_margin_m
    kept = virtual_mask(result.prior, [result.border])  # type: ignore[list-item]
    centres = result.prior.world_from_cell(np.argwhere(kept)[:, ::-1])
    end = result.true_path[-1, 1:3]
    clear = float(np.min(np.hypot(*(centres - end).T))) - 0.5 * result.prior.resolution
    # The session backs off by its estimated pose (3 cm localization error), so allow that.
    assert clear >= need - 0.05, (clear, need)
