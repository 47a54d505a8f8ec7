"""Nav2 keepout export: the mask map, the filter parameters, and Nav2's own keepout masks."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
import yaml
from numpy.typing import NDArray

from virtual_borders.core.border import Border, KeepOffSide
from virtual_borders.core.fusion import virtual_mask
from virtual_borders.core.geometry import Pose2D, points_in_polygon
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.errors import ConfigError
from virtual_borders.io.mapfile import MapMode, load_map, read_map_yaml
from virtual_borders.io.nav2 import (
    export_keepout_mask,
    keepout_filter_params,
    write_keepout_filter_params,
)

DATA = Path(__file__).resolve().parents[1] / "data" / "maps"
DEMO = DATA / "nav2_keepout_demo"

SQUARE = np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]])
TRIANGLE = np.array([[3.1, 0.4], [4.3, 0.9], [3.4, 2.2]])


def read_image(path: Path) -> NDArray[Any]:
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    assert image is not None, path
    return np.asarray(image)


def centres_inside(grid: OccupancyGrid, polygon: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Per-cell reference: is each cell centre inside the polygon (even-odd)?"""
    iy, ix = np.mgrid[0 : grid.height, 0 : grid.width]
    cells = np.column_stack([ix.ravel(), iy.ravel()])
    inside = points_in_polygon(grid.world_from_cell(cells), polygon)
    return np.asarray(inside, dtype=bool).reshape(grid.shape)


@pytest.fixture
def lab() -> OccupancyGrid:
    """A 5 m x 3 m lab at 5 cm with unknown cells, a wall and an offset origin."""
    data = np.zeros((60, 100), dtype=np.int8)
    data[:, :3] = -1
    data[30, 10:90] = 100
    return OccupancyGrid(data, 0.05, Pose2D(-0.2, 0.1, 0.0))


def test_mask_reloads_to_exactly_100_and_0(tmp_path: Path, lab: OccupancyGrid) -> None:
    borders = [
        Border.with_side(SQUARE, KeepOffSide.INSIDE, id="b1"),
        Border.with_side(TRIANGLE, KeepOffSide.INSIDE, id="b2"),
    ]
    out = export_keepout_mask(lab, borders, tmp_path / "keepout.yaml")
    assert out == tmp_path / "keepout.yaml"
    mask = load_map(out)
    assert mask.same_geometry(lab)
    expected = np.where(virtual_mask(lab, borders), 100, 0)
    assert np.array_equal(mask.data, expected)
    # Independent of the rasterizer: the kept-off cells are those whose centres are inside.
    reference = centres_inside(lab, SQUARE) | centres_inside(lab, TRIANGLE)
    assert np.array_equal(mask.data == 100, reference)
    assert 300 < int(reference.sum()) < 900
    # The prior's unknown and occupied cells do not leak into the mask.
    assert set(np.unique(mask.data).tolist()) == {0, 100}


def test_mask_file_is_a_plain_trinary_map(tmp_path: Path, lab: OccupancyGrid) -> None:
    out = export_keepout_mask(lab, [Border.with_side(SQUARE, KeepOffSide.INSIDE)], tmp_path / "k.yaml")
    meta = read_map_yaml(out)
    assert meta.mode is MapMode.TRINARY and not meta.negate
    assert (meta.occupied_thresh, meta.free_thresh) == (0.65, 0.196)
    image = read_image(tmp_path / "k.pgm")
    assert image.dtype == np.uint8 and image.shape == lab.shape
    assert set(np.unique(image).tolist()) == {0, 254}  # black keep-out on white, like Nav2's masks
    # occ 1.0 and 0.0039 are far from 0.65 / 0.196: nav2's old strict comparisons agree.
    assert np.array_equal(image[::-1] == 0, load_map(out).data == 100)


