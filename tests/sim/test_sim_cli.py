"""`vborders simulate` and `vborders demo`: the files they write and their errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from virtual_borders.cli import main
from virtual_borders.io.mapfile import load_map
from virtual_borders.io.registry import load_registry
from virtual_borders.sim.lab import build_lab

SCENARIO = """\
name: tiny
map: lab
border: [[2.5, 1.5], [3.3, 1.5], [3.3, 2.0], [2.5, 2.0]]
keep_off: outside
start_pose: [1.9, 1.5, 0.0]
seed: 5
time_limit_s: 120
"""


def test_simulate_writes_maps_registry_mask_json_and_picture(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(SCENARIO, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["simulate", str(scenario), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "tiny: success" in printed and "Jaccard" in printed
    doc = json.loads((out / "result.json").read_text())
    assert doc["success"] is True and doc["outcome"] == "done"
    assert doc["learned_keep_off"] == "outside"
    for key in (
        "jaccard",
        "iou",
        "border_deviation_m",
        "teaching_time_s",
        "border_length_m",
        "sim_time_s",
        "wall_time_s",
        "events",
    ):
        assert key in doc
    assert [e["kind"] for e in doc["events"] if e["source"] == "session" and e["kind"] != "target"][:3] == [
        "guide",
        "record",
        "finish",
    ]
    prior = load_map(out / "prior.yaml")
    assert prior == build_lab().grid
    posterior = load_map(out / "posterior.yaml")
    registry = load_registry(out / "posterior.borders.json")
    assert len(registry.borders) == 1 and registry.borders[0].side.value == "outside"
    # The registry rebuilds the posterior from the prior it names.
    assert registry.posterior(load_map(registry.prior)) == posterior
    mask = load_map(out / "posterior_keepout.yaml")
    assert mask.shape == prior.shape and set(mask.data.ravel().tolist()) <= {0, 100}
    assert (out / "result.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_simulate_cancel_writes_unchanged_map(tmp_path: Path) -> None:
    scenario = tmp_path / "cancel.yaml"
    scenario.write_text(SCENARIO.replace("time_limit_s: 120", "time_limit_s: 120\ncancel_at_s: 12"), encoding="utf-8")
    out = tmp_path / "out"
    assert main(["simulate", str(scenario), "--out", str(out)]) == 1
    assert load_map(out / "posterior.yaml") == load_map(out / "prior.yaml")
    assert load_registry(out / "posterior.borders.json").borders == ()
    assert json.loads((out / "result.json").read_text())["outcome"] == "cancelled"


def test_typo_in_scenario_is_one_line_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scenario = tmp_path / "typo.yaml"
    scenario.write_text(SCENARIO.replace("keep_off:", "keepoff:"), encoding="utf-8")
    assert main(["simulate", str(scenario), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err
    assert "typo.yaml" in err and "'keepoff'" in err and "did you mean 'keep_off'" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_demo_writes_everything(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "carpet: success" in printed and str(out / "teaching.gif") in printed
    for name in (
        "posterior.yaml",
        "posterior.pgm",
        "posterior.borders.json",
        "posterior_keepout.yaml",
        "posterior_keepout_params.yaml",
        "result.json",
        "result.png",
        "teaching.gif",
    ):
        assert (out / name).stat().st_size > 0
    assert (out / "teaching.gif").read_bytes()[:6] == b"GIF89a"


def test_simulate_runs_a_trial_of_a_dataset_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from virtual_borders.evaluation.dataset import packaged_dataset_dir
    from virtual_borders.sim.scenario import load_scenario

    path = packaged_dataset_dir() / "border_04m.yaml"
    trial = load_scenario(path).trials[1]
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--trial", "2", "--out", str(out)]) == 0
    assert "border_04m_t2: success" in capsys.readouterr().out
    config = json.loads((out / "result.json").read_text())["config"]
    assert config["seed"] == trial.seed
    assert config["start_pose"] == pytest.approx(list(trial.start_pose.as_tuple()))


def test_simulate_rejects_a_trial_out_of_range(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from virtual_borders.evaluation.dataset import packaged_dataset_dir

    path = packaged_dataset_dir() / "border_04m.yaml"
    assert main(["simulate", str(path), "--trial", "6", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: argument --trial: expected 1..5") and err.endswith("got 6")
    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(SCENARIO, encoding="utf-8")
    assert main(["simulate", str(scenario), "--trial", "1", "--out", str(tmp_path / "out")]) == 2
    assert "expected a list of trials for --trial 1, got none" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_refused_scenario_leaves_no_output_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Before the fix the output folder was created before the scenario's map was loaded, so
    # every refusal left an empty folder behind.
    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        "name: missing_map\nmap: missing.yaml\nstart_pose: [1.0, 1.0, 0.0]\n"
        "border: [[1.5, 1.0], [2.5, 1.0], [2.5, 2.0], [1.5, 2.0]]\nkeep_off: inside\n"
    )
    out = tmp_path / "out" / "run"
    assert main(["simulate", str(scenario), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "missing.yaml" in err[0]
    assert not (tmp_path / "out").exists()
