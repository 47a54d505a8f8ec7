"""One rosmaster for the ROS tests, and this process as one node on it.

rospy lets a process join one master once (``init_node`` cannot be repeated), so the master is
started once per test session, on a free port with a private ROS_HOME; each test gets it with the
parameters of earlier tests removed (``ros_env``). The master is stopped with SIGTERM at the end.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest
from ros_harness import STARTUP_S, free_port, require_ros, spawn, stop, wait_until

# Parameters a test may leave on the master; removed before every test.
_LEFTOVERS = ("/use_sim_time", "/virtual_borders", "/virtual_borders_sim", "/robot1")


@pytest.fixture(scope="session")
def ros_graph(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    """The shared master's environment (ROS_MASTER_URI, ROS_IP, ROS_HOME), with this process
    joined as the node ``/vb_test_…`` (wall time)."""
    require_ros()
    tmp: Path = tmp_path_factory.mktemp("rosmaster")
    port = free_port()
    env = dict(os.environ)
    env.pop("ROS_HOSTNAME", None)
    env.pop("ROS_NAMESPACE", None)
    env.update(
        ROS_MASTER_URI=f"http://127.0.0.1:{port}",
        ROS_IP="127.0.0.1",
        ROS_HOME=str(tmp / "ros_home"),
        PYTHONUNBUFFERED="1",
    )
    master = spawn("rosmaster", ["rosmaster", "--core", "-p", str(port)], env, tmp)
    with pytest.MonkeyPatch.context() as mp:
        try:
            import rosgraph

            def up() -> bool:
                try:
                    rosgraph.Master("/vb_test", master_uri=env["ROS_MASTER_URI"]).getPid()
                    return True
                except Exception:
                    return False

            wait_until("rosmaster", up, STARTUP_S, {"rosmaster": master})
            # rospy reads the master's address from the environment.
            for key in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOME"):
                mp.setenv(key, env[key])
            mp.delenv("ROS_HOSTNAME", raising=False)
            import rospy

            rospy.init_node("vb_test", anonymous=True, disable_signals=True, disable_rostime=True)
            yield env
        finally:
            import rospy

            rospy.signal_shutdown("tests done")
            stop(master)


@pytest.fixture
def ros_env(ros_graph: dict[str, str]) -> dict[str, str]:
    """The shared master, without the parameters earlier tests left on it."""
    import rosgraph

    m = rosgraph.Master("/vb_test", master_uri=ros_graph["ROS_MASTER_URI"])
    for name in _LEFTOVERS:
        if m.hasParam(name):
            m.deleteParam(name)
    return dict(ros_graph)
