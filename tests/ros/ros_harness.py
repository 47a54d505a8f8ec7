"""Helpers of the ROS 1 tests that run against a real rosmaster: skip or fail without ROS, start
and stop child processes by their PID, wait with the children's logs in the failure."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

# Wall-clock bounds of every wait (s).
STARTUP_S = 30.0
TEACHING_S = 90.0
SHORT_S = 15.0


def require_ros() -> None:
    """Skip without ROS 1, except in CI (CI=true), where ROS must be there (.ci/run installs it)."""
    missing = []
    try:
        import rospy  # noqa: F401
        import std_srvs.srv  # noqa: F401
        import tf2_ros  # noqa: F401
    except ImportError as exc:
        missing.append(f"python module {exc.name}")
    for tool in ("rosmaster", "rostopic"):
        if shutil.which(tool) is None:
            missing.append(f"the {tool} command")
    if not missing:
        return
    why = "ROS 1 is not installed (" + ", ".join(missing) + "); see the README's ROS 1 section and .ci/run"
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail("CI=true but " + why)
    pytest.skip(why)


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_until(what: str, predicate: Callable[[], bool], timeout_s: float, procs: dict[str, Any]) -> None:
    """Poll ``predicate`` until true; fail naming ``what`` (with the children's logs) otherwise."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return
        for name, proc in procs.items():
            if proc.poll() is not None:
                pytest.fail(f"{name} exited with {proc.returncode} while waiting for {what}\n{logs(procs)}")
        time.sleep(0.05)
    pytest.fail(f"timed out after {timeout_s:.0f} s waiting for {what}\n{logs(procs)}")


def wait_registered(env: dict[str, str], topic: str, procs: dict[str, Any]) -> None:
    """Wait until the master lists a publisher of ``topic``: a node fully up, before the next one
    starts. rospy nodes that register their topics at the same moment can miss each other's
    publisher updates (a full run once saw the simulator and the teaching node never connect)."""
    import rosgraph

    master = rosgraph.Master("/vb_test", master_uri=env["ROS_MASTER_URI"])

    def listed() -> bool:
        publishers = master.getSystemState()[0]
        return any(name == topic and nodes for name, nodes in publishers)

    wait_until(f"{topic} on the master", listed, STARTUP_S, procs)


def logs(procs: dict[str, Any]) -> str:
    out = []
    for name, proc in procs.items():
        path = getattr(proc, "log_path", None)
        if path is not None and Path(path).exists():
            text = Path(path).read_text(errors="replace").splitlines()[-25:]
            out.append(f"--- {name} (last lines of {path})\n" + "\n".join(text))
    return "\n".join(out)


def stop(proc: subprocess.Popen[bytes], sig: int = signal.SIGTERM) -> None:
    """Stop one child by its PID: ``sig`` first, a kill if it does not go within 10 s."""
    if proc.poll() is not None:
        return
    with contextlib.suppress(ProcessLookupError):
        proc.send_signal(sig)
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=10)


def spawn(name: str, argv: list[str], env: dict[str, str], log_dir: Path) -> subprocess.Popen[bytes]:
    log_path = log_dir / f"{name}.log"
    log = open(log_path, "wb")  # noqa: SIM115 - the child writes to it until it is stopped
    proc = subprocess.Popen(argv, env=env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    log.close()
    proc.log_path = log_path  # type: ignore[attr-defined]
    return proc
