"""Speed filter masks: loaded back, the cells decode (Nav2's rule) to the zones' limits."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.core.raster import rasterize
from virtual_borders.errors import BorderError
from virtual_borders.io.mapfile import load_map
from virtual_borders.io.speedmask import (
    ABSOLUTE_TYPE,
    PERCENT_TYPE,
    SpeedEncoding,
    SpeedLimit,
    SpeedUnit,
    export_speed_mask,
    speed_filter_params,
    speed_mask,
    write_speed_filter_params,
)


def nav2_limits(mask: OccupancyGrid, base: float, multiplier: float) -> np.ndarray:
    """What Nav2's SpeedFilter applies per cell: NaN for no limit (0 or -1), else base + multiplier * v."""
    v = mask.data.astype(np.float64)
    return np.where(mask.data <= 0, np.nan, base + multiplier * v)


@pytest.fixture
def grid() -> OccupancyGrid:
    return OccupancyGrid.filled(40, 30, 0.1)


def square(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def test_parse_limits() -> None:
    assert SpeedLimit.parse("30%") == SpeedLimit(30.0, SpeedUnit.PERCENT)
    assert SpeedLimit.parse(" 0.3 m/s") == SpeedLimit(0.3, SpeedUnit.MPS)
    for bad in ("30", "fast", "-5%", "0%", "120%", "0m/s", "1 km/h"):
        with pytest.raises(BorderError, match="speed limit"):
            SpeedLimit.parse(bad)


def test_percent_mask_loads_back_to_the_limits_lowest_wins(tmp_path: Path, grid: OccupancyGrid) -> None:
    a = rasterize(square(0.5, 0.5, 2.5, 2.5), grid)
    b = rasterize(square(1.5, 1.5, 3.5, 2.8), grid)
    out, enc = export_speed_mask(
        grid, [(a, SpeedLimit.parse("30%")), (b, SpeedLimit.parse("55%"))], tmp_path / "speed.yaml"
    )
    assert (enc.filter_type, enc.base, enc.multiplier) == (PERCENT_TYPE, 0.0, 1.0)
    mask = load_map(out)
    assert mask.same_geometry(grid)
    limits = nav2_limits(mask, enc.base, enc.multiplier)
    want = np.full(grid.shape, np.nan)
    want[b] = 55.0
    want[a] = 30.0  # overlap: the lower limit
    np.testing.assert_array_equal(limits, want)
    assert np.count_nonzero(a & b) > 0  # the overlap is really exercised


def test_absolute_mask_picks_a_step_and_rounds_down(tmp_path: Path, grid: OccupancyGrid) -> None:
    a = rasterize(square(0.5, 0.5, 1.5, 1.5), grid)
    b = rasterize(square(2.0, 0.5, 3.0, 1.5), grid)
    out, enc = export_speed_mask(
        grid, [(a, SpeedLimit(0.3, SpeedUnit.MPS)), (b, SpeedLimit(0.257, SpeedUnit.MPS))], tmp_path / "s.yaml"
    )
    assert (enc.filter_type, enc.multiplier) == (ABSOLUTE_TYPE, 0.01)
    limits = nav2_limits(load_map(out), enc.base, enc.multiplier)
    np.testing.assert_allclose(limits[a], 0.3)
    np.testing.assert_allclose(limits[b], 0.25)  # never faster than asked
    assert np.isnan(limits[~(a | b)]).all()
    # A fast zone needs a coarser step.
    _, enc2 = speed_mask(grid, [(a, SpeedLimit(1.5, SpeedUnit.MPS)), (b, SpeedLimit(0.3, SpeedUnit.MPS))])
    assert enc2.multiplier == 0.02
    assert enc2.limit_of(enc2.value_of(SpeedLimit(1.5, SpeedUnit.MPS))) == pytest.approx(1.5)


def test_mixing_units_is_refused_and_nothing_written(tmp_path: Path, grid: OccupancyGrid) -> None:
    a = rasterize(square(0.5, 0.5, 1.5, 1.5), grid)
    with pytest.raises(BorderError, match="mix"):
        export_speed_mask(grid, [(a, SpeedLimit.parse("30%")), (a, SpeedLimit.parse("0.2m/s"))], tmp_path / "m.yaml")
    assert list(tmp_path.iterdir()) == []


def test_limit_below_one_step_and_bad_masks_are_refused(grid: OccupancyGrid) -> None:
    a = rasterize(square(0.5, 0.5, 1.5, 1.5), grid)
    with pytest.raises(BorderError, match="smallest step"):
        speed_mask(grid, [(a, SpeedLimit(0.5, SpeedUnit.PERCENT))])
    with pytest.raises(BorderError, match="above the largest"):
        speed_mask(grid, [(a, SpeedLimit(150.0, SpeedUnit.MPS))])
    with pytest.raises(BorderError, match="shape"):
        speed_mask(grid, [(a[:-1], SpeedLimit.parse("30%"))])
    with pytest.raises(BorderError, match="at least one"):
        speed_mask(grid, [])


def test_encoding_decodes_zero_as_no_limit() -> None:
    enc = SpeedEncoding(PERCENT_TYPE, 0.0, 1.0)
    assert enc.limit_of(0) is None and enc.limit_of(-1) is None and enc.limit_of(40) == 40.0


def test_params_yaml_has_the_filter_info(tmp_path: Path, grid: OccupancyGrid) -> None:
    a = rasterize(square(0.5, 0.5, 1.5, 1.5), grid)
    mask_yaml, enc = export_speed_mask(grid, [(a, SpeedLimit.parse("0.4m/s"))], tmp_path / "s.yaml")
    path = write_speed_filter_params(tmp_path / "params.yaml", mask_yaml, enc)
    doc = yaml.safe_load(path.read_text())
    info = doc["speed_costmap_filter_info_server"]["ros__parameters"]
    assert info["type"] == 2 and info["base"] == 0.0 and info["multiplier"] == 0.01
    assert info["mask_topic"] == doc["speed_filter_mask_server"]["ros__parameters"]["topic_name"]
    assert Path(doc["speed_filter_mask_server"]["ros__parameters"]["yaml_filename"]) == mask_yaml.resolve()
    assert "nav2_costmap_2d::SpeedFilter" in path.read_text()
    with pytest.raises(Exception, match="mask_topic"):
        speed_filter_params(mask_yaml, enc, mask_topic="bad topic")
