"""Border kinds through the workspace and the CLI: the speed mask in the bundle (nav2 semantics),
removed when no zone is left; walls, splits and zones from `vborders apply`; one-line errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from kinds_helpers import LEFT_ROOM, RIGHT_ROOM, connected, lab_with_door

from virtual_borders import SpeedLimit, Split, Wall, Zone, load_map, save_map
from virtual_borders.cli import main
from virtual_borders.errors import BorderError
from virtual_borders.io.mapfile import read_map_yaml
from virtual_borders.io.registry import load_registry
from virtual_borders.io.workspace import Workspace

SQUARE_A = np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]])
SQUARE_B = np.array([[1.5, 1.5], [2.5, 1.5], [2.5, 2.5], [1.5, 2.5]])


@pytest.fixture
def prior_yaml(tmp_path: Path) -> Path:
    path = tmp_path / "maps" / "lab.yaml"
    save_map(lab_with_door(), path)
    return path


def snapshot(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def nav2_limits(mask_yaml: Path, base: float, multiplier: float) -> np.ndarray:
    """What Nav2's SpeedFilter applies per cell of the mask file: NaN (no limit) for 0 or -1,
    else base + multiplier * v."""
    mask = load_map(mask_yaml)
    return np.where(mask.data <= 0, np.nan, base + multiplier * mask.data.astype(np.float64))


def filter_info(params: Path) -> dict[str, float]:
    """type, base and multiplier of the speed filter info server, read from the params YAML."""
    import yaml

    doc = yaml.safe_load(params.read_text())
    p = doc["speed_costmap_filter_info_server"]["ros__parameters"]
    return {"type": p["type"], "base": p["base"], "multiplier": p["multiplier"]}


def test_speed_zones_write_the_speed_mask_lowest_limit_wins(tmp_path: Path, prior_yaml: Path) -> None:
    out = tmp_path / "t" / "lab.yaml"
    ws = Workspace.open(prior_yaml, out)
    ws.add(Zone(SQUARE_A, SpeedLimit.parse("50%")))
    ws.add(Zone(SQUARE_B, SpeedLimit.parse("20%")))
    speed, params = out.with_name("lab_speed.yaml"), out.with_name("lab_speed_params.yaml")
    reg = load_registry(out.with_name("lab.borders.json"))
    assert reg.outputs["speed_mask"] == "lab_speed.yaml" and reg.outputs["speed_params"] == "lab_speed_params.yaml"
    assert "lab_speed_params.yaml" in reg.extra["checksums"]
    info = filter_info(params)
    assert info["type"] == 1
    limits = nav2_limits(speed, info["base"], info["multiplier"])
    grid = ws.prior
    a = Zone(SQUARE_A, SpeedLimit.parse("50%")).cells(grid)
    b = Zone(SQUARE_B, SpeedLimit.parse("20%")).cells(grid)
    np.testing.assert_allclose(limits[a & ~b], 50.0)
    np.testing.assert_allclose(limits[b], 20.0)  # the overlap takes the lower limit
    assert np.isnan(limits[~(a | b)]).all()
    # Zones keep nothing off: the posterior is the prior, the keepout mask is empty.
    np.testing.assert_array_equal(load_map(out).data, load_map(prior_yaml).data)
    assert (load_map(out.with_name("lab_keepout.yaml")).data == 0).all()
    assert not Workspace.open(out, None).problems


def test_absolute_zones_load_back_in_metres_per_second(tmp_path: Path, prior_yaml: Path) -> None:
    out = tmp_path / "lab.yaml"
    ws = Workspace.open(prior_yaml, out)
    ws.add(Zone(SQUARE_A, SpeedLimit.parse("0.3m/s")))
    info = filter_info(out.with_name("lab_speed_params.yaml"))
    assert info["type"] == 2
    limits = nav2_limits(out.with_name("lab_speed.yaml"), info["base"], info["multiplier"])
    np.testing.assert_allclose(limits[Zone(SQUARE_A, SpeedLimit.parse("1%")).cells(ws.prior)], 0.3)


def test_mixing_percent_and_mps_zones_is_refused_and_writes_nothing(tmp_path: Path, prior_yaml: Path) -> None:
    out = tmp_path / "lab.yaml"
    ws = Workspace.open(prior_yaml, out)
    ws.add(Zone(SQUARE_A, SpeedLimit.parse("30%")))
    before = snapshot(tmp_path)
    with pytest.raises(BorderError, match="cannot mix"):
        ws.add(Zone(SQUARE_B, SpeedLimit.parse("0.3m/s")))
    assert snapshot(tmp_path) == before
    assert len(ws.borders) == 1


def test_the_speed_mask_goes_when_the_last_zone_goes(tmp_path: Path, prior_yaml: Path) -> None:
    out = tmp_path / "lab.yaml"
    ws = Workspace.open(prior_yaml, out)
    zone = ws.add(Zone(SQUARE_A, SpeedLimit.parse("30%")))
    wall = ws.add(Wall(np.array([[3.05, 1.2], [3.05, 2.1]])))
    speed_files = [out.with_name(n) for n in ("lab_speed.yaml", "lab_speed.png", "lab_speed_params.yaml")]
    assert all(f.exists() for f in speed_files)
    ws.set_enabled(zone.id, False)
    reg = load_registry(out.with_name("lab.borders.json"))
    assert "speed_mask" not in reg.outputs and "speed_params" not in reg.outputs
    assert not any(f.exists() for f in speed_files)
    assert not any(k.startswith("lab_speed") for k in reg.extra["checksums"])
    assert not Workspace.open(out, None).problems
    ws.set_enabled(zone.id, True)
    assert all(f.exists() for f in speed_files)
    ws.remove(zone.id)
    assert not any(f.exists() for f in speed_files)
    assert [b.id for b in ws.borders] == [wall.id]


def test_a_recorded_speed_mask_override_is_used_again(tmp_path: Path, prior_yaml: Path) -> None:
    out = tmp_path / "lab.yaml"
    mask = tmp_path / "nav2" / "slow.yaml"
    ws = Workspace.open(prior_yaml, out, speed=mask)
    ws.add(Zone(SQUARE_A, SpeedLimit.parse("30%")))
    assert mask.exists() and mask.with_name("slow_params.yaml").exists()
    again = Workspace.open(out, None)
    assert again.paths is not None and again.paths.speed.resolve() == mask.resolve()
    again.add(Zone(SQUARE_B, SpeedLimit.parse("40%")))
    assert not out.with_name("lab_speed.yaml").exists()


# ------------------------------------------------------------------------------------------- CLI


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def one_line_error(err: str, *names: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    for name in names:
        assert name in lines[0], f"{name!r} not in {lines[0]!r}"
    return lines[0]


def test_cli_wall_across_the_doorway(tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "t" / "lab.yaml"
    rc, stdout, err = run(["apply", prior_yaml, "--line", "3.05,1.4 3.05,1.9", "--extend", "-o", out], capsys)
    assert rc == 0, err
    assert "wall" in stdout and "ends extended 0.20 m / 0.20 m" in stdout
    assert not connected(load_map(out), LEFT_ROOM, RIGHT_ROOM)
    (b,) = load_registry(out.with_name("lab.borders.json")).borders
    assert isinstance(b, Wall) and b.width == pytest.approx(0.1) and b.extend_max_m == pytest.approx(2.0)
    rc, stdout, _ = run(["borders", "list", "--map", out], capsys)
    row = next(ln for ln in stdout.splitlines() if ln.strip().startswith("b1"))
    assert "wall" in row and "keep off line" in row and "width 0.1 m" in row


def test_cli_split_and_its_leak_error(tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "t" / "lab.yaml"
    before = snapshot(tmp_path)
    rc, _, err = run(["apply", prior_yaml, "--line", "1.5,0.5 1.5,3.0", "--seed", "1,1.5", "--extend", "0.1",
                      "-o", out], capsys)
    assert rc == 2
    line = one_line_error(err, "--line", "leaks", "nothing written", "--extend")
    assert "0.1 m" in line
    assert snapshot(tmp_path) == before
    rc, stdout, err = run(["apply", prior_yaml, "--line", "1.5,0.5 1.5,3.0", "--seed", "1,1.5", "-o", out], capsys)
    assert rc == 0, err
    assert "split" in stdout
    (b,) = load_registry(out.with_name("lab.borders.json")).borders
    assert isinstance(b, Split)
    post = load_map(out)
    region = b.region(load_map(prior_yaml))
    assert (post.data[region] == 100).all() and region.sum() > 1000
    rc, stdout, _ = run(["borders", "list", "--map", out, "--json"], capsys)
    assert json.loads(stdout)["borders"][0]["kind"] == "split"


def test_cli_speed_zone(tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "t" / "lab.yaml"
    mask = tmp_path / "nav2" / "speed.yaml"
    rc, stdout, err = run(["apply", prior_yaml, "--polygon", "1,1 2,1 2,2 1,2", "--speed-limit", "30%",
                           "--nav2-speed-mask", mask, "-o", out], capsys)
    assert rc == 0, err
    assert f"nav2 speed mask -> {mask}" in stdout
    assert read_map_yaml(mask).mode.value == "scale"
    np.testing.assert_array_equal(load_map(out).data, load_map(prior_yaml).data)
    before = snapshot(tmp_path)
    rc, _, err = run(["apply", prior_yaml, "--polygon", "3,1 4,1 4,2", "--speed-limit", "0.5m/s", "-o", out], capsys)
    assert rc == 2
    one_line_error(err, "--speed-limit", "cannot mix", "nothing written")
    assert snapshot(tmp_path) == before
    rc, stdout, _ = run(["borders", "list", "--map", out], capsys)
    assert "zone" in stdout and "limits speed" in stdout and "speed limit 30%" in stdout


@pytest.mark.parametrize(
    ("extra", "names"),
    [
        (["--line", "0,0 1,1", "--keep-off", "inside"], ["--keep-off", "--line"]),
        (["--line", "0,0 1,1", "--speed-limit", "30%"], ["--speed-limit"]),
        (["--line", "0,0"], ["--line", "2 points"]),
        (["--line", "1,1 2,1", "--width", "0"], ["--width"]),
        (["--line", "1,1 2,1", "--extend", "-1"], ["--extend"]),
        (["--line", "1,1 2,1", "--seed", "1.5,2", "--width", "0.2"], ["--width", "split"]),
        (["--polygon", "1,1 2,1 2,2", "--width", "0.2", "--keep-off", "inside"], ["--width", "--line"]),
        (["--polygon", "1,1 2,1 2,2"], ["--polygon", "--seed"]),
        (["--polygon", "1,1 2,1 2,2", "--speed-limit", "fast"], ["--speed-limit", "30%"]),
        (["--polygon", "1,1 2,1 2,2", "--speed-limit", "30%", "--seed", "1.5,1.2"], ["--seed"]),
        (["--polygon", "1,1 2,1 2,2", "--keep-off", "inside", "--nav2-speed-mask", "s.yaml"], ["--nav2-speed-mask"]),
        (["--line", "50,50 60,50"], ["--line", "wholly outside"]),
    ],
)
def test_cli_kind_argument_errors_are_one_line_and_write_nothing(
    tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str], extra: list[str], names: list[str]
) -> None:
    before = snapshot(tmp_path)
    rc, _, err = run(["apply", prior_yaml, *extra, "-o", tmp_path / "t" / "lab.yaml"], capsys)
    assert rc == 2
    one_line_error(err, *names)
    assert snapshot(tmp_path) == before


def test_a_zone_value_never_changes_the_posterior_mode(tmp_path: Path, prior_yaml: Path) -> None:
    # A zone's value is never written, so it must not turn a trinary posterior into scale mode.
    out = tmp_path / "lab.yaml"
    ws = Workspace.open(prior_yaml, out)
    ws.add(Zone(SQUARE_A, SpeedLimit.parse("30%"), value=40))
    assert read_map_yaml(out).mode is read_map_yaml(prior_yaml).mode
