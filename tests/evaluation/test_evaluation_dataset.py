"""The evaluation dataset: committed files equal the generator, every border is drivable and has
its target length, and the shapes, sides and start poses are what the protocol needs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from virtual_borders.cli import main
from virtual_borders.core.border import KeepOffSide
from virtual_borders.core.geometry import perimeter, signed_area
from virtual_borders.errors import ConfigError, MapFileError
from virtual_borders.evaluation.dataset import (
    LENGTH_TOLERANCE,
    Clearance,
    DatasetConfig,
    dataset_files,
    deep_merge,
    drivability_problems,
    is_convex,
    load_dataset,
    load_dataset_map,
    make_dataset,
    narrowest_feature,
    packaged_dataset_dir,
    scaled_to_length,
    start_mid_longest_edge,
)
from virtual_borders.sim.lab import build_lab
from virtual_borders.sim.world import CollisionChecker


@pytest.fixture(scope="module")
def generated():
    return make_dataset()


@pytest.fixture(scope="module")
def committed():
    return load_dataset()


def test_committed_files_equal_the_generator(generated):
    expected = dataset_files(generated)
    folder = packaged_dataset_dir()
    assert sorted(p.name for p in folder.glob("*.yaml")) == sorted(expected)
    for name, text in expected.items():
        assert (folder / name).read_text(encoding="utf-8") == text, f"{name} differs: run `vborders dataset {folder}`"


def test_ten_borders_of_4_to_13_m_within_2_percent(committed):
    assert [round(m.target_length_m) for m in committed] == list(range(4, 14))
    for m in committed:
        assert abs(m.length_m - m.target_length_m) <= LENGTH_TOLERANCE * m.target_length_m, m.name
        # Scaling hits the length exactly; only the 0.1 mm rounding of the file remains.
        assert m.length_m == pytest.approx(m.target_length_m, abs=2e-3)


def test_shapes_sides_and_trials(committed):
    assert sum(1 for m in committed if not is_convex(m.border)) >= 4
    sides = [m.keep_off for m in committed]
    assert KeepOffSide.INSIDE in sides and KeepOffSide.OUTSIDE in sides
    seeds = [t.seed for m in committed for t in m.trials]
    assert len(seeds) == 50 and len(set(seeds)) == 50
    for m in committed:
        assert len(m.trials) == 5
        assert len({(t.start_pose.x, t.start_pose.y) for t in m.trials}) == 5


def test_every_map_is_drivable(committed):
    grid = build_lab().grid
    cfg = DatasetConfig()
    robot = CollisionChecker(grid, 0.18)
    margin = CollisionChecker(grid, cfg.clearance_m - 1e-6)
    clear = Clearance(grid)
    for m in committed:
        assert drivability_problems(m.border, m.trials, grid, cfg, clear) == [], m.name
        # Cross-check with the simulator's own exact disc test.
        from virtual_borders.core.geometry import resample_polyline

        assert margin.clearance_ok(resample_polyline(m.border, 0.02)), m.name
        for t in m.trials:
            assert not robot.collides(t.start_pose.x, t.start_pose.y)


def test_every_trial_is_a_valid_scenario(committed):
    m = committed[0]
    for t in m.trials:
        sc = m.scenario(t.index)
        assert sc.seed == t.seed
        assert sc.start_pose == t.start_pose
        np.testing.assert_allclose(sc.border, m.border)
        assert sc.keep_off is m.keep_off
    over = m.scenario(1, {"noise": {"localization": {"sigma_xy_m": 0.0}}, "teacher": {"lead_m": 1.1}})
    assert over.noise.localization.sigma_xy_m == 0.0
    assert over.noise.localization.sigma_theta_deg == 1.5  # untouched keys keep their defaults
    assert over.teacher.lead_m == 1.1


def test_drivability_catches_a_border_against_the_wall():
    grid = build_lab().grid
    near_wall = np.array([[0.2, 0.2], [1.5, 0.2], [1.5, 1.0], [0.2, 1.0]])
    problems = drivability_problems(near_wall, (), grid, DatasetConfig())
    assert any("from an obstacle" in p for p in problems)


def test_narrow_notch_is_measured_and_rejected():
    # A U whose notch is 0.4 m wide and 0.8 m deep.
    u = np.array([[0, 0], [2.0, 0], [2.0, 1.2], [1.2, 1.2], [1.2, 0.4], [0.8, 0.4], [0.8, 1.2], [0, 1.2]], float)
    assert narrowest_feature(u, 1.5) == pytest.approx(0.4, abs=0.01)
    shifted = u + np.array([2.0, 1.0])
    problems = drivability_problems(shifted, (), build_lab().grid, DatasetConfig())
    assert any("narrowest" in p for p in problems)
    assert not is_convex(u)
    assert is_convex(np.array([[0, 0], [1, 0], [1, 0.5], [1, 1], [0, 1]], float))  # a collinear vertex


def test_scaling_hits_the_length_and_the_start_is_mid_edge():
    tpl = np.array([[0, 0], [3.0, 0], [3.0, 1.0], [0, 1.0]])
    s = scaled_to_length(tpl, 10.0)
    assert perimeter(s) == pytest.approx(10.0, abs=1e-12)
    np.testing.assert_allclose(0.5 * (s.min(axis=0) + s.max(axis=0)), [0, 0], atol=1e-12)
    cw = start_mid_longest_edge(s, clockwise=True)
    ccw = start_mid_longest_edge(s, clockwise=False)
    assert signed_area(cw) < 0 < signed_area(ccw)
    assert abs(signed_area(cw)) == pytest.approx(abs(signed_area(s)))
    # The first vertex is the middle of a longest edge (3.75 m long, at y = ±0.625).
    for p in (cw, ccw):
        assert math.isclose(abs(p[0][0]), 0.0, abs_tol=1e-12)
        assert math.isclose(abs(p[0][1]), 0.625, abs_tol=1e-12)


def test_deep_merge_merges_sections_and_copies():
    base = {"noise": {"odometry": {"alpha1": 1}, "localization": {"sigma_xy_m": 0.03}}, "seed": 1}
    out = deep_merge(base, {"noise": {"localization": {"sigma_xy_m": 0.0}}, "seed": 2})
    assert out == {"noise": {"odometry": {"alpha1": 1}, "localization": {"sigma_xy_m": 0.0}}, "seed": 2}
    assert base["noise"]["localization"]["sigma_xy_m"] == 0.03


def test_bad_dataset_files_are_clear_errors(tmp_path: Path):
    good = (packaged_dataset_dir() / "border_04m.yaml").read_text(encoding="utf-8")
    typo = tmp_path / "typo.yaml"
    typo.write_text(good.replace("trials:", "trails:"), encoding="utf-8")
    with pytest.raises(ConfigError, match=r"typo\.yaml: unknown key 'trails'"):
        load_dataset_map(typo)
    bad_trial = tmp_path / "bad.yaml"
    bad_trial.write_text(good.replace("seed: 405}", "seed: -1}"), encoding="utf-8")
    with pytest.raises(ConfigError, match=r"bad\.yaml: key 'trials\[5\]'"):
        load_dataset_map(bad_trial)
    with pytest.raises(ConfigError, match="no such dataset file"):
        load_dataset_map(tmp_path / "missing.yaml")
    with pytest.raises(ConfigError, match="expected dataset files"):
        load_dataset(tmp_path / "empty")


def test_dataset_command_writes_and_checks(tmp_path: Path, capsys):
    assert main(["dataset", str(tmp_path)]) == 0
    written = sorted(tmp_path.glob("*.yaml"))
    assert [p.name for p in written] == sorted(p.name for p in packaged_dataset_dir().glob("*.yaml"))
    assert all(p.read_bytes() == (packaged_dataset_dir() / p.name).read_bytes() for p in written)
    f = tmp_path / "border_07m.yaml"
    f.write_text(f.read_text(encoding="utf-8").replace("seed: 701", "seed: 799", 1), encoding="utf-8")
    assert main(["dataset", str(tmp_path), "--check"]) == 1
    assert "border_07m.yaml: differs" in capsys.readouterr().err
    assert main(["dataset"]) == 2


def _tb3_dataset_file(tmp_path: Path, map_value: str) -> Path:
    maps = Path(__file__).resolve().parents[2] / "src" / "virtual_borders" / "data" / "maps"
    (tmp_path / "maps").mkdir(parents=True)
    for ext in ("yaml", "pgm"):
        (tmp_path / "maps" / f"tb3_sandbox.{ext}").write_bytes((maps / f"tb3_sandbox.{ext}").read_bytes())
    f = tmp_path / "pillar.yaml"
    f.write_text(
        f"name: pillar\nmap: {map_value}\nkeep_off: inside\n"
        "border: [[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]]\n"
        "start_pose: [-1.6, -0.5, 0.3]\nseed: 1\ntrials:\n"
        "- {start_pose: [-1.6, -0.5, 0.3], seed: 1}\n- {start_pose: [0.55, -1.75, 1.8], seed: 2}\n",
        encoding="utf-8",
    )
    return f


def test_a_dataset_border_may_lie_on_any_map(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """Borders on a map_server map (here tb3_sandbox, relative to the file, the file itself
    named relative to the working directory): the trials' scenarios run on that map, so
    `vborders evaluate --dataset` tries a user's own map."""
    _tb3_dataset_file(tmp_path / "set", "maps/tb3_sandbox.yaml")
    monkeypatch.chdir(tmp_path)
    m = load_dataset_map(Path("set") / "pillar.yaml")
    assert m.map_path == (tmp_path / "set" / "maps" / "tb3_sandbox.yaml").resolve()
    sc = m.scenario(2)
    assert sc.map_path is not None and sc.map_path.resolve() == m.map_path
    assert sc.start_pose.x == pytest.approx(0.55) and sc.seed == 2
    from virtual_borders.sim.stepper import load_world

    assert load_world(sc).prior.resolution == pytest.approx(0.05)  # the map loads from there


def test_a_dataset_start_on_an_obstacle_of_its_map_is_a_clear_error(tmp_path: Path):
    f = _tb3_dataset_file(tmp_path, "maps/tb3_sandbox.yaml")
    f.write_text(f.read_text(encoding="utf-8").replace("[0.55, -1.75, 1.8]", "[0.0, 0.0, 0.3]"), encoding="utf-8")
    with pytest.raises(ConfigError, match=r"pillar\.yaml: key 'start_pose'.* an obstacle at \(0\.0, 0\.0\)"):
        load_dataset_map(f)
    with pytest.raises(MapFileError, match=r"missing\.yaml: expected an existing map YAML file"):
        load_dataset_map(_tb3_dataset_file(tmp_path / "other", "maps/missing.yaml"))
