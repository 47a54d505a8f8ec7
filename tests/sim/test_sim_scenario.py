"""Scenario files: the documented keys, defaults, overrides and clear errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from virtual_borders.core.border import KeepOffSide
from virtual_borders.errors import ConfigError
from virtual_borders.sim.scenario import demo_scenario, load_scenario
from virtual_borders.sim.teacher import TeacherStyle
from virtual_borders.teaching.config import BorderSource, KeepOffMethod

BASE = """\
map: lab
border: [[2.0, 1.0], [3.0, 1.0], [3.0, 2.0], [2.0, 2.0]]
keep_off: inside
start_pose: [1.0, 1.0, 0.0]
seed: 4
"""


def _write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_demo_scenario_loads() -> None:
    s = demo_scenario()
    assert s.name == "carpet"
    assert s.map_path is None
    assert s.keep_off is KeepOffSide.INSIDE
    assert s.border_length_m == pytest.approx(6.4)


def test_minimal_scenario_gets_defaults(tmp_path: Path) -> None:
    s = load_scenario(_write(tmp_path, BASE))
    assert s.name == "s" and s.seed == 4 and s.cancel_at_s is None
    assert s.camera.rate_hz == 15.0
    assert s.start_pose.as_tuple() == (1.0, 1.0, 0.0)


def test_overrides_reach_every_section(tmp_path: Path) -> None:
    text = (
        BASE
        + """\
cancel_at_s: 12
robot: {max_v_m_s: 0.5}
camera: {rate_hz: 10, pitch_deg: 30}
noise:
  odometry: {alpha1: 0.02}
  localization: {sigma_xy_m: 0.05}
teacher: {speed_m_s: 0.3, hide_at_s: 4, hide_for_s: 2}
teaching:
  keep_off_method: PAPER
  border_source: marker_trail
  controller: {stop_distance_m: 0.6}
