"""Who may use the page: the token on every request (HTTP and WebSocket), Host and Origin checks
against DNS rebinding, no request naming a file, 0.0.0.0 only with --allow-host."""

from __future__ import annotations

import json
import subprocess
import sys
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any

import pytest

from virtual_borders.errors import ConfigError
from virtual_borders.web.security import Access

from .conftest import Editor, rotated_prior


def _get(url: str, headers: dict[str, str] | None = None, method: str = "GET", body: Any = None) -> tuple[int, Any]:
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, method=method, headers={"Content-Type": "application/json",
                                                                          **(headers or {})})
    try:
        with urllib.request.urlopen(req, timeout=10) as res:
            raw = res.read()
            status = res.status
    except urllib.error.HTTPError as exc:
        raw, status = exc.read(), exc.code
    try:
        return status, json.loads(raw)
    except ValueError:
        return status, raw


def test_every_route_needs_the_token(editor: Editor) -> None:
    base = editor.base
    for path in ("/", "/static/app.js", "/api/state", "/api/map.png", "/api/download/posterior", "/api/camera.jpg"):
        status, body = _get(base + path)
        assert status == 403 and "missing access token" in body["error"], path
        status, body = _get(base + path + "?token=wrong")
        assert status == 403 and body["error"] == "wrong access token", path
    drawn = {"polygon": [[3, 0], [4, 0], [4, 1]], "side": "inside"}
    status, body = _get(base + "/api/borders", method="POST", body=drawn)
    assert status == 403
    assert editor.open().borders == ()
    status, body = _get(base + "/api/state?token=" + editor.token)
    assert status == 200 and body["type"] == "hello"
    status, body = _get(base + "/api/state", headers={"X-VB-Token": editor.token})
    assert status == 200


def test_foreign_origin_and_host_are_refused(editor: Editor) -> None:
    url = editor.base + "/api/state?token=" + editor.token
    port = editor.base.rsplit(":", 1)[1]
    status, body = _get(url, headers={"Origin": "http://evil.example"})
    assert status == 403 and "origin" in body["error"]
    status, body = _get(url, headers={"Origin": f"http://127.0.0.1:{int(port) + 1}"})
    assert status == 403
    # DNS rebinding: the attacker's name resolves to 127.0.0.1, the browser sends it as Host.
    status, body = _get(url, headers={"Host": f"evil.example:{port}"})
    assert status == 403 and "host 'evil.example'" in body["error"]
    status, _ = _get(url, headers={"Origin": f"http://localhost:{port}", "Host": f"localhost:{port}"})
    assert status == 200


def test_websocket_needs_token_and_origin(editor: Editor) -> None:
    from websockets.exceptions import InvalidStatus
    from websockets.sync.client import connect

    ws_base = editor.base.replace("http://", "ws://") + "/ws"
    with connect(ws_base + "?token=" + editor.token, origin=editor.base) as ws:  # type: ignore[arg-type]
        hello = json.loads(ws.recv(timeout=10))
        assert hello["type"] == "hello" and hello["map"]["width"] == 120
    for url, origin in ((ws_base, editor.base), (ws_base + "?token=nope", editor.base),
                        (ws_base + "?token=" + editor.token, "http://evil.example")):
        with pytest.raises(InvalidStatus) as info, connect(url, origin=origin):  # type: ignore[arg-type]
            pass
        assert info.value.response.status_code == 403


def test_no_request_names_a_file(editor: Editor) -> None:
    t = "?token=" + editor.token
    for path in ("/static/..%2f..%2fbackend.py", "/static/index.html", "/api/download/..%2fprior",
                 "/api/download/registry"):
        status, _ = _get(editor.base + path + t)
        assert status in (400, 404), path


def test_wildcard_host_needs_allow_host() -> None:
    with pytest.raises(ConfigError, match="--allow-host"):
        Access.for_bind("0.0.0.0", 8765)
    a = Access.for_bind("0.0.0.0", 8765, ("robot.lan",))
    assert a.check_host("robot.lan:8765") == ""
    assert a.check_host("127.0.0.1:8765") != ""  # only the names given
    loop = Access.for_bind("127.0.0.1", 8765)
    assert loop.check_host("localhost:8765") == "" and loop.check_host("[::1]:8765") == ""
    assert loop.check_host("127.0.0.1:8766") != "" and loop.check_host("127.0.0.1") != ""
    assert loop.check_origin("null") != "" and loop.check_origin(None) == ""


def test_serve_cli_refuses_a_prior_without_out_and_wildcard_without_allow_host(tmp_path: Path) -> None:
    prior = rotated_prior(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    r = subprocess.run([sys.executable, "-m", "virtual_borders.cli", "serve", str(prior)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and r.stderr.startswith("error: argument MAP.yaml:") and "-o" in r.stderr
    r = subprocess.run([sys.executable, "-m", "virtual_borders.cli", "serve", str(prior), "-o",
                        str(tmp_path / "post.yaml"), "--host", "0.0.0.0", "--port", "0"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--allow-host" in r.stderr and r.stderr.count("\n") == 1
    r = subprocess.run([sys.executable, "-m", "virtual_borders.cli", "serve", str(prior), "-o", str(prior)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "prior" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written, prior untouched
