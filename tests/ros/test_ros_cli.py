"""The ``vborders ros`` subcommands' argument handling (no ROS master needed)."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

import pytest

from virtual_borders.cli import build_parser, main


def test_sim_options_may_follow_the_scenario(monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[tuple[Any, list[str]]] = []
    monkeypatch.setattr("virtual_borders.ros.bridge.run_sim_bridge", lambda o, ros: seen.append((o, ros)) or 0)
    argv = ["ros", "sim", "s.yaml", "--lockstep", "_x:=1", "--encoding", "bgr8", "--camera-dropout", "20:1.5"]
    assert main(argv) == 0
    options, ros_args = seen[-1]
    assert options.scenario == Path("s.yaml") and options.lockstep and options.encoding == "bgr8"
    assert options.camera_dropout == (20.0, 1.5) and ros_args == ["_x:=1"]
    assert main(["ros", "sim", "--speed", "4", "s.yaml"]) == 0
    options, ros_args = seen[-1]
    assert not options.lockstep and options.speed == 4.0 and options.encoding == "mono8" and ros_args == []


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["ros", "sim", "s.yaml", "--lockstep", "--speed", "2"], "exclude each other"),
        (["ros", "sim", "s.yaml", "--speed", "0"], "--speed: expected a factor > 0"),
        (["ros", "sim", "s.yaml", "--camera-dropout", "soon"], "--camera-dropout: expected START:DURATION"),
        (["ros", "sim", "s.yaml", "--bogus"], "unrecognized argument '--bogus'"),
        (["ros", "teach", "camera"], "expected ROS arguments NAME:=VALUE, got 'camera'"),
    ],
)
def test_bad_arguments_are_one_line_errors(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("virtual_borders.ros.bridge.run_sim_bridge", lambda o, ros: 0)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and err.count("\n") == 1


def test_missing_scenario_is_an_error(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["ros", "sim", str(tmp_path / "nope.yaml"), "--lockstep"]) == 2
    assert "no such scenario file" in capsys.readouterr().err


def test_teach_without_rospy_says_how_to_install(capsys: pytest.CaptureFixture[str]) -> None:
    if importlib.util.find_spec("rospy") is not None:
        pytest.skip("rospy is installed: `ros teach` would start a node")
    assert main(["ros", "teach", "_rate:=10"]) == 2
    err = capsys.readouterr().err
    assert "rospy is not importable" in err and "--system-site-packages" in err


def test_package_path_holds_the_ros_package(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ros", "package-path"]) == 0
    pkg = Path(capsys.readouterr().out.strip())
    assert (pkg / "package.xml").exists() and (pkg / "teach.launch.xml").exists()
    assert "<name>virtual_borders</name>" in (pkg / "package.xml").read_text()


def test_help_needs_no_rospy() -> None:
    parser = build_parser()
    with pytest.raises(SystemExit) as done:
        parser.parse_args(["ros", "sim", "--help"])
    assert done.value.code == 0