markers: {debounce_frames: 2}
"""
    )
    s = load_scenario(_write(tmp_path, text))
    assert s.cancel_at_s == 12.0
    assert s.robot.max_v_m_s == 0.5
    assert (s.camera.rate_hz, s.camera.pitch_deg) == (10.0, 30.0)
    assert s.noise.odometry.alpha1 == 0.02 and s.noise.localization.sigma_xy_m == 0.05
    assert s.teacher.hide_at_s == 4.0
    assert s.teaching.keep_off_method is KeepOffMethod.PAPER
    assert s.teaching.border_source is BorderSource.MARKER_TRAIL
    assert s.teaching.controller.stop_distance_m == 0.6
    assert s.markers == {"debounce_frames": 2}


def test_map_path_is_relative_to_the_file(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    p = _write(tmp_path / "sub", BASE.replace("map: lab", "map: ../maps/room.yaml"))
    assert load_scenario(p).map_path == tmp_path / "sub" / "../maps/room.yaml"


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        (BASE + "sed: 3\n", r"s\.yaml: unknown key 'sed' \(did you mean 'seed'\?\)"),
        (BASE + "teacher: {sped_m_s: 0.3}\n", r"unknown key 'teacher\.sped_m_s' \(did you mean 'teacher\.speed_m_s'"),
        (BASE + "teaching: {controller: {stop_distanse_m: 1}}\n", r"mean 'teaching\.controller\.stop_distance_m'"),
        (BASE + "noise: {odometri: {}}\n", r"did you mean 'noise\.odometry'"),
        (BASE.replace("keep_off: inside", "keep_off: inner"), r"key 'keep_off': expected one of inside, outside"),
        (BASE.replace("seed: 4", "seed: four"), r"key 'seed': expected an integer"),
        (BASE.replace("[1.0, 1.0, 0.0]", "[1.0, 1.0]"), r"key 'start_pose': expected \[x, y, yaw\]"),
        (BASE.replace("[[2.0, 1.0], [3.0, 1.0], [3.0, 2.0], [2.0, 2.0]]", "[[0, 0], [1, 1]]"), r"key 'border'"),
        (BASE + "robot: {max_v_m_s: fast}\n", r"key 'robot\.max_v_m_s': expected a number"),
        (BASE + "robot: {max_v_m_s: -1}\n", r"robot\.max_v_m_s: expected a finite number > 0"),
        (BASE + "teaching: {keep_off_method: guess}\n", r"expected one of paper, exact"),
        (BASE.replace("map: lab\n", ""), r"key 'map': expected a value"),
        ("- just a list\n", r"expected a mapping"),
        (BASE + "border: [\n", r"not valid YAML"),
    ],
)
def test_bad_scenarios_are_clear_errors(tmp_path: Path, text: str, pattern: str) -> None:
    p = _write(tmp_path, text)
    with pytest.raises(ConfigError, match=pattern) as info:
        load_scenario(p)
    assert str(p) in str(info.value)
    assert "\n" not in str(info.value)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such scenario file"):
        load_scenario(tmp_path / "nope.yaml")


def test_teacher_style_is_read(tmp_path: Path) -> None:
    s = load_scenario(_write(tmp_path, BASE + "teacher: {style: walk}\n"))
    assert s.teacher.style is TeacherStyle.WALK
    assert load_scenario(_write(tmp_path, BASE + "teacher: {style: novice}\n")).teacher.style is TeacherStyle.NOVICE
    assert load_scenario(_write(tmp_path, BASE)).teacher.style is TeacherStyle.GUIDE
    with pytest.raises(ConfigError, match=r"teacher\.style': expected one of walk, guide, novice, got 'run'"):
        load_scenario(_write(tmp_path, BASE + "teacher: {style: run}\n"))


def test_trials_key_is_accepted_and_selects_start_and_seed(tmp_path: Path) -> None:
    text = BASE + "trials:\n  - {start_pose: [1.0, 1.0, 0.0], seed: 4}\n  - {start_pose: [1.5, 2.5, -0.5], seed: 9}\n"
    s = load_scenario(_write(tmp_path, text))
    assert (s.start_pose.as_tuple(), s.seed) == ((1.0, 1.0, 0.0), 4)  # the top-level ones
    assert len(s.trials) == 2
    t2 = s.with_trial(2)
    assert (t2.start_pose.as_tuple(), t2.seed) == ((1.5, 2.5, -0.5), 9)
    assert t2.border.tolist() == s.border.tolist()
    with pytest.raises(ConfigError, match=r"argument --trial: expected 1\.\.2 .*got 3"):
        s.with_trial(3)
    with pytest.raises(ConfigError, match=r"key 'trials': expected a list of trials for --trial 1, got none"):
        load_scenario(_write(tmp_path, BASE)).with_trial(1)


def test_every_dataset_file_loads_as_a_scenario() -> None:
    from virtual_borders.evaluation.dataset import packaged_dataset_dir

    files = sorted(packaged_dataset_dir().glob("*.yaml"))
    assert len(files) == 10
    for f in files:
        s = load_scenario(f)
        assert len(s.trials) == 5 and s.with_trial(1).seed == s.seed


@pytest.mark.parametrize(
    ("trials", "pattern"),
    [
        ("trials: 3\n", r"key 'trials': expected a list of \{start_pose, seed\}, got 3"),
        ("trials: [[1, 2, 3]]\n", r"key 'trials\[0\]': expected a mapping"),
        ("trials:\n  - {start_pose: [1, 1, 0], sed: 2}\n", r"unknown key 'trials\[0\]\.sed' \(did you mean"),
        ("trials:\n  - {seed: 2}\n", r"key 'trials\[0\]\.start_pose': expected a value"),
        ("trials:\n  - {start_pose: [1, 1], seed: 2}\n", r"key 'trials\[0\]\.start_pose': expected \[x, y, yaw\]"),
        ("trials:\n  - {start_pose: [1, 1, 0], seed: -2}\n", r"key 'trials\[0\]\.seed': expected an integer >= 0"),
    ],
)
def test_bad_trials_are_clear_errors(tmp_path: Path, trials: str, pattern: str) -> None:
    with pytest.raises(ConfigError, match=pattern):
        load_scenario(_write(tmp_path, BASE + trials))
