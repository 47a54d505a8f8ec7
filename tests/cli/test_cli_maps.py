"""`vborders apply | borders | info`, run in-process through ``virtual_borders.cli.main``."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from virtual_borders import Border, KeepOffSide, apply_borders, load_map, save_map, virtual_mask
from virtual_borders.cli import main
from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.io.registry import load_registry

RES = 0.05
# Polygons in metres on the prior below (2.0 m x 1.5 m, origin (-0.5, -0.25)).
POLY_A = "0,0 0.6,0 0.6,0.4 0,0.4"
POLY_B = "0.8,0.5 1.3,0.5 1.0,1.0"


def make_prior() -> OccupancyGrid:
    """40 x 30 cells: walls round the edge, a block of unknown cells, free elsewhere."""
    data = np.zeros((30, 40), dtype=np.int8)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = 100
    data[20:26, 28:36] = -1
    return OccupancyGrid(data, RES, Pose2D(-0.5, -0.25, 0.0))


@pytest.fixture
def prior_yaml(tmp_path: Path) -> Path:
    path = tmp_path / "maps" / "lab.yaml"
    save_map(make_prior(), path)
    return path


def snapshot(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def assert_one_line_error(err: str, *names: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: "), err
    assert "Traceback" not in err
    for name in names:
        assert name in lines[0], f"{name!r} not in {lines[0]!r}"


def apply_args(prior: Path, out: Path, polygon: str = POLY_A, *extra: str) -> list[str]:
    return ["apply", str(prior), "--polygon", polygon, "-o", str(out), *extra]


# ---------------------------------------------------------------------------------------------
# apply


def test_apply_writes_posterior_and_registry_and_leaves_the_prior(
    tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    before = snapshot(prior_yaml.parent)
    out = tmp_path / "taught" / "lab.yaml"
    rc, stdout, err = run(apply_args(prior_yaml, out, POLY_A, "--keep-off", "inside"), capsys)
    assert rc == 0, err
    assert "b1" in stdout
    assert snapshot(prior_yaml.parent) == before
    # The whole bundle, one naming scheme: posterior, registry, keepout mask and its filter params.
    assert sorted(p.name for p in out.parent.iterdir() if not p.name.startswith(".")) == [
        "lab.borders.json", "lab.pgm", "lab.yaml", "lab_keepout.pgm", "lab_keepout.yaml", "lab_keepout_params.yaml",
    ]
    assert [p.name for p in out.parent.iterdir() if p.name.startswith(".")] == [".lab.borders.json.lock"]

    reg = load_registry(out.parent / "lab.borders.json")
    assert reg.ids() == ["b1"]
    assert reg.prior.resolve() == prior_yaml.resolve()
    (b,) = reg.borders
    assert b.side is KeepOffSide.INSIDE
    assert b.value == 100
    assert b.source == "cli"
    assert b.created > 0
    np.testing.assert_allclose(b.polygon, np.array([[0, 0], [0.6, 0], [0.6, 0.4], [0, 0.4]]))

    prior = load_map(prior_yaml)
    post = load_map(out)
    assert post == apply_borders(prior, reg.borders)
    # 12 x 8 cells raised, nothing else touched; unknown cells outside stay unknown.
    assert int(np.count_nonzero(post.data != prior.data)) == 12 * 8
    assert np.all(post.data[prior.data == -1] == -1)


def test_apply_with_a_seed_and_a_second_apply_adds_a_border(
    tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "taught" / "lab.yaml"
    assert run(apply_args(prior_yaml, out, POLY_A, "--seed", "0.3,0.2"), capsys)[0] == 0
    rc, stdout, err = run(apply_args(prior_yaml, out, POLY_B, "--keep-off", "inside", "--value", "80"), capsys)
    assert rc == 0, err
    assert "b2" in stdout
    reg = load_registry(out.parent / "lab.borders.json")
    assert reg.ids() == ["b1", "b2"]
    assert [b.value for b in reg.borders] == [100, 80]
    np.testing.assert_allclose(reg.borders[0].seed, [0.3, 0.2])
    prior = load_map(prior_yaml)
    post = load_map(out)
    # Trinary files hold 0 / 100 / -1 only: value 80 (>= 65) is saved and reloaded as occupied.
    want = apply_borders(prior, reg.borders).data
    np.testing.assert_array_equal(post.data, np.where(want >= 65, np.int8(100), want))


def test_apply_outside_keeps_off_everything_but_the_polygon(
    tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "work.yaml"
    rc, _, err = run(apply_args(prior_yaml, out, POLY_B, "--keep-off", "outside"), capsys)
    assert rc == 0, err
    (b,) = load_registry(tmp_path / "work.borders.json").borders
    assert b.side is KeepOffSide.OUTSIDE
    post = load_map(out)
    prior = load_map(prior_yaml)
    kept = virtual_mask(prior, [b])
    assert np.all(post.data[kept] == 100)
    np.testing.assert_array_equal(post.data[~kept], prior.data[~kept])
    assert 0 < np.count_nonzero(~kept) < 200  # only the triangle stays free


def test_apply_with_relative_paths_from_another_folder(
    tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    argv = ["apply", "maps/lab.yaml", "--polygon", POLY_A, "--keep-off", "inside", "-o", "t/lab.yaml"]
    assert run(argv, capsys)[0] == 0
    # Later commands run elsewhere still find the prior through the registry.
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    rc, _, err = run(["borders", "undo", "--map", str(tmp_path / "t" / "lab.yaml")], capsys)
    assert rc == 0, err
    assert load_map(tmp_path / "t" / "lab.yaml") == load_map(prior_yaml)


def test_nav2_mask_is_written(tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "taught" / "lab.yaml"
    mask_yaml = tmp_path / "taught" / "keepout.yaml"
    argv = apply_args(prior_yaml, out, POLY_A, "--keep-off", "inside", "--nav2-mask", str(mask_yaml))
    rc, stdout, err = run(argv, capsys)
    assert rc == 0, err
    assert str(mask_yaml) in stdout
    mask = load_map(mask_yaml)
    prior = load_map(prior_yaml)
    assert mask.same_geometry(prior)
    reg = load_registry(out.parent / "lab.borders.json")
    kept = virtual_mask(prior, reg.borders)
    assert kept.sum() == 96
    assert np.all(mask.data[kept] == 100)
    assert np.all(mask.data[~kept] == 0)  # the prior's walls and unknown cells are not in the mask
    # The filter parameters go beside the mask and name it.
    params = mask_yaml.with_name("keepout_params.yaml")
    assert str(mask_yaml.resolve()) in params.read_text()
    # The registry records the mask, so remove (without --nav2-mask) rewrites it too.
    assert reg.outputs["keepout_mask"] == "keepout.yaml"
    assert run(["borders", "remove", "b1", "--map", str(out)], capsys)[0] == 0
    assert np.all(load_map(mask_yaml).data == 0)
    assert not (out.parent / "lab_keepout.yaml").exists()


def test_undo_rewrites_the_default_mask(tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Before the workspace, `borders undo` without --nav2-mask left the old mask keeping off the
    # undone border.
    out = tmp_path / "lab.yaml"
    assert run(apply_args(prior_yaml, out, POLY_A, "--keep-off", "inside"), capsys)[0] == 0
    mask_yaml = tmp_path / "lab_keepout.yaml"
    assert np.count_nonzero(load_map(mask_yaml).data == 100) == 96
    assert run(["borders", "undo", "--map", str(out)], capsys)[0] == 0
    assert np.all(load_map(mask_yaml).data == 0)


# ---------------------------------------------------------------------------------------------
# borders list / remove / undo / rebuild


@pytest.fixture
def taught(tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    out = tmp_path / "taught" / "lab.yaml"
    assert run(apply_args(prior_yaml, out, POLY_A, "--keep-off", "inside"), capsys)[0] == 0
    assert run(apply_args(prior_yaml, out, POLY_B, "--keep-off", "inside"), capsys)[0] == 0
    return out


def test_borders_list_text(taught: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = run(["borders", "list", "--map", str(taught)], capsys)
    assert rc == 0, err
    assert "2 border(s)" in out
    lines = [ln for ln in out.splitlines() if ln.strip().startswith("b")]
    assert [ln.split()[0] for ln in lines] == ["b1", "b2"]
    assert all("inside" in ln for ln in lines)
    assert "2.00 m" in lines[0]  # perimeter of the 0.6 x 0.4 rectangle


def test_borders_list_json(taught: Path, capsys: pytest.CaptureFixture[str], prior_yaml: Path) -> None:
    rc, out, _ = run(["borders", "list", "--map", str(taught), "--json"], capsys)
    assert rc == 0
    doc = json.loads(out)
    assert Path(doc["prior"]).resolve() == prior_yaml.resolve()
    assert [r["id"] for r in doc["borders"]] == ["b1", "b2"]
    assert doc["borders"][0]["side"] == "inside"
    assert doc["borders"][0]["vertices"] == 4
    assert doc["borders"][0]["area_m2"] == pytest.approx(0.24)
    assert doc["borders"][1]["vertices"] == 3


def test_borders_list_of_an_emptied_registry(taught: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run(["borders", "undo", "--map", str(taught)], capsys)
    run(["borders", "undo", "--map", str(taught)], capsys)
    rc, out, _ = run(["borders", "list", "--map", str(taught)], capsys)
    assert rc == 0
    assert "no borders" in out
    rc, out, _ = run(["borders", "list", "--map", str(taught), "--json"], capsys)
    assert json.loads(out)["borders"] == []


def test_remove_rebuilds_the_posterior_without_that_border(
    taught: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    b2 = load_registry(taught.parent / "lab.borders.json").borders[1]
    rc, out, err = run(["borders", "remove", "b1", "--map", str(taught)], capsys)
    assert rc == 0, err
    assert "b1" in out
    reg = load_registry(taught.parent / "lab.borders.json")
    assert reg.ids() == ["b2"]
    prior = load_map(prior_yaml)
    assert load_map(taught) == apply_borders(prior, [b2])


def test_undo_removes_the_last_border_and_undoing_all_gives_the_prior(
    taught: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    b1 = load_registry(taught.parent / "lab.borders.json").borders[0]
    rc, out, _ = run(["borders", "undo", "--map", str(taught)], capsys)
    assert rc == 0
    assert "b2" in out
    assert load_registry(taught.parent / "lab.borders.json").ids() == ["b1"]
    prior = load_map(prior_yaml)
    assert load_map(taught) == apply_borders(prior, [b1])
    assert run(["borders", "undo", "--map", str(taught)], capsys)[0] == 0
    assert load_map(taught) == prior
    # A third apply after undoing everything gets a fresh id.
    assert run(apply_args(prior_yaml, taught, POLY_A, "--keep-off", "inside"), capsys)[0] == 0
    assert load_registry(taught.parent / "lab.borders.json").ids() == ["b3"]


def test_rebuild_restores_a_lost_posterior(taught: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]) -> None:
    want = load_map(taught)
    taught.with_suffix(".pgm").unlink()
    taught.unlink()
    rc, _, err = run(["borders", "rebuild", "--map", str(taught)], capsys)
    assert rc == 0, err
    assert load_map(taught) == want


# ---------------------------------------------------------------------------------------------
# info


def test_info_text_and_json(prior_yaml: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = run(["info", str(prior_yaml)], capsys)
    assert rc == 0, err
    assert "40 x 30" in out
    assert "0.05" in out
    assert "unknown 48" in out
    rc, out, _ = run(["info", str(prior_yaml), "--json"], capsys)
    assert rc == 0
    info = json.loads(out)
    assert (info["width"], info["height"]) == (40, 30)
    assert info["resolution"] == pytest.approx(RES)
    assert info["origin"] == pytest.approx([-0.5, -0.25, 0.0])
    assert info["size_m"] == pytest.approx([2.0, 1.5])
    assert info["mode"] == "trinary"
    walls = 2 * 40 + 2 * 28
    assert info["cells"] == {"free": 40 * 30 - walls - 48, "occupied": walls, "intermediate": 0, "unknown": 48}
    assert Path(info["image"]).name == "lab.pgm"


def test_info_of_a_real_map(capsys: pytest.CaptureFixture[str]) -> None:
    path = Path(__file__).parents[1] / "data" / "maps" / "nav2_bringup" / "tb3_sandbox.yaml"
    if not path.exists():
        pytest.skip("tests/data maps not present")
    rc, out, _ = run(["info", str(path), "--json"], capsys)
    assert rc == 0
    info = json.loads(out)
    grid = load_map(path)
    assert (info["width"], info["height"]) == (grid.width, grid.height)
    assert sum(info["cells"].values()) == grid.width * grid.height


# ---------------------------------------------------------------------------------------------
# Bad input: exit 2, one line "error: ..." naming the argument or file, nothing written.


@pytest.mark.parametrize(
    ("extra", "names"),
    [
        (["--polygon", "0,0 1,0", "--keep-off", "inside"], ["--polygon", "3"]),
        (["--polygon", "0,0 1,0 0,0", "--keep-off", "inside"], ["--polygon", "distinct"]),
        (["--polygon", "0,0 1,1 2,2", "--keep-off", "inside"], ["--polygon", "area"]),
        (["--polygon", "nan,1 1,0 1,1", "--keep-off", "inside"], ["--polygon", "finite"]),
        (["--polygon", "0,0 inf,0 1,1", "--keep-off", "inside"], ["--polygon", "finite"]),
        (["--polygon", "0,0 1,0 1", "--keep-off", "inside"], ["--polygon", "X,Y"]),
        (["--polygon", "0,0 1,0 a,b", "--keep-off", "inside"], ["--polygon"]),
        (["--polygon", POLY_A, "--seed", "nan,1"], ["--seed", "finite"]),
        (["--polygon", POLY_A, "--seed", "0.3"], ["--seed"]),
    ],
)
def test_bad_polygon_or_seed(
    tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str], extra: list[str], names: list[str]
) -> None:
    before = snapshot(tmp_path)
    rc, _, err = run(["apply", str(prior_yaml), *extra, "-o", str(tmp_path / "out" / "lab.yaml")], capsys)
    assert rc == 2
    assert_one_line_error(err, *names)
    assert snapshot(tmp_path) == before


def test_missing_prior_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "nope.yaml"
    rc, _, err = run(apply_args(missing, tmp_path / "out.yaml", POLY_A, "--keep-off", "inside"), capsys)
    assert rc == 2
    assert_one_line_error(err, "nope.yaml")
    assert list(tmp_path.iterdir()) == []


def test_prior_with_a_missing_image(tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]) -> None:
    prior_yaml.with_suffix(".pgm").unlink()
    before = snapshot(tmp_path)
    rc, _, err = run(apply_args(prior_yaml, tmp_path / "out.yaml", POLY_A, "--keep-off", "inside"), capsys)
    assert rc == 2
    assert_one_line_error(err, "lab.pgm", "image")
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("spelling", ["same", "dotdot", "symlink"])
def test_out_equal_to_the_prior_is_refused(
    tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str], spelling: str
) -> None:
    if spelling == "same":
        out = prior_yaml
    elif spelling == "dotdot":
        (tmp_path / "sub").mkdir()
        out = tmp_path / "sub" / ".." / "maps" / "lab.yaml"
    else:
        out = tmp_path / "alias.yaml"
        out.symlink_to(prior_yaml)
    before = snapshot(tmp_path)
    rc, _, err = run(apply_args(prior_yaml, out, POLY_A, "--keep-off", "inside"), capsys)
    assert rc == 2
    assert_one_line_error(err, "--out", "prior")
    assert snapshot(tmp_path) == before


def test_out_whose_image_would_overwrite_the_prior_image_is_refused(
    tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    before = snapshot(tmp_path)
    rc, _, err = run(apply_args(prior_yaml, prior_yaml.with_suffix(".yml"), POLY_A, "--keep-off", "inside"), capsys)
    assert snapshot(tmp_path) == before
    assert rc == 2
    assert_one_line_error(err, "--out")


@pytest.mark.parametrize("target", ["prior", "out"])
def test_nav2_mask_over_a_map_is_refused(
    tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str], target: str
) -> None:
    out = tmp_path / "taught.yaml"
    mask = prior_yaml if target == "prior" else out
    before = snapshot(tmp_path)
    rc, _, err = run(apply_args(prior_yaml, out, POLY_A, "--keep-off", "inside", "--nav2-mask", str(mask)), capsys)
    assert rc == 2
    assert_one_line_error(err, "--nav2-mask")
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize(
    ("polygon", "why"),
    [
        ("5,5 6,5 6,6", "wholly outside"),
        ("-3,-3 -1,-3 -1,-1 -3,-1", "wholly outside"),
        ("0.01,0.01 0.02,0.01 0.02,0.02", "smaller than a cell"),
    ],
)
@pytest.mark.parametrize("side", ["inside", "outside"])
def test_polygon_wholly_outside_the_map_or_too_small_is_an_error_and_writes_nothing(
    tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str], polygon: str, why: str, side: str
) -> None:
    # The last polygon is on the map but holds no cell centre (centres sit at 0.025 + k * 0.05):
    # "too small" and "wholly outside" are told apart, both exit 2.
    before = snapshot(tmp_path)
    rc, _, err = run(apply_args(prior_yaml, tmp_path / "out.yaml", polygon, "--keep-off", side), capsys)
    assert rc == 2
    assert_one_line_error(err, "--polygon")
    assert why in err and "lab.yaml" in err
    assert snapshot(tmp_path) == before


def test_outside_polygon_on_an_existing_posterior_changes_nothing(
    taught: Path, capsys: pytest.CaptureFixture[str], prior_yaml: Path
) -> None:
    before = snapshot(taught.parent)
    rc, _, err = run(apply_args(prior_yaml, taught, "5,5 6,5 6,6", "--keep-off", "inside"), capsys)
    assert rc == 2
    assert_one_line_error(err, "wholly outside")
    assert snapshot(taught.parent) == before


@pytest.mark.parametrize("value", ["0", "101", "-5"])
def test_bad_value_writes_nothing(
    tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str], value: str
) -> None:
    before = snapshot(tmp_path)
    argv = apply_args(prior_yaml, tmp_path / "out.yaml", POLY_A, "--keep-off", "inside", "--value", value)
    rc, _, err = run(argv, capsys)
    assert rc == 2
    assert_one_line_error(err, "value")
    assert snapshot(tmp_path) == before


def test_bad_value_names_the_value_argument(
    tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = apply_args(prior_yaml, tmp_path / "out.yaml", POLY_A, "--keep-off", "inside", "--value", "0")
    rc, _, err = run(argv, capsys)
    assert rc == 2
    assert_one_line_error(err, "--value")
    assert "--polygon" not in err


def test_value_the_posterior_file_cannot_hold_is_not_silently_lost(
    tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out.yaml"
    rc, _, err = run(apply_args(prior_yaml, out, POLY_A, "--keep-off", "inside", "--value", "20"), capsys)
    if rc == 2:  # refusing is one acceptable fix
        assert_one_line_error(err, "--value")
        assert not out.exists()
        return
    assert rc == 0
    reg = load_registry(tmp_path / "out.borders.json")
    prior = load_map(prior_yaml)
    kept = virtual_mask(prior, reg.borders)
    assert np.all(load_map(out).data[kept] == 20)


def test_registry_of_another_prior_is_refused(
    tmp_path: Path, prior_yaml: Path, taught: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    other = tmp_path / "maps" / "other.yaml"
    save_map(make_prior(), other)
    before = snapshot(tmp_path)
    rc, _, err = run(apply_args(other, taught, POLY_A, "--keep-off", "inside"), capsys)
    assert rc == 2
    assert_one_line_error(err, "lab.borders.json", "other.yaml")
    assert snapshot(tmp_path) == before


def test_remove_of_an_unknown_id(taught: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = snapshot(taught.parent)
    rc, _, err = run(["borders", "remove", "b9", "--map", str(taught)], capsys)
    assert rc == 2
    assert_one_line_error(err, "b9", "b1, b2")
    assert snapshot(taught.parent) == before


def test_undo_with_nothing_to_undo(tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "t" / "lab.yaml"
    run(apply_args(prior_yaml, out, POLY_A, "--keep-off", "inside"), capsys)
    run(["borders", "undo", "--map", str(out)], capsys)
    before = snapshot(tmp_path)
    rc, _, err = run(["borders", "undo", "--map", str(out)], capsys)
    assert rc == 2
    assert_one_line_error(err, "undo")
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("action", [["list"], ["undo"], ["rebuild"], ["remove", "b1"]])
def test_borders_without_a_registry(
    tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str], action: list[str]
) -> None:
    before = snapshot(tmp_path)
    rc, _, err = run(["borders", *action, "--map", str(prior_yaml)], capsys)
    assert rc == 2
    assert_one_line_error(err, "lab.borders.json")
    assert snapshot(tmp_path) == before


def test_malformed_registry_is_reported_by_apply(
    taught: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    reg = taught.parent / "lab.borders.json"
    reg.write_text('{"format": "virtual-borders/registry", "version": 1, "prior": "x", "borders": 3}')
    before = snapshot(taught.parent)
    rc, _, err = run(apply_args(prior_yaml, taught, POLY_A, "--keep-off", "inside"), capsys)
    assert rc == 2
    assert_one_line_error(err, "lab.borders.json", "'borders'")
    assert snapshot(taught.parent) == before


def test_out_under_a_regular_file(tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "afile").write_text("x")
    before = snapshot(tmp_path)
    rc, _, err = run(apply_args(prior_yaml, tmp_path / "afile" / "out.yaml", POLY_A, "--keep-off", "inside"), capsys)
    assert rc == 2
    assert_one_line_error(err, "out")
    assert snapshot(tmp_path) == before


def test_unwritable_nav2_mask_writes_nothing(
    tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "afile").write_text("x")
    before = snapshot(tmp_path)
    out = tmp_path / "out.yaml"
    rc, _, err = run(
        apply_args(prior_yaml, out, POLY_A, "--keep-off", "inside", "--nav2-mask", str(tmp_path / "afile" / "m.yaml")),
        capsys,
    )
    assert rc == 2
    assert_one_line_error(err, "afile")
    assert snapshot(tmp_path) == before


def test_info_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, _, err = run(["info", str(tmp_path / "none.yaml")], capsys)
    assert rc == 2
    assert_one_line_error(err, "none.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "image: x.pgm\nresolution: -1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.2\n"
    )
    rc, _, err = run(["info", str(bad)], capsys)
    assert rc == 2
    assert_one_line_error(err, "bad.yaml", "resolution")


@pytest.mark.parametrize(
    "argv",
    [
        ["apply"],
        ["apply", "p.yaml", "--keep-off", "inside", "-o", "o.yaml"],  # no --polygon
        ["apply", "p.yaml", "--polygon", POLY_A, "--seed", "1,1", "--keep-off", "inside", "-o", "o.yaml"],
        ["apply", "p.yaml", "--polygon", POLY_A, "--keep-off", "sideways", "-o", "o.yaml"],
        ["apply", "p.yaml", "--polygon", POLY_A, "--keep-off", "inside", "-o", "o.yaml", "--value", "x"],
        ["borders"],
        ["borders", "forget", "--map", "o.yaml"],
        ["borders", "remove", "--map", "o.yaml"],
        ["info"],
        ["frobnicate"],
        [],
    ],
)
def test_usage_errors_are_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, argv: list[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    _, err = capsys.readouterr()
    assert_one_line_error(err)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["apply"],
        ["borders"],
        ["borders", "list"],
        ["borders", "remove"],
        ["borders", "undo"],
        ["borders", "rebuild"],
        ["info"],
    ],
)
def test_help_exits_0(capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main([*argv, "--help"])
    assert info.value.code in (0, None)
    out, _ = capsys.readouterr()
    assert "usage:" in out


def test_apply_help_documents_the_options(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["apply", "--help"])
    out, _ = capsys.readouterr()
    for option in ("--polygon", "--seed", "--keep-off", "--out", "--value", "--nav2-mask"):
        assert option in out


def test_seed_decides_the_side(tmp_path: Path, prior_yaml: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "o.yaml"
    assert run(apply_args(prior_yaml, out, POLY_A, "--seed", "1.2,1.0"), capsys)[0] == 0
    (b,) = load_registry(tmp_path / "o.borders.json").borders
    assert b.side is KeepOffSide.OUTSIDE
    assert isinstance(b, Border)
    assert math.isclose(float(b.seed[0]), 1.2)
