"""The editor page in a real browser: drawing with mouse clicks, toggling, removing, labels,
keyboard, errors, downloads and changes made elsewhere."""

from __future__ import annotations

import io
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from virtual_borders.core.border import Border, KeepOffSide
from virtual_borders.core.fusion import apply_borders
from virtual_borders.io.mapfile import load_map
from virtual_borders.io.nav2 import keepout_mask

from .conftest import Editor, click_polygon, close_enough, open_page, screen_of, screen_pixel_m

# A quadrilateral well inside the rotated test map (map frame, metres).
QUAD = [(3.0, 0.0), (4.5, 0.3), (4.3, 1.6), (2.9, 1.4)]


def _rows(page: Any) -> list[str]:
    return list(page.eval_on_selector_all("#borders tbody tr", "rows => rows.map(r => r.dataset.id)"))


def _wait_rows(page: Any, n: int) -> None:
    page.wait_for_function(f"document.querySelectorAll('#borders tbody tr').length === {n}")


def _check_bundle(ed: Editor) -> Any:
    """The files on disk are exactly prior + registry (cell for cell), the mask too."""
    ws = ed.open()
    prior = load_map(ed.prior)
    expected = apply_borders(prior, ws.borders)
    posterior = load_map(ed.posterior)
    assert np.array_equal(posterior.data, expected.data)
    assert posterior.origin == prior.origin and posterior.resolution == prior.resolution
    assert ws.paths is not None
    mask = load_map(ws.paths.keepout)
    assert np.array_equal(mask.data, keepout_mask(prior, ws.borders).data)
    return ws


def test_draw_keep_off_polygon_with_clicks_saves_the_bundle(editor: Editor, page: Any) -> None:
    grid = load_map(editor.prior)
    open_page(page, editor.url)
    page.click("#btn-draw")
    click_polygon(page, grid, QUAD)
    _wait_rows(page, 1)
    ws = _check_bundle(editor)
    (b,) = ws.borders
    assert isinstance(b, Border)
    assert b.source == "drawn" and b.side is KeepOffSide.INSIDE and b.enabled
    # The vertices landed where they were clicked: the page's map frame (origin rotated by 0.3 rad,
    # rows flipped) matches the grid's, to within a screen pixel.
    assert close_enough(b.polygon, QUAD, 1.5 * screen_pixel_m(page, grid))
    changed = np.count_nonzero(load_map(editor.posterior).data != grid.data)
    assert changed > 100  # the border really kept cells off
    assert page.inner_text("#status").startswith("added border b1")


def test_cursor_shows_map_frame_metres(editor: Editor, page: Any) -> None:
    grid = load_map(editor.prior)
    open_page(page, editor.url)
    target = (4.0, 1.0)
    page.mouse.move(*screen_of(page, grid, target))
    text = page.inner_text("#cursor")
    x, y = (float(t.split()[1]) for t in text.split(","))
    assert close_enough((x, y), target, 1.5 * screen_pixel_m(page, grid))


def test_outside_by_toggle_and_seed_point(editor: Editor, page: Any) -> None:
    grid = load_map(editor.prior)
    open_page(page, editor.url)
    page.check("input[name=side][value=outside]")
    page.click("#btn-draw")
    click_polygon(page, grid, QUAD)
    _wait_rows(page, 1)
    page.check("input[name=side][value=seed]")
    page.click("#btn-draw")
    small = [(2.0, -0.5), (2.6, -0.5), (2.6, 0.1), (2.0, 0.1)]
    click_polygon(page, grid, small)
    page.mouse.click(*screen_of(page, grid, (2.3, -0.2)))  # the seed: inside
    _wait_rows(page, 2)
    ws = _check_bundle(editor)
    sides = [b.side for b in ws.borders]  # type: ignore[attr-defined]
    assert sides == [KeepOffSide.OUTSIDE, KeepOffSide.INSIDE]
    assert page.inner_text("#borders tbody tr[data-id=b1] td:nth-child(3)") == "outside"


def test_toggle_off_and_on(editor: Editor, page: Any) -> None:
    ws = editor.open()
    ws.add(Border.with_side(QUAD, KeepOffSide.INSIDE, source="cli"))
    prior = load_map(editor.prior)
    open_page(page, editor.url)
    _wait_rows(page, 1)
    box = "#borders tbody tr[data-id=b1] input.enabled"
    page.uncheck(box)
    page.wait_for_function("document.querySelector('#borders tbody tr[data-id=b1]').classList.contains('disabled')")
    ws = _check_bundle(editor)
    assert not ws.borders[0].enabled
    assert np.array_equal(load_map(editor.posterior).data, prior.data)
    assert page.eval_on_selector("g.b[data-id=b1]", "g => g.classList.contains('disabled')")
    page.check(box)
    page.wait_for_function("!document.querySelector('#borders tbody tr[data-id=b1]').classList.contains('disabled')")
    ws = _check_bundle(editor)
    assert ws.borders[0].enabled
    assert not np.array_equal(load_map(editor.posterior).data, prior.data)


