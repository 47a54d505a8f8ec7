"""The live teaching page: a simulated teaching (rendered camera, real ArUco detection) runs
through the teaching service while the page watches, until its border appears in the list."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from virtual_borders.core.fusion import apply_borders
from virtual_borders.io.mapfile import load_map
from virtual_borders.io.workspace import Workspace

from .conftest import open_page


@pytest.mark.slow
def test_watch_a_simulated_teaching_until_its_border_is_listed(page: Any, tmp_path: Path) -> None:
    from virtual_borders.cli.web import start_live
    from virtual_borders.sim.scenario import demo_scenario

    robot, _backend, served = start_live(demo_scenario(), tmp_path, speed=0.0)
    try:
        open_page(page, served.url)
        assert page.is_visible("#teachbox")
        # The teaching is seen under way: a state past idle, the robot drawn, camera frames.
        page.wait_for_function("vb.live && ['start', 'record', 'keep_off'].includes(vb.live.state)", timeout=60_000)
        page.wait_for_function("document.querySelector('#layer-live path.live-robot') !== null")
        page.wait_for_function("document.getElementById('camera').naturalWidth > 0", timeout=30_000)
        page.wait_for_function("document.querySelectorAll('#borders tbody tr').length === 1", timeout=180_000)
        assert robot.join(30.0)
        assert robot.error is None and robot.end is not None and robot.end.outcome == "done"
        assert page.inner_text("#borders tbody tr td:nth-child(5)") == "teaching"
        assert "outcome: done b1" in page.inner_text("#events")
        # The border the page lists is the one saved with the bundle.
        ws = Workspace.open(tmp_path / "posterior.yaml", None)
        assert [b.id for b in ws.borders] == ["b1"]
        posterior = load_map(tmp_path / "posterior.yaml")
        assert np.array_equal(posterior.data, apply_borders(ws.prior, ws.borders).data)
        # Edits from the page go through the service: disable it from the list.
        page.uncheck("#borders tbody tr[data-id=b1] input.enabled")
        page.wait_for_function("document.querySelector('#borders tbody tr[data-id=b1]').classList.contains('disabled')")
        assert not Workspace.open(tmp_path / "posterior.yaml", None).borders[0].enabled
    finally:
        robot.stop()
        robot.join(10.0)
        served.stop()
