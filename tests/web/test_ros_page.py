"""``~web_port``: the ROS 1 teaching node (its own process, on a real rosmaster) serves the page
bound to its teaching service. Skipped without ROS 1, except in CI."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from .conftest import rotated_prior

pytestmark = [pytest.mark.ros]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _need_ros() -> None:
    try:
        import rospy  # noqa: F401
    except ImportError:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail("CI=true but rospy is not installed")
        pytest.skip("ROS 1 is not installed")
    if shutil.which("rosmaster") is None:
        pytest.skip("rosmaster is not on PATH")


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)


def test_web_port_serves_the_page_bound_to_the_node(tmp_path: Path) -> None:
    _need_ros()
    prior = rotated_prior(tmp_path)
    master_port, web_port = _free_port(), _free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{master_port}", ROS_IP="127.0.0.1",
               ROS_HOME=str(tmp_path / "ros_home"), PYTHONUNBUFFERED="1")
    env.pop("ROS_HOSTNAME", None)
    env.pop("ROS_NAMESPACE", None)
    with open(tmp_path / "master.log", "wb") as mlog, open(tmp_path / "teach.log", "wb") as tlog:
        master = subprocess.Popen(["rosmaster", "--core", "-p", str(master_port)], env=env, stdout=mlog,
                                  stderr=subprocess.STDOUT)
        teach = subprocess.Popen([sys.executable, "-m", "virtual_borders.cli", "ros", "teach",
                                  f"_prior_map_yaml:={prior}", f"_web_port:={web_port}"], env=env,
                                 stdout=tlog, stderr=subprocess.STDOUT)
    try:
        url = ""
        deadline = time.monotonic() + 60
        while not url and time.monotonic() < deadline:
            assert teach.poll() is None, (tmp_path / "teach.log").read_text()
            m = re.search(r"web page: (http://\S+)", (tmp_path / "teach.log").read_text())
            url = m.group(1) if m else ""
            time.sleep(0.1)
        assert url, (tmp_path / "teach.log").read_text()
        assert url.startswith(f"http://127.0.0.1:{web_port}/?token=")
        base, token = url.split("/?token=")
        with urllib.request.urlopen(f"{base}/api/state?token={token}", timeout=10) as res:
            state = json.loads(res.read())
        assert state["live"] and state["map"]["width"] == 120 and state["teaching"]["state"] == "waiting"
        # An edit goes to the node's service, which waits for its camera: the page gets its message.
        body = json.dumps({"polygon": [[3, 0], [4, 0], [4, 1]], "side": "inside"}).encode()
        req = urllib.request.Request(f"{base}/api/borders?token={token}", data=body, method="POST",
                                     headers={"Content-Type": "application/json"})
        with pytest.raises(urllib.error.HTTPError) as info:
            urllib.request.urlopen(req, timeout=10)
        assert info.value.code == 400
        assert json.loads(info.value.read())["error"].startswith("not ready: waiting for camera_info")
        with pytest.raises(urllib.error.HTTPError) as info:
            urllib.request.urlopen(f"{base}/api/state", timeout=10)
        assert info.value.code == 403
    finally:
        _stop(teach)
        _stop(master)
