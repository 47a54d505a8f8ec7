"""Regenerate the README's screenshots of the web page (editor, every border kind, live teaching).

Run: .venv/bin/python docs/web/screenshots.py [editor] [kinds] [live]   (default all; needs
Debian's chromium)
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from virtual_borders.cli.web import start_live
from virtual_borders.core.border import Border, KeepOffSide
from virtual_borders.core.kinds.split import make_split
from virtual_borders.core.kinds.wall import make_wall
from virtual_borders.core.kinds.zone import SpeedLimit, Zone
from virtual_borders.io.mapfile import save_map
from virtual_borders.io.workspace import Workspace
from virtual_borders.sim.scenario import demo_scenario
from virtual_borders.web.backend import EditorBackend
from virtual_borders.web.server import serve_in_thread

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
WILLOW = ROOT / "tests/data/maps/willow_garage/willow-2010-02-18-0.10.yaml"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run"]


def screen(page, grid, p):
    """Where map point ``p`` is on screen: the image element's box and the grid's cell frame."""
    box = page.eval_on_selector("#img-overview", "e => { const r = e.getBoundingClientRect(); "
                                "return [r.left, r.top, r.width, r.height]; }")
    u, v = grid.grid_from_world(np.array([p]))[0]
    return box[0] + u * box[2] / grid.width, box[1] + (grid.height - v) * box[3] / grid.height


def editor(browser, tmp: Path) -> None:
    ws = Workspace.open(WILLOW, tmp / "willow_taught.yaml", autosave=True)
    ws.add(Border.with_side([(14.0, 20.0), (20.0, 20.0), (20.0, 24.5), (14.0, 24.5)], KeepOffSide.INSIDE,
                            source="cli", label="lab bench", created=time.time() - 7200))
    ws.add(Border.with_side([(30.0, 10.0), (38.0, 10.5), (37.0, 17.0), (29.0, 16.0)], KeepOffSide.OUTSIDE,
                            source="teaching", label="demo area", created=time.time() - 3600))
    b = ws.add(Border.with_side([(8.0, 34.0), (12.0, 34.0), (10.0, 38.0)], KeepOffSide.INSIDE, source="cli",
                                created=time.time() - 1800))
    ws.set_enabled(b.id, False)
    served = serve_in_thread(EditorBackend(ws), "127.0.0.1", 0)
    page = browser.new_page(viewport={"width": 1400, "height": 820})
    page.goto(served.url)
    page.wait_for_function("vb.ready && vb.detail && vb.connected")
    grid = ws.prior

    page.click("#btn-draw")
    page.mouse.click(*screen(page, grid, (22.0, 30.0)))
    page.mouse.click(*screen(page, grid, (27.0, 29.0)))
    page.mouse.click(*screen(page, grid, (28.0, 35.0)))
    page.mouse.move(*screen(page, grid, (23.0, 36.0)))
    page.hover("#borders tbody tr[data-id=b1] td:first-child")
    page.mouse.move(*screen(page, grid, (23.0, 36.0)))
    page.evaluate("setHover('b2')")
    time.sleep(0.3)
    page.screenshot(path=str(HERE / "editor.png"))
    page.close()
    served.stop()


def kinds(browser, tmp: Path) -> None:
    """One border of each kind on the lab with a doorway (the map of docs/kinds' pictures): a
    keep-off polygon, a wall across the doorway (ends extended to the jambs), a split of the left
    room with its region, a 30 % speed zone; a second split being drawn, its region shown before
    it is saved."""
    sys.path.insert(0, str(ROOT / "docs" / "kinds"))
    from make_pictures import lab_with_door

    grid = lab_with_door()
    prior = save_map(grid, tmp / "lab_door.yaml")
    ws = Workspace.open(prior, tmp / "kinds" / "lab_taught.yaml", autosave=True)
    now = time.time()
    ws.add(Border.with_side([(4.2, 2.3), (5.2, 2.3), (5.2, 3.1), (4.2, 3.1)], KeepOffSide.INSIDE,
                            source="drawn", label="printer", created=now - 5400))
    ws.add(make_wall(grid, [(3.05, 1.45), (3.05, 1.85)], 0.1, 1.0, source="drawn", label="door",
                     created=now - 3600))
    ws.add(make_split(grid, [(1.2, 0.3), (1.2, 2.6)], (0.6, 1.5), 1.0, source="teaching", label="charging",
                      created=now - 1800))
    ws.add(Zone(np.array([(3.6, 0.3), (6.0, 0.3), (6.0, 1.4), (3.6, 1.4)]), SpeedLimit.parse("30%"),
                source="drawn", label="hall", created=now - 600))
    served = serve_in_thread(EditorBackend(ws), "127.0.0.1", 0)
    page = browser.new_page(viewport={"width": 1480, "height": 720})
    page.goto(served.url)
    page.wait_for_function("vb.ready && vb.detail && vb.connected && vb.borders.length === 4")
    page.wait_for_selector("#layer-regions image.region")

    page.check("input[name=kind][value=split]")
    page.click("#btn-draw")
    page.mouse.click(*screen(page, grid, (1.9, 3.0)))
    page.mouse.click(*screen(page, grid, (2.6, 2.5)))
    page.keyboard.press("Enter")
    page.mouse.click(*screen(page, grid, (2.6, 3.2)))
    page.wait_for_selector("#confirm:not([hidden])")
    page.evaluate("setHover('b2')")
    time.sleep(0.3)
    page.screenshot(path=str(HERE / "kinds.png"))
    page.close()
    served.stop()


def live(browser, tmp: Path) -> None:
    robot, _backend, served = start_live(demo_scenario(), tmp / "live", speed=2.0)
    page = browser.new_page(viewport={"width": 1400, "height": 820})
    page.goto(served.url)
    page.wait_for_function("vb.live && vb.live.state === 'keep_off' && vb.live.keep_off_point", timeout=180_000)
    page.wait_for_function("document.getElementById('camera').naturalWidth > 0")
    time.sleep(0.5)
    page.screenshot(path=str(HERE / "live.png"))
    page.close()
    robot.stop()
    served.stop()


def main() -> None:
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as t, sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/lib/chromium/chromium", args=ARGS)
        which = sys.argv[1:] or ["editor", "kinds", "live"]
        for name, shoot in (("editor", editor), ("kinds", kinds), ("live", live)):
            if name in which:
                shoot(browser, Path(t))
        browser.close()


if __name__ == "__main__":
    main()
