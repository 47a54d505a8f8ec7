"""Walls, splits and speed zones drawn in a real browser (Debian's chromium) with mouse clicks,
checked against the core cell for cell: a wall with its ends extended, a split shown before it is
saved, a speed zone with its mask, and a split that leaks refused with the core's one line."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.core.kinds.split import Split
from virtual_borders.core.kinds.wall import DEFAULT_WALL_WIDTH_M, Wall
from virtual_borders.core.kinds.zone import SpeedUnit, Zone
from virtual_borders.core.lines import split_region, wall_cells
from virtual_borders.io.mapfile import load_map
from virtual_borders.io.speedmask import speed_mask

from .conftest import Editor, close_enough, open_page, screen_of, screen_pixel_m
from .test_page import _check_bundle, _wait_rows


def at(grid: OccupancyGrid, u: float, v: float) -> tuple[float, float]:
    """Map-frame metres of the continuous cell coordinate (u, v): the test map is rotated, so
    points chosen in cells keep the lines square to its walls."""
    x, y = grid.world_from_grid(np.array([[u, v]], dtype=np.float64))[0]
    return float(x), float(y)


def _click(page: Any, grid: OccupancyGrid, points: list[tuple[float, float]]) -> None:
    for p in points:
        page.mouse.click(*screen_of(page, grid, p))


def _choose(page: Any, kind: str) -> None:
    page.check(f"input[name=kind][value={kind}]")
    page.click("#btn-draw")


def _registry_bytes(ed: Editor) -> bytes:
    ws = ed.open()
    assert ws.paths is not None
    return Path(ws.paths.registry).read_bytes()


def test_draw_a_wall_extended_to_the_walls(editor: Editor, page: Any) -> None:
    grid = load_map(editor.prior)
    open_page(page, editor.url)
    page.check("input[name=kind][value=wall]")
    # The width field starts at the CLI's default (one home: the core).
    assert float(page.input_value("#opt-width")) == DEFAULT_WALL_WIDTH_M
    page.fill("#opt-width", "0.2")
    page.check("#opt-extend")
    page.click("#btn-draw")
    # Across the room's short side, stopping short of both walls (rows 0 and 79 are occupied).
    line = [at(grid, 60.5, 10.0), at(grid, 60.5, 70.0)]
    _click(page, grid, line)
    page.keyboard.press("Enter")
    _wait_rows(page, 1)
    ws = _check_bundle(editor)
    (wall,) = ws.borders
    assert isinstance(wall, Wall) and wall.source == "drawn" and wall.width == 0.2
    assert close_enough(wall.drawn, line, 1.5 * screen_pixel_m(page, grid))
    # Both ends found the frame's walls: about 9 cells each way, reported in the page's message.
    assert wall.extension is not None and wall.extension.start is not None and wall.extension.end is not None
    assert 0.3 < wall.extension.start < 0.5 and 0.3 < wall.extension.end < 0.5
    assert "ends extended" in page.inner_text("#status")
    cells = wall_cells(grid, wall.polyline, 0.2)
    posterior = load_map(editor.posterior)
    assert np.all(posterior.data[cells] == 100)
    assert np.array_equal(posterior.data[~cells], grid.data[~cells])
    # The column of cells under the wall is closed from wall to wall: nothing free is left in it.
    assert not np.any(posterior.data[1:-1, 60] == 0)
    # The width is edited in the list, through the same save.
    page.fill("#borders tbody tr[data-id=b1] input.width", "0.3")
    page.keyboard.press("Enter")
    page.wait_for_function("document.getElementById('status').textContent.startsWith('changed border b1')")
    ws = _check_bundle(editor)
    assert ws.borders[0].width == 0.3  # type: ignore[attr-defined]


def test_draw_a_split_with_its_seed_shown_before_saving(editor: Editor, page: Any) -> None:
    grid = load_map(editor.prior)
    open_page(page, editor.url)
    _choose(page, "split")
    line = [at(grid, 80.5, 5.0), at(grid, 80.5, 75.0)]
    _click(page, grid, line)
    page.keyboard.press("Enter")
    seed = at(grid, 100.0, 40.0)  # the smaller side, to the right of the line
    _click(page, grid, [seed])
    page.wait_for_selector("#confirm:not([hidden])")
    # Shown, not saved: the region is on the map, the registry still empty.
    assert page.locator("#layer-regions image.preview").count() == 1
    assert editor.open().borders == ()
    region = split_region(grid, page.evaluate("vb.drawing.preview.data.drawing.outlines[0].points"), seed)
    assert page.evaluate("vb.drawing.preview.data.cells") == int(np.count_nonzero(region))
    page.click("#btn-confirm")
    _wait_rows(page, 1)
    ws = _check_bundle(editor)
    (split,) = ws.borders
    assert isinstance(split, Split) and split.source == "drawn"
    assert close_enough(split.seed, seed, 1.5 * screen_pixel_m(page, grid))
    kept = split.region(grid)
    assert np.array_equal(kept, region)
    # Kept off: the right-hand room (columns 81..118), nothing left of the line.
    assert kept[1:-1, 82:-1].all() and not kept[:, :80].any()
    posterior = load_map(editor.posterior)
    assert np.all(posterior.data[kept] == 100)
    # The saved split's region is drawn from the server's image.
    page.wait_for_selector("#layer-regions image.region[data-id=b1]")


def test_draw_a_speed_zone_and_change_its_limit(editor: Editor, page: Any) -> None:
    grid = load_map(editor.prior)
    open_page(page, editor.url)
    assert page.locator("#dl-speed").is_hidden()
    page.check("input[name=kind][value=zone]")
    page.fill("#opt-limit", "40")
    page.select_option("#opt-unit", "%")
    page.click("#btn-draw")
    quad = [at(grid, 40.0, 10.0), at(grid, 70.0, 10.0), at(grid, 70.0, 30.0), at(grid, 40.0, 30.0)]
    _click(page, grid, [*quad, quad[0]])
    _wait_rows(page, 1)
    ws = _check_bundle(editor)
    (zone,) = ws.borders
    assert isinstance(zone, Zone) and zone.limit.value == 40 and zone.limit.unit is SpeedUnit.PERCENT
    # A speed zone keeps nothing off: the posterior is the prior, cell for cell.
    assert np.array_equal(load_map(editor.posterior).data, grid.data)
    assert ws.paths is not None
    mask = load_map(ws.paths.speed)
    expected, _ = speed_mask(grid, [(zone.cells(grid), zone.limit)])
    assert np.array_equal(mask.data, expected.data) and set(np.unique(mask.data)) == {0, 40}
    assert page.inner_text("#borders tbody tr[data-id=b1] td:nth-child(3)") == "limits speed"
    assert page.text_content("#layer-labels text") == "40%"
    assert page.locator("#dl-speed").is_visible()
    # Mixing units is refused with the speed mask's own error; nothing is written.
    before = _registry_bytes(editor)
    page.fill("#borders tbody tr[data-id=b1] input.limit", "0.3m/s")
    page.keyboard.press("Enter")  # one zone alone may change its unit
    page.wait_for_function("document.getElementById('status').textContent.startsWith('changed border b1')")
    assert str(editor.open().borders[0].limit) == "0.3m/s"  # type: ignore[attr-defined]
    page.fill("#opt-limit", "50")
    page.click("#btn-draw")
    small = [at(grid, 90.0, 50.0), at(grid, 110.0, 50.0), at(grid, 110.0, 70.0)]
    before = _registry_bytes(editor)
    _click(page, grid, [*small, small[0]])
    page.wait_for_function("document.getElementById('status').classList.contains('error')")
    assert page.inner_text("#status") == (
        "error: speed_limit: speed zones: cannot mix % and m/s limits in one mask (Nav2's mask has one type); "
        "nothing written"
    )
    assert _registry_bytes(editor) == before


def test_a_split_that_leaks_is_refused_and_nothing_is_written(editor: Editor, page: Any) -> None:
    grid = load_map(editor.prior)
    open_page(page, editor.url)
    page.check("input[name=kind][value=split]")
    page.fill("#opt-split-extend", "0")  # as drawn: the line ends in the middle of the room
    page.click("#btn-draw")
    _click(page, grid, [at(grid, 60.5, 30.0), at(grid, 60.5, 50.0)])
    page.keyboard.press("Enter")
    before = _registry_bytes(editor)
    _click(page, grid, [at(grid, 70.0, 40.0)])
    page.wait_for_function("document.getElementById('status').classList.contains('error')")
    assert page.inner_text("#status") == (
        "error: line: split: the region from the seed leaks round an end of the line to its other side; "
        "extend the line's ends to the walls (the line's start and end found no occupied cell within 0 m); "
        "nothing written"
    )
    assert page.locator("#confirm").is_hidden()
    assert page.locator("#layer-regions image").count() == 0
    page.keyboard.press("Enter")  # nothing to save: the refused split is not kept
    assert _registry_bytes(editor) == before and editor.open().borders == ()
    assert np.array_equal(load_map(editor.posterior).data, grid.data)
