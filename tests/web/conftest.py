"""Fixtures for the web page: a served taught map and a real browser (Debian's chromium).

Browser tests skip only when chromium is missing outside CI; with ``CI`` set they fail instead,
so a CI image without the browser cannot pass silently.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.io.mapfile import save_map
from virtual_borders.io.workspace import Workspace

CHROMIUM = Path("/usr/lib/chromium/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


def _need_browser() -> None:
    if CHROMIUM.exists():
        return
    if os.environ.get("CI"):
        pytest.fail(f"{CHROMIUM} is missing (install Debian's chromium: .ci/run does)")
    pytest.skip(f"{CHROMIUM} is missing (apt install chromium)")


@pytest.fixture(scope="session")
def browser() -> Iterator[Any]:
    _need_browser()
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        if os.environ.get("CI"):
            pytest.fail("playwright is not installed (it is in the dev extra)")
        pytest.skip("playwright is not installed")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield b
        b.close()


def rotated_prior(tmp: Path) -> Path:
    """A 120 x 80 map at 5 cm with a rotated, offset origin: a wall frame, a free room, a block
    of unknown cells; row 0 is the lowest y, so a flip or a lost rotation shows up in the cells."""
    data = np.zeros((80, 120), dtype=np.int8)
    data[0, :] = data[-1, :] = 100
    data[:, 0] = data[:, -1] = 100
    data[60:75, 5:30] = -1
    grid = OccupancyGrid(data, 0.05, Pose2D(1.5, -2.0, 0.3))
    path = tmp / "prior.yaml"
    save_map(grid, path)
    return path


@dataclass
class Editor:
    """A served taught map: the prior, the posterior the page writes, the server and its URL."""

    prior: Path
    posterior: Path
    backend: Any
    served: Any

    @property
    def url(self) -> str:
        return str(self.served.url)

    @property
    def base(self) -> str:
        return self.url.split("/?")[0]

    @property
    def token(self) -> str:
        return str(self.served.access.token)

    def open(self) -> Workspace:
        return Workspace.open(self.posterior, None)


@pytest.fixture()
def editor(tmp_path: Path) -> Iterator[Editor]:
    from virtual_borders.web.backend import EditorBackend
    from virtual_borders.web.server import serve_in_thread

    prior = rotated_prior(tmp_path)
    post = tmp_path / "out" / "taught.yaml"
    ws = Workspace.open(prior, post, autosave=True)
    ws.save()
    served = serve_in_thread(EditorBackend(ws), "127.0.0.1", 0, poll_s=0.1)
    try:
        yield Editor(prior, post, served=served, backend=None)
    finally:
        served.stop()


@pytest.fixture()
def page(browser: Any) -> Iterator[Any]:
    context = browser.new_context(viewport={"width": 1200, "height": 760}, accept_downloads=True)
    pg = context.new_page()
    pg.set_default_timeout(10_000)
    yield pg
    context.close()


def open_page(page: Any, url: str) -> None:
    page.goto(url)
    page.wait_for_function("window.vb && window.vb.ready && window.vb.connected")


def screen_of(page: Any, grid: OccupancyGrid, xy: tuple[float, float]) -> tuple[float, float]:
    """Where map point ``xy`` is on screen, computed here (not by the page): the image element's
    box and the map's own cell transform; image row 0 is the highest cell row."""
    box = page.eval_on_selector("#img-overview", "e => { const r = e.getBoundingClientRect(); "
                                "return [r.left, r.top, r.width, r.height]; }")
    u, v = grid.grid_from_world(np.array([xy]))[0]
    px, py = u, grid.height - v
    return box[0] + px * box[2] / grid.width, box[1] + py * box[3] / grid.height


def click_polygon(page: Any, grid: OccupancyGrid, points: list[tuple[float, float]], close: bool = True) -> None:
    for p in points:
        x, y = screen_of(page, grid, p)
        page.mouse.click(x, y)
    if close:
        x, y = screen_of(page, grid, points[0])
        page.mouse.click(x, y)


def screen_pixel_m(page: Any, grid: OccupancyGrid) -> float:
    box = page.eval_on_selector("#img-overview", "e => e.getBoundingClientRect().width")
    return grid.resolution * grid.width / float(box)


def close_enough(a: Any, b: Any, tol: float) -> bool:
    return bool(np.max(np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))) <= tol + 1e-9)


__all__ = ["Editor", "click_polygon", "close_enough", "math", "open_page", "screen_of", "screen_pixel_m"]
