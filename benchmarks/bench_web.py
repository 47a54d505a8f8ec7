"""The web page's targets (issue 12), measured in a real browser (Debian's chromium, Playwright).

1. Time to a usable page on a 4000 x 4000 map: from navigation start (the page's own clock) until the overview is shown,
   the borders drawn and the live connection open (target <= 2 s); then until the full-resolution
   image has replaced the overview. Baseline in the same run: the same page waiting for the
   full-resolution image alone (what a page without an overview would need before it shows a map).
2. Edit round trip (click that closes a polygon -> saved bundle -> list updated), on the lab map
   and on the Willow Garage map (targets <= 200 ms and <= 500 ms), median of several edits.
   Baseline: ``Workspace.add`` saving the same border in-process (the bundle write alone).
3. Live updates while a simulated teaching runs at real time: "live" messages per second the
   page receives (target >= 5 Hz), against the simulated camera rate.

Run: .venv/bin/python benchmarks/bench_web.py [--quick]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from virtual_borders.core.border import Border, KeepOffSide
from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.io.mapfile import load_map, save_map
from virtual_borders.io.workspace import Workspace
from virtual_borders.web.backend import EditorBackend
from virtual_borders.web.server import serve_in_thread

ROOT = Path(__file__).resolve().parents[1]
WILLOW = ROOT / "tests/data/maps/willow_garage/willow-2010-02-18-0.10.yaml"
CHROMIUM = "/usr/lib/chromium/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run"]


def big_map(folder: Path, n: int = 4000) -> Path:
    """A 4000 x 4000 map at 5 cm with rooms, walls and unknown space (PNG compresses it as a real
    map would, not as a blank one)."""
    rng = np.random.default_rng(7)
    data = np.full((n, n), -1, dtype=np.int8)
    data[200:-200, 200:-200] = 0
    for k in range(300, n - 300, 250):
        data[k : k + 4, 200:-200] = 100
        data[200:-200, k : k + 4] = 100
    doors = rng.integers(200, n - 200, size=(400, 2))
    for r, c in doors:
        data[r : r + 18, c : c + 18] = 0
    noise = rng.random((n, n)) < 0.002
    data[noise] = 100
    path = folder / "big.yaml"
    save_map(OccupancyGrid(data, 0.05, Pose2D(-100.0, -100.0, 0.0)), path)
    return path


def lab_map(folder: Path) -> Path:
    from virtual_borders.sim.lab import build_lab

    path = folder / "lab.yaml"
    save_map(build_lab().grid, path)
    return path


def serve_posterior(prior: Path, folder: Path, borders: int = 0) -> tuple[Any, Workspace]:
    ws = Workspace.open(prior, folder / (prior.stem + "_taught.yaml"), autosave=True)
    grid = ws.prior
    lo, hi = grid.extent().min(axis=0), grid.extent().max(axis=0)
    for i in range(borders):
        c = lo + (hi - lo) * (0.2 + 0.6 * (i + 0.5) / max(borders, 1))
        s = 0.03 * float(np.min(hi - lo))
        ws.add(Border.with_side(c + s * np.array([[0, 0], [1, 0], [1, 1], [0, 1]]), KeepOffSide.INSIDE,
                                source="cli"))
    ws.save()
    return serve_in_thread(EditorBackend(ws), "127.0.0.1", 0), ws


def time_to_usable(browser: Any, url: str, runs: int) -> dict[str, list[float]]:
    """Seconds from navigation start, on the page's own clock (``performance.now()``), and the
    wall time until Playwright saw it (which adds its polling)."""
    out: dict[str, list[float]] = {"usable": [], "detail": [], "wall": [], "baseline": []}
    for _ in range(runs):
        ctx = browser.new_context(viewport={"width": 1280, "height": 800})
        page = ctx.new_page()
        t0 = time.perf_counter()
        page.goto(url)
        page.wait_for_function("vb.ready && vb.connected && vb.version >= 0", timeout=60_000)
        out["wall"].append(time.perf_counter() - t0)
        page.wait_for_function("vb.detail", timeout=120_000)
        ready, helloed, detail = page.evaluate("[vb.readyAt, vb.helloAt, vb.detailAt || vb.readyAt]")
        out["usable"].append(max(ready, helloed) / 1000)
        out["detail"].append(detail / 1000)
        ctx.close()
        # Baseline: a fresh page that fetches and decodes the full image only (no overview).
        ctx = browser.new_context(viewport={"width": 1280, "height": 800})
        page = ctx.new_page()
        page.goto(url)
        shown = page.evaluate("""() => new Promise((ok, bad) => { const i = new Image();
            i.onload = () => i.decode().then(() => ok(performance.now()), () => ok(performance.now()));
            i.onerror = bad;
            i.src = '/api/map.png?level=full&fresh=' + Math.random() + '&token=' +
                    new URLSearchParams(location.search).get('token'); })""")
        out["baseline"].append(float(shown) / 1000)
        ctx.close()
    return out


def round_trips(browser: Any, url: str, grid: OccupancyGrid, edits: int) -> list[float]:
    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
    page = ctx.new_page()
    page.goto(url)
    page.wait_for_function("vb.ready && vb.connected", timeout=60_000)
    box = page.eval_on_selector("#img-overview", "e => { const r = e.getBoundingClientRect(); "
                                "return [r.left, r.top, r.width, r.height]; }")
    lo, hi = grid.extent().min(axis=0), grid.extent().max(axis=0)

    def screen(p: np.ndarray) -> tuple[float, float]:
        u, v = grid.grid_from_world(p.reshape(1, 2))[0]
        return box[0] + u * box[2] / grid.width, box[1] + (grid.height - v) * box[3] / grid.height

    times = []
    for i in range(edits):
        c = lo + (hi - lo) * (0.3 + 0.04 * i)
        s = 0.08 * float(np.min(hi - lo))
        quad = c + s * np.array([[0, 0], [1, 0.1], [0.9, 1], [0.1, 0.9]])
        n = page.evaluate("vb.borders.length")
        page.click("#btn-draw")
        for p in (*quad, quad[0]):
            page.mouse.click(*screen(p))
        page.wait_for_function(f"vb.borders.length === {n + 1} && vb.roundTrip != null && vb.pending == null")
        times.append(float(page.evaluate("vb.roundTrip")))
        page.evaluate("vb.roundTrip = null")
    ctx.close()
    return times


def workspace_baseline(prior: Path, folder: Path, edits: int) -> list[float]:
    ws = Workspace.open(prior, folder / (prior.stem + "_baseline.yaml"), autosave=True)
    grid = ws.prior
    lo, hi = grid.extent().min(axis=0), grid.extent().max(axis=0)
    times = []
    for i in range(edits):
        c = lo + (hi - lo) * (0.3 + 0.04 * i)
        s = 0.08 * float(np.min(hi - lo))
        quad = c + s * np.array([[0, 0], [1, 0.1], [0.9, 1], [0.1, 0.9]])
        t0 = time.perf_counter()
        ws.add(Border.with_side(quad, KeepOffSide.INSIDE, source="drawn"))
        times.append(1000 * (time.perf_counter() - t0))
    return times


def live_rate(browser: Any, folder: Path, seconds: float) -> tuple[float, float, float, str]:
    from virtual_borders.cli.web import start_live
    from virtual_borders.sim.scenario import demo_scenario

    scenario = demo_scenario()
    robot, _backend, served = start_live(scenario, folder / "live", speed=1.0)
    try:
        ctx = browser.new_context(viewport={"width": 1280, "height": 800})
        page = ctx.new_page()
        page.goto(served.url)
        page.wait_for_function("vb.live && vb.live.state === 'record'", timeout=120_000)
        def sample() -> tuple[int, int, int, float]:
            n, c = page.evaluate("[vb.liveCount, vb.live.camera]")
            return int(n), int(c), robot.frames, time.perf_counter()

        n0, c0, f0, t0 = sample()
        time.sleep(seconds)
        n1, c1, f1, t1 = sample()
        state = str(page.evaluate("vb.live.state"))
        ctx.close()
    finally:
        robot.stop()
        served.stop()
    dt = t1 - t0
    return (n1 - n0) / dt, (c1 - c0) / dt, (f1 - f0) / dt, state


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    args = ap.parse_args()
    runs, edits, live_s = (1, 3, 4.0) if args.quick else (3, 7, 10.0)
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as tmp_name, sync_playwright() as p:
        tmp = Path(tmp_name)
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)

        big = big_map(tmp)
        served, _ = serve_posterior(big, tmp, borders=20)
        t = {k: statistics.median(v) for k, v in time_to_usable(browser, served.url, runs).items()}
        served.stop()
        print(f"4000 x 4000 map (20 borders), seconds from navigation start (page clock), median of {runs}")
        print(f"  usable (overview + borders + live connection)  {t['usable']:6.2f}   target <= 2.00"
              f"  {'ok' if t['usable'] <= 2.0 else 'MISSED'}")
        print(f"  full-resolution image shown                    {t['detail']:6.2f}")
        print(f"  (wall until Playwright saw it usable           {t['wall']:6.2f})")
        print(f"  baseline: full image alone, fetched + decoded  {t['baseline']:6.2f}"
              f"   ratio usable/baseline {t['usable'] / t['baseline']:.2f}")

        for name, prior, target in (("lab", lab_map(tmp), 200.0), ("Willow Garage", WILLOW, 500.0)):
            grid = load_map(prior)
            served, _ = serve_posterior(prior, tmp, borders=3)
            rt = round_trips(browser, served.url, grid, edits)
            served.stop()
            base_ms = workspace_baseline(prior, tmp, edits)
            med, bmed = statistics.median(rt), statistics.median(base_ms)
            print(f"edit round trip, {name} map ({grid.width} x {grid.height} cells), median of {edits} (ms)")
            print(f"  click -> saved bundle -> list updated  {med:7.1f}   max {max(rt):7.1f}   target <= {target:.0f}"
                  f"  {'ok' if med <= target else 'MISSED'}")
            print(f"  baseline: Workspace.add (save alone)   {bmed:7.1f}   ratio {med / bmed:.2f}")

        rate, cam, frames, state = live_rate(browser, tmp, live_s)
        print(f"live teaching in the simulator at real time, {live_s:g} s while recording (state {state})")
        print(f"  live updates received by the page  {rate:5.1f} Hz   target >= 5  {'ok' if rate >= 5 else 'MISSED'}")
        print(f"  camera images shown                {cam:5.1f} Hz")
        print(f"  baseline: simulated camera frames  {frames:5.1f} Hz   ratio updates/frames {rate / frames:.2f}")
        browser.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
