"""The environment the PyPI wheels need, and the CLI's re-exec into it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from virtual_borders.ros2.env import needs_setup, ros2_environment, wheel_prefix


def test_prefix_goes_first_and_other_entries_stay() -> None:
    prefix = Path("/opt/venv")
    env = ros2_environment({"LD_LIBRARY_PATH": f"/usr/lib{os.pathsep}/opt/venv/lib", "PATH": "/bin"}, prefix)
    assert env["LD_LIBRARY_PATH"] == f"/opt/venv/lib{os.pathsep}/usr/lib"
    assert env["AMENT_PREFIX_PATH"] == "/opt/venv"
    assert env["PATH"] == "/bin"
    assert needs_setup({}, prefix) and not needs_setup(env, prefix)


def test_the_cli_sets_the_environment_itself(ros2_env: dict[str, str]) -> None:
    """Started without LD_LIBRARY_PATH / AMENT_PREFIX_PATH, ``ensure_environment`` re-executes
    the command with them, and the command reaches rclpy's parameter checks."""
    if wheel_prefix() is None:
        import pytest

        pytest.skip("rclpy is not from the PyPI wheels here: nothing to set")
    env = {k: v for k, v in ros2_env.items() if k not in ("LD_LIBRARY_PATH", "AMENT_PREFIX_PATH")}
    script = (
        "from virtual_borders.ros2.env import ensure_environment\n"
        "ensure_environment(['ros2', 'teach', '--ros-args', '-p', 'green_id:=-3'])\n"
        "print('not re-executed')\n"
    )
    proc = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=60)
    assert "not re-executed" not in proc.stdout
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip() == "error: parameter green_id: expected a value in [0, 999], got -3"
