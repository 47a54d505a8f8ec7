"""ROS 2 tests: they run in the ROS 2 venv (``.venv-ros2``, made by ``make test``), apart from
the main run, because the ROS 2 wheels' message packages shadow ROS 1's of the same names.

Without rclpy the tests are skipped (with the reason shown); with CI=true a missing rclpy fails
them. Every test process talks on a private ROS_DOMAIN_ID with localhost-only discovery.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from typing import Any

import pytest

from virtual_borders.ros2.env import ros2_environment, wheel_prefix

# A domain of this run's own (0-101 are valid on Linux with the default port mapping).
DOMAIN_ID = str(20 + os.getpid() % 80)


def _environment() -> dict[str, str]:
    env = dict(os.environ)
    prefix = wheel_prefix()
    if prefix is not None:
        env = ros2_environment(env, prefix)
    env["ROS_DOMAIN_ID"] = DOMAIN_ID
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated; conflicts with the discovery range
    env["PYTHONUNBUFFERED"] = "1"
    return env


# Before rclpy is first imported: the middleware reads these when it starts (LD_LIBRARY_PATH is
# set for the child processes; this process relies on the wheels' own library paths).
os.environ.update(_environment())


def require_rclpy() -> None:
    """Skip without rclpy, except in CI (CI=true), where it must be there (make test installs it)."""
    try:
        import nav_msgs.msg  # noqa: F401
        import rclpy  # noqa: F401
        import std_srvs.srv  # noqa: F401
    except ImportError as exc:
        why = f"rclpy is not importable ({exc.name}): run the ROS 2 tests in .venv-ros2 (make test)"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail("CI=true but " + why)
        pytest.skip(why)
    if "rospy" in sys.modules:
        pytest.fail("ROS 1 (rospy) is loaded in this process: run tests/ros2 in its own venv and process")


@pytest.fixture(scope="session")
def ros2_env() -> dict[str, str]:
    """The environment for child processes (vborders ros2 …)."""
    require_rclpy()
    return _environment()


@pytest.fixture
def rclpy_context() -> Iterator[Any]:
    """An initialised rclpy context of its own (shut down afterwards)."""
    require_rclpy()
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx)
    try:
        yield ctx
    finally:
        rclpy.shutdown(context=ctx)