def test_remove_and_ctrl_z_undo(editor: Editor, page: Any) -> None:
    ws = editor.open()
    ws.add(Border.with_side(QUAD, KeepOffSide.INSIDE, source="cli"))
    ws.add(Border.with_side([(2.0, -0.5), (2.6, -0.5), (2.6, 0.1)], KeepOffSide.INSIDE, source="cli"))
    open_page(page, editor.url)
    _wait_rows(page, 2)
    page.click("#borders tbody tr[data-id=b1] button.remove")
    _wait_rows(page, 1)
    assert [b.id for b in _check_bundle(editor).borders] == ["b2"]
    page.locator("#map").focus()
    page.keyboard.press("Control+z")
    _wait_rows(page, 0)
    assert _check_bundle(editor).borders == ()
    assert page.inner_text("#status").startswith("removed border b2")


def test_escape_cancels_and_ctrl_z_drops_a_vertex(editor: Editor, page: Any) -> None:
    grid = load_map(editor.prior)
    open_page(page, editor.url)
    page.click("#btn-draw")
    click_polygon(page, grid, QUAD[:3], close=False)
    assert page.evaluate("vb.drawing.points.length") == 3
    page.keyboard.press("Control+z")
    assert page.evaluate("vb.drawing.points.length") == 2
    page.keyboard.press("Escape")
    assert page.evaluate("vb.drawing") is None
    page.mouse.click(*screen_of(page, grid, QUAD[3]))  # not drawing any more: no vertex, no border
    assert editor.open().borders == ()


def test_rename_label(editor: Editor, page: Any) -> None:
    editor.open().add(Border.with_side(QUAD, KeepOffSide.INSIDE, source="cli"))
    open_page(page, editor.url)
    _wait_rows(page, 1)
    page.fill("#borders tbody tr[data-id=b1] input.label", "carpet")
    page.keyboard.press("Enter")
    page.wait_for_function("document.getElementById('status').textContent.startsWith('labelled')")
    assert editor.open().borders[0].label == "carpet"


def test_bad_polygon_shows_the_one_line_error(editor: Editor, page: Any) -> None:
    grid = load_map(editor.prior)
    open_page(page, editor.url)
    # A triangle a few screen pixels wide around a cell corner: it holds no cell centre.
    corner = tuple(grid.world_from_grid([[40.0, 30.0]])[0])
    page.mouse.move(*screen_of(page, grid, corner))  # type: ignore[arg-type]
    page.mouse.wheel(0, -600)  # zoom in about the corner
    page.wait_for_timeout(200)
    cx, cy = screen_of(page, grid, corner)  # type: ignore[arg-type]
    assert 3.5 * screen_pixel_m(page, grid) < 0.7 * grid.resolution
    page.click("#btn-draw")
    for dx, dy in ((-2.5, -2.5), (2.5, -2.5), (0.0, 2.5), (-2.5, -2.5)):
        page.mouse.click(cx + dx, cy + dy)
    page.wait_for_function("document.getElementById('status').classList.contains('error')")
    assert page.inner_text("#status") == (
        "error: polygon: the polygon covers no cell centre (smaller than a cell of 0.05 m) of the map; "
        "nothing written"
    )
    assert editor.open().borders == ()


def test_hover_highlights_row_and_shape(editor: Editor, page: Any) -> None:
    editor.open().add(Border.with_side(QUAD, KeepOffSide.INSIDE, source="cli"))
    open_page(page, editor.url)
    _wait_rows(page, 1)
    page.hover("#borders tbody tr[data-id=b1] td:first-child")
    assert page.eval_on_selector("g.b[data-id=b1]", "g => g.classList.contains('hover')")
    page.mouse.move(5, 5)
    grid = load_map(editor.prior)
    page.mouse.move(*screen_of(page, grid, (3.7, 0.8)))  # inside the quadrilateral
    assert page.eval_on_selector("#borders tbody tr[data-id=b1]", "r => r.classList.contains('hover')")


def test_change_made_by_the_cli_shows_up(editor: Editor, page: Any) -> None:
    editor.open().add(Border.with_side(QUAD, KeepOffSide.INSIDE, source="cli"))
    open_page(page, editor.url)
    _wait_rows(page, 1)
    subprocess.run([sys.executable, "-m", "virtual_borders.cli", "borders", "disable", "b1", "--map",
                    str(editor.posterior)], check=True, capture_output=True)
    page.wait_for_function("document.querySelector('#borders tbody tr[data-id=b1]').classList.contains('disabled')")


def test_downloads_are_the_bundle(editor: Editor, page: Any) -> None:
    editor.open().add(Border.with_side(QUAD, KeepOffSide.INSIDE, source="cli"))
    open_page(page, editor.url)
    _wait_rows(page, 1)
    ws = editor.open()
    assert ws.paths is not None
    for link, files in (("#dl-posterior", (ws.paths.posterior, ws.paths.posterior.with_suffix(".pgm"))),
                        ("#dl-keepout", (ws.paths.keepout, ws.paths.keepout.with_suffix(".pgm"),
                                         ws.paths.keepout_params))):
        with page.expect_download() as info:
            page.click(link)
        data = Path(info.value.path()).read_bytes()
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            assert sorted(z.namelist()) == sorted(f.name for f in files)
            for f in files:
                assert z.read(f.name) == Path(f).read_bytes(), f.name
