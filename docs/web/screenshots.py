"""Regenerate the README's screenshots of the web page (editor and live teaching).

Run: .venv/bin/python docs/web/screenshots.py   (needs Debian's chromium)
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from virtual_borders.cli.web import start_live
from virtual_borders.core.border import Border, KeepOffSide
from virtual_borders.io.workspace import Workspace
from virtual_borders.sim.scenario import demo_scenario
from virtual_borders.web.backend import EditorBackend
from virtual_borders.web.server import serve_in_thread

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
WILLOW = ROOT / "tests/data/maps/willow_garage/willow-2010-02-18-0.10.yaml"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run"]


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

    def screen(p):
        box = page.eval_on_selector("#img-overview", "e => { const r = e.getBoundingClientRect(); "
                                    "return [r.left, r.top, r.width, r.height]; }")
        u, v = grid.grid_from_world(np.array([p]))[0]
        return box[0] + u * box[2] / grid.width, box[1] + (grid.height - v) * box[3] / grid.height

    page.click("#btn-draw")
    page.mouse.click(*screen((22.0, 30.0)))
    page.mouse.click(*screen((27.0, 29.0)))
    page.mouse.click(*screen((28.0, 35.0)))
    page.mouse.move(*screen((23.0, 36.0)))
    page.hover("#borders tbody tr[data-id=b1] td:first-child")
    page.mouse.move(*screen((23.0, 36.0)))
    page.evaluate("setHover('b2')")
    time.sleep(0.3)
    page.screenshot(path=str(HERE / "editor.png"))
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
        editor(browser, Path(t))
        live(browser, Path(t))
        browser.close()


if __name__ == "__main__":
    main()