def test_working_area_border_keeps_off_everything_outside(tmp_path: Path, lab: OccupancyGrid) -> None:
    border = Border.with_side(SQUARE, KeepOffSide.OUTSIDE)
    mask = load_map(export_keepout_mask(lab, [border], tmp_path / "w.yaml"))
    assert np.array_equal(mask.data == 0, centres_inside(lab, SQUARE))


def test_no_borders_gives_an_all_free_mask(tmp_path: Path, lab: OccupancyGrid) -> None:
    mask = load_map(export_keepout_mask(lab, [], tmp_path / "none.yaml"))
    assert mask.same_geometry(lab)
    assert not mask.data.any()


def test_mask_of_a_real_map_keeps_its_geometry(tmp_path: Path) -> None:
    prior = load_map(DATA / "nav2_bringup/tb3_sandbox.yaml")
    zone = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 0.5], [-1.0, 0.5]])
    out = export_keepout_mask(prior, [Border.with_side(zone, KeepOffSide.INSIDE)], tmp_path / "m.yaml")
    mask = load_map(out)
    assert mask.same_geometry(prior)
    assert int((mask.data == 100).sum()) == 40 * 30  # 2 m x 1.5 m at 5 cm, on cell boundaries
    assert mask.values_at([[0.0, 0.0], [2.0, 2.0]]).tolist() == [100, 0]


def test_params_match_the_demo_layout(tmp_path: Path) -> None:
    text = keepout_filter_params(tmp_path / "keepout.yaml")
    doc = yaml.safe_load(text)
    demo = yaml.safe_load((DEMO / "keepout_params.yaml").read_text())
    assert doc.keys() == demo.keys()
    for node in doc:
        assert doc[node].keys() == {"ros__parameters"}
        # use_sim_time is the deployment's business, not the mask's.
        assert doc[node]["ros__parameters"].keys() == demo[node]["ros__parameters"].keys() - {"use_sim_time"}
    info = doc["costmap_filter_info_server"]["ros__parameters"]
    assert info == {
        "type": 0,
        "filter_info_topic": "/costmap_filter_info",
        "mask_topic": "/keepout_filter_mask",
        "base": 0.0,
        "multiplier": 1.0,
    }
    assert isinstance(info["base"], float) and isinstance(info["multiplier"], float)
    mask = doc["filter_mask_server"]["ros__parameters"]
    assert mask == {
        "frame_id": "map",
        "topic_name": "/keepout_filter_mask",
        "yaml_filename": str((tmp_path / "keepout.yaml").absolute()),
    }


def test_params_comment_shows_the_costmap_plugin_lines() -> None:
    text = keepout_filter_params("k.yaml", info_topic="/robot1/filter_info")
    comments = [line for line in text.splitlines() if line.startswith("#")]
    body = "\n".join(c.removeprefix("# ").removeprefix("#") for c in comments)
    assert 'plugin: "nav2_costmap_2d::KeepoutFilter"' in body
    assert 'filters: ["keepout_filter"]' in body
    assert body.count('filter_info_topic: "/robot1/filter_info"') == 2  # global and local costmap
    assert "global_costmap:" in body and "local_costmap:" in body
    # The commented costmap block is itself valid params YAML once uncommented.
    start = next(i for i, c in enumerate(comments) if c.startswith("#   global_costmap:"))
    block = "\n".join(c[4:] for c in comments[start : start + 16])
    costmaps = yaml.safe_load(block)
    keepout = costmaps["local_costmap"]["local_costmap"]["ros__parameters"]["keepout_filter"]
    assert keepout == {
        "plugin": "nav2_costmap_2d::KeepoutFilter",
        "enabled": True,
        "filter_info_topic": "/robot1/filter_info",
    }


def test_params_custom_topics_and_frame() -> None:
    doc = yaml.safe_load(
        keepout_filter_params("/maps/k.yaml", mask_topic="mask", info_topic="~/info", frame_id="world")
    )
    info = doc["costmap_filter_info_server"]["ros__parameters"]
    mask = doc["filter_mask_server"]["ros__parameters"]
    assert info["mask_topic"] == mask["topic_name"] == "mask"
    assert info["filter_info_topic"] == "~/info"
    assert mask["frame_id"] == "world"
    assert mask["yaml_filename"] == "/maps/k.yaml"


