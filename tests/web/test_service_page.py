"""The page bound to a teaching service without a browser: the ROS parameter, edits through the
service (refused mid-teaching with the service's one-line message), the node's change hook."""

from __future__ import annotations

import json
import threading
import urllib.error
import urllib.request
from typing import Any

import numpy as np
import pytest

from virtual_borders.app.service import ServiceConfig, TeachingService
from virtual_borders.core.camera import CameraIntrinsics
from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.errors import ConfigError
from virtual_borders.ros.teach import teach_params
from virtual_borders.web.server import serve_service


def _post(url: str, body: Any) -> tuple[int, Any]:
    req = urllib.request.Request(url, data=json.dumps(body).encode(), method="POST",
                                 headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=10) as res:
            return res.status, json.loads(res.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def test_web_port_parameter() -> None:
    assert teach_params({}.get).web_port == 0
    assert teach_params({"web_port": 8765}.get).web_port == 8765
    with pytest.raises(ConfigError, match="parameter ~web_port"):
        teach_params({"web_port": 70000}.get)


def test_page_edits_go_through_the_service_and_call_the_change_hook() -> None:
    service = TeachingService(ServiceConfig())
    lock = threading.Lock()
    changes: list[int] = []
    with lock:
        service.set_prior(OccupancyGrid(np.zeros((40, 60), dtype=np.int8), 0.1, Pose2D(0.0, 0.0, 0.0)))
    page = serve_service(service, lock, 0, on_change=lambda: changes.append(len(service.borders)), log=lambda _m: None)
    try:
        base = page.url.split("/?")[0]
        token = page.url.split("token=")[1]
        drawn = {"polygon": [[1, 1], [3, 1], [3, 2], [1, 2]], "side": "inside"}
        # Not ready (no camera yet): the service refuses, and the page gets its message.
        status, body = _post(f"{base}/api/borders?token={token}", drawn)
        assert status == 400 and body["error"].startswith("not ready: waiting for camera_info")
        assert service.borders == () and changes == []
        page.frame(0.0, Pose2D(1.0, 1.0, 0.0))
        snapshot = page.backend.snapshot()
        assert snapshot["live"] and list(snapshot["teaching"]["pose"]) == [1.0, 1.0, 0.0]
        assert snapshot["teaching"]["state"] == "waiting"
        with lock:
            service.set_intrinsics(CameraIntrinsics(640, 480, 500.0, 500.0, 320.0, 240.0))
        status, body = _post(f"{base}/api/borders?token={token}", drawn)
        assert status == 200 and body["message"].startswith("added border b1")
        assert [b.source for b in service.borders] == ["drawn"]
        assert changes == [1]  # the node republishes its maps
        status, body = _post(f"{base}/api/borders/b1/label?token={token}", {"label": "desk"})
        assert status == 200 and service.borders[0].label == "desk"
        status, body = _post(f"{base}/api/teaching/undo?token={token}", {})
        assert status == 200 and service.borders == ()
        status, body = _post(f"{base}/api/teaching/cancel?token={token}", {})
        assert status == 400 and body["error"] == "no teaching to cancel (state idle)"
    finally:
        page.stop()
