"""The process environment the ROS 2 wheels from PyPI need, and the re-exec that provides it.

The wheels (ros-kilted-*) install the ROS libraries into ``<venv>/lib`` and the ament resource
index into ``<venv>``; the middleware loads its type support and RMW plugins through both:
``LD_LIBRARY_PATH`` (read once by the dynamic loader at process start, hence the re-exec) and
``AMENT_PREFIX_PATH``. (The wheels re-execute every Python process once to set LD_LIBRARY_PATH
for their vendored libraries, but not AMENT_PREFIX_PATH.) A sourced ROS 2 installation
(``/opt/ros/jazzy``) sets both itself; then nothing is changed.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..errors import ConfigError

# Set in the re-executed process, so it never re-executes again.
_MARK = "VBORDERS_ROS2_ENV"
_BOOTSTRAP_GUARD = "_ROS_WHEELS_BOOTSTRAP_COMPLETE"


def wheel_prefix() -> Path | None:
    """The prefix the rclpy wheel was installed into (this interpreter's venv), or None when
    rclpy comes from elsewhere (a sourced ROS 2 installation) or is missing."""
    prefix = Path(sys.prefix)
    if (prefix / "share" / "ament_index").is_dir() and any((prefix / "lib").glob("librcl.so*")):
        return prefix
    return None


def _joined(value: str, first: str) -> str:
    parts = [p for p in value.split(os.pathsep) if p]
    return os.pathsep.join([first, *[p for p in parts if p != first]])


def ros2_environment(base: Mapping[str, str], prefix: Path) -> dict[str, str]:
    """``base`` with ``prefix/lib`` first on LD_LIBRARY_PATH and ``prefix`` first on
    AMENT_PREFIX_PATH (other entries kept after them)."""
    env = dict(base)
    env["LD_LIBRARY_PATH"] = _joined(env.get("LD_LIBRARY_PATH", ""), str(prefix / "lib"))
    env["AMENT_PREFIX_PATH"] = _joined(env.get("AMENT_PREFIX_PATH", ""), str(prefix))
    return env


def needs_setup(env: Mapping[str, str], prefix: Path) -> bool:
    """Whether ``env`` lacks the wheel prefix on either path variable."""
    lib = env.get("LD_LIBRARY_PATH", "").split(os.pathsep)
    ament = env.get("AMENT_PREFIX_PATH", "").split(os.pathsep)
    return str(prefix / "lib") not in lib or str(prefix) not in ament


def ensure_environment(argv: Sequence[str]) -> None:
    """Re-execute this command (``python -m virtual_borders.cli ARGV``) with the wheels'
    environment when it is missing; returns when it is in place (or not needed)."""
    prefix = wheel_prefix()
    if prefix is None or os.environ.get(_MARK) == "1" or not needs_setup(os.environ, prefix):
        return
    env = ros2_environment(os.environ, prefix)
    env[_MARK] = "1"
    # The wheels' own start-up hook (ros_wheels_bootstrapper.pth) adds their vendored library
    # folders (site-packages/ros_*.libs) to LD_LIBRARY_PATH once per process tree, guarded by
    # this variable: let it run again in the new process, whose LD_LIBRARY_PATH is ours.
    env.pop(_BOOTSTRAP_GUARD, None)
    sys.stdout.flush()
    sys.stderr.flush()
    os.execve(sys.executable, [sys.executable, "-m", "virtual_borders.cli", *argv], env)


def import_rclpy() -> Any:
    """rclpy, or a ConfigError saying how to install it."""
    try:
        import rclpy
    except ImportError as exc:
        raise ConfigError(
            f"rclpy is not importable ({exc}): make a venv of its own (no system site packages) and "
            "`pip install -e '.[ros2]'` into it (see the README's ROS 2 section), or source a ROS 2 installation"
        ) from None
    return rclpy