def test_params_quote_odd_paths() -> None:
    doc = yaml.safe_load(keepout_filter_params('/maps/my "zones": #1.yaml'))
    assert doc["filter_mask_server"]["ros__parameters"]["yaml_filename"] == '/maps/my "zones": #1.yaml'


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"mask_topic": ""}, "mask_topic"),
        ({"mask_topic": "/a b"}, "mask_topic"),
        ({"mask_topic": "/a//b"}, "mask_topic"),
        ({"info_topic": "/1abc"}, "info_topic"),
        ({"info_topic": "/trailing/"}, "info_topic"),
        ({"frame_id": "/map"}, "frame_id"),
        ({"frame_id": ""}, "frame_id"),
        ({"frame_id": "my map"}, "frame_id"),
    ],
)
def test_params_reject_bad_names(kwargs: dict[str, str], name: str) -> None:
    with pytest.raises(ConfigError) as info:
        keepout_filter_params("k.yaml", **kwargs)
    msg = str(info.value)
    assert msg.startswith(f"{name}:") and "expected" in msg and "got" in msg


def test_write_params_atomically(tmp_path: Path) -> None:
    target = tmp_path / "params" / "keepout_params.yaml"
    out = write_keepout_filter_params(target, tmp_path / "k.yaml", frame_id="odom")
    assert out == target
    assert target.read_text() == keepout_filter_params(tmp_path / "k.yaml", frame_id="odom")
    assert sorted(p.name for p in target.parent.iterdir()) == ["keepout_params.yaml"]
    with pytest.raises(ConfigError):
        write_keepout_filter_params(tmp_path / "bad.yaml", "k.yaml", mask_topic="no spaces allowed")
    assert not (tmp_path / "bad.yaml").exists()


# ------------------------------------------------------------------------------------------
# Nav2's own keepout masks load as their PROVENANCE.txt says


def test_nav2_tutorial_keepout_mask_in_scale_mode() -> None:
    meta = read_map_yaml(DEMO / "keepout_mask.yaml")
    assert meta.mode is MapMode.SCALE
    image = read_image(DEMO / "keepout_mask.pgm")
    assert image.shape == (42, 38)
    pixels = dict(zip(*(v.tolist() for v in np.unique(image, return_counts=True))))
    assert pixels == {0: 183, 205: 904, 254: 509}
    mask = load_map(DEMO / "keepout_mask.yaml")
    assert mask.resolution == 0.1 and mask.origin == Pose2D(-0.45, -0.45, 0.0)
    # 0 -> keep out (100); 254 and 205 (occ 0.196 <= free_thresh 0.25) -> free.
    assert np.array_equal(mask.data == 100, image[::-1] == 0)
    assert int((mask.data == 100).sum()) == 183 and int((mask.data == 0).sum()) == 1413


def test_nav2_depot_keepout_mask_in_trinary_mode() -> None:
    depot = load_map(DATA / "nav2_bringup/depot.yaml")
    keepout = load_map(DATA / "nav2_bringup/depot_keepout.yaml")
    assert read_map_yaml(DATA / "nav2_bringup/depot_keepout.yaml").mode is MapMode.TRINARY
    assert keepout.same_geometry(depot) and keepout.shape == (307, 604)
    assert int((keepout.data == 100).sum()) == 31213 and int((keepout.data == 0).sum()) == 154215
    changed = keepout.data != depot.data
    # PROVENANCE: 25266 pixels repainted black, all of them 205 or 254 before (both free here).
    assert int(changed.sum()) == 25266
    assert np.all(keepout.data[changed] == 100) and np.all(depot.data[changed] == 0)
