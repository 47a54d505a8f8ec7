"""The result picture and the animation, from a short run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from virtual_borders.sim.lab import build_lab
from virtual_borders.sim.pictures import map_rgb, save_animation_gif, save_result_png
from virtual_borders.sim.runner import run_scenario
from virtual_borders.sim.scenario import scenario_from_dict


def _short_run(animation: float | None) -> object:
    doc = {
        "map": "lab",
        "border": [[2.5, 1.5], [3.3, 1.5], [3.3, 2.0], [2.5, 2.0]],
        "keep_off": "inside",
        "start_pose": [1.9, 1.5, 0.0],
        "seed": 1,
        "time_limit_s": 6,
    }
    return run_scenario(scenario_from_dict(doc), animation_every_s=animation)


def test_png_and_gif(tmp_path: Path) -> None:
    result = _short_run(1.0)
    png = save_result_png(result, tmp_path / "r.png")  # type: ignore[arg-type]
    with Image.open(png) as im:
        assert im.format == "PNG" and im.size[0] > 400
    gif = save_animation_gif(result, tmp_path / "t.gif")  # type: ignore[arg-type]
    assert gif is not None
    with Image.open(gif) as im:
        assert im.format == "GIF"
        assert im.n_frames == len(result.frames) == 7  # type: ignore[attr-defined]


def test_no_frames_no_gif(tmp_path: Path) -> None:
    assert save_animation_gif(_short_run(None), tmp_path / "t.gif") is None  # type: ignore[arg-type]
    assert not (tmp_path / "t.gif").exists()


def test_map_colours() -> None:
    g = build_lab().grid
    rgb = map_rgb(g)
    assert rgb.shape == (*g.shape, 3)
    assert np.allclose(rgb[g.data == 0], 1.0) and np.allclose(rgb[g.data == 100], 0.0)
