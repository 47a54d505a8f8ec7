"""The HTTP + WebSocket server of the page (Starlette on uvicorn).

Routes (every one needs the token, see ``security``)::

    GET  /                         the page (static/index.html)
    GET  /static/<file>            its script and style (only the files shipped in static/)
    GET  /api/state                the snapshot: map, borders, live teaching
    GET  /api/map.png?level=…      the map image: overview (downscaled) or full
    POST /api/borders              draw a border {kind, polygon | line, side | seed, width, extend,
                                   speed_limit, label} (see ``backend.drawn_border``)
    POST /api/preview              the same body: what it would keep off, nothing written
    POST /api/borders/<id>/enabled {enabled}      POST /api/borders/<id>/label {label}
    POST /api/borders/<id>/width {width}          POST /api/borders/<id>/speed_limit {speed_limit}
    GET  /api/borders/<id>/region  a split's kept-off region as an image
    DELETE /api/borders/<id>       POST /api/undo
    POST /api/teaching/<cancel|undo|save>          (live teaching only)
    GET  /api/download/<posterior|keepout|speed>   a zip of that role's files
    GET  /api/camera.jpg           the newest camera frame (live teaching only)
    WS   /ws                       pushes "borders" and "live" messages

Edits run in a worker thread under the backend's lock; an error is a 400 whose ``error`` is the
project's one-line message. A poll every ``POLL_S`` picks up saves made elsewhere (the CLI).
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import socket
import sys
import threading
from collections.abc import AsyncIterator, Awaitable, Callable, MutableMapping
from dataclasses import dataclass
from importlib import resources
from typing import Any
from urllib.parse import parse_qs

from ..errors import ConfigError, VirtualBordersError
from .backend import Backend, ServiceBackend
from .security import TOKEN_HEADER, TOKEN_QUERY, Access, is_loopback

POLL_S = 0.3
STATIC_FILES = {"app.js": "text/javascript", "style.css": "text/css", "LICENSE.txt": "text/plain"}

Scope = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[MutableMapping[str, Any]]]
Send = Callable[[MutableMapping[str, Any]], Awaitable[None]]
ASGIApp = Callable[[Scope, Receive, Send], Awaitable[None]]


def _static(name: str) -> bytes:
    return resources.files("virtual_borders.web").joinpath("static").joinpath(name).read_bytes()


# ------------------------------------------------------------------------------ the guard


class Guard:
    """ASGI middleware: Host, Origin and token checks on every HTTP request and WebSocket."""

    def __init__(self, app: ASGIApp, access: Access) -> None:
        self.app = app
        self.access = access

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", ())}
        query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
        token = headers.get(TOKEN_HEADER) or (query.get(TOKEN_QUERY) or [None])[0]
        a = self.access
        why = a.check_host(headers.get("host")) or a.check_origin(headers.get("origin")) or a.check_token(token)
        if not why:
            await self.app(scope, receive, send)
            return
        if scope["type"] == "websocket":
            await receive()  # websocket.connect; closing before accept answers 403
            await send({"type": "websocket.close", "code": 1008, "reason": why[:120]})
            return
        body = json.dumps({"error": why}).encode()
        await send({"type": "http.response.start", "status": 403,
                    "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]})
        await send({"type": "http.response.body", "body": body})


# ------------------------------------------------------------------------------ the hub


class _Client:
    def __init__(self) -> None:
        self.pending: dict[str, str] = {}
        self.wake = asyncio.Event()


class Hub:
    """Fans messages out to the open WebSockets. ``publish`` may be called from any thread; a
    slow client gets only the newest message of each type (live frames are coalesced)."""

    def __init__(self) -> None:
        self.loop: asyncio.AbstractEventLoop | None = None
        self.clients: set[_Client] = set()

    def publish(self, msg: dict[str, Any]) -> None:
        loop = self.loop
        if loop is None or loop.is_closed():
            return
        text = json.dumps(msg, separators=(",", ":"))
        kind = str(msg.get("type", ""))
        with contextlib.suppress(RuntimeError):  # the loop closed meanwhile
            loop.call_soon_threadsafe(self._queue, kind, text)

    def _queue(self, kind: str, text: str) -> None:
        for c in self.clients:
            c.pending.pop(kind, None)  # re-insert: messages go out in the order they came
            c.pending[kind] = text
            c.wake.set()


# ------------------------------------------------------------------------------ the app


def build_app(backend: Backend, access: Access, poll_s: float = POLL_S) -> Any:
    """The ASGI app (Guard around Starlette) serving ``backend``."""
    from starlette.applications import Starlette
    from starlette.concurrency import run_in_threadpool
    from starlette.requests import Request
    from starlette.responses import HTMLResponse, JSONResponse, Response
    from starlette.routing import Route, WebSocketRoute
    from starlette.websockets import WebSocket, WebSocketDisconnect

    hub = Hub()
    backend.publish = hub.publish

    async def call(fn: Callable[..., Any], *args: Any) -> Any:
        try:
            return JSONResponse(await run_in_threadpool(fn, *args))
        except VirtualBordersError as exc:
            return JSONResponse({"error": str(exc)}, status_code=400)

    async def body_of(request: Request) -> Any:
        try:
            return await request.json()
        except ValueError:
            return None

    async def index(request: Request) -> Response:
        # The token was checked by the Guard; the script and style URLs carry it too.
        html = _static("index.html").decode("utf-8").replace("__TOKEN__", access.token)
        return HTMLResponse(html, headers={"cache-control": "no-store", "referrer-policy": "no-referrer"})

    async def static(request: Request) -> Response:
        name = request.path_params["name"]
        if name not in STATIC_FILES:  # only the shipped files; never a path from the request
            return JSONResponse({"error": f"no static file {name!r}"}, status_code=404)
        return Response(_static(name), media_type=STATIC_FILES[name], headers={"cache-control": "no-store"})

    async def state(request: Request) -> Response:
        return await call(backend.snapshot)

    async def map_png(request: Request) -> Response:
        level = request.query_params.get("level", "overview")
        try:
            data = await run_in_threadpool(backend.image, level)
        except VirtualBordersError as exc:
            return JSONResponse({"error": str(exc)}, status_code=400)
        return Response(data, media_type="image/png", headers={"cache-control": "private, max-age=3600"})

    async def draw(request: Request) -> Response:
        return await call(backend.draw, await body_of(request))

    async def preview(request: Request) -> Response:
        return await call(backend.preview, await body_of(request))

    def field_edit(key: str) -> Callable[[Request], Awaitable[Response]]:
        """POST /api/borders/<id>/<key> {key: value}: one field of one border."""

        async def handler(request: Request) -> Response:
            body = await body_of(request)
            arg = body.get(key) if isinstance(body, dict) else None
            return await call(backend.edit, key, request.path_params["bid"], arg)

        return handler

    async def region(request: Request) -> Response:
        return await call(backend.region, request.path_params["bid"])

    async def remove(request: Request) -> Response:
        return await call(backend.edit, "remove", request.path_params["bid"])

    async def undo(request: Request) -> Response:
        return await call(backend.edit, "undo")

    async def teaching(request: Request) -> Response:
        if not isinstance(backend, ServiceBackend):
            return JSONResponse({"error": "no teaching here: this page edits a map file"}, status_code=400)
        return await call(backend.teaching, request.path_params["what"])

    async def download(request: Request) -> Response:
        try:
            name, data = await run_in_threadpool(backend.download, request.path_params["role"])
        except VirtualBordersError as exc:
            return JSONResponse({"error": str(exc)}, status_code=400)
        return Response(data, media_type="application/zip",
                        headers={"content-disposition": f'attachment; filename="{name}"'})

    async def camera(request: Request) -> Response:
        data = backend.feed.camera_jpeg() if isinstance(backend, ServiceBackend) else b""
        if not data:
            return Response(status_code=204)
        return Response(data, media_type="image/jpeg", headers={"cache-control": "no-store"})

    async def ws(websocket: WebSocket) -> None:
        await websocket.accept()
        client = _Client()
        hub.clients.add(client)
        try:
            await websocket.send_text(json.dumps(await run_in_threadpool(backend.snapshot)))

            async def reader() -> None:
                with contextlib.suppress(WebSocketDisconnect):
                    while True:
                        await websocket.receive_text()  # the page sends nothing; notice a close

            read_task = asyncio.ensure_future(reader())
            while not read_task.done():
                wake = asyncio.ensure_future(client.wake.wait())
                await asyncio.wait({wake, read_task}, return_when=asyncio.FIRST_COMPLETED)
                wake.cancel()
                client.wake.clear()
                pending, client.pending = client.pending, {}
                for text in pending.values():
                    await websocket.send_text(text)
        except (WebSocketDisconnect, RuntimeError, OSError):
            pass
        finally:
            hub.clients.discard(client)

    async def poller() -> None:
        while True:
            await asyncio.sleep(poll_s)
            with contextlib.suppress(VirtualBordersError):
                await run_in_threadpool(backend.poll)

    @contextlib.asynccontextmanager
    async def lifespan(app: Any) -> AsyncIterator[None]:
        hub.loop = asyncio.get_running_loop()
        task = asyncio.ensure_future(poller())
        try:
            yield
        finally:
            task.cancel()
            hub.loop = None

    routes = [
        Route("/", index),
        Route("/static/{name}", static),
        Route("/api/state", state),
        Route("/api/map.png", map_png),
        Route("/api/borders", draw, methods=["POST"]),
        Route("/api/preview", preview, methods=["POST"]),
        *(Route(f"/api/borders/{{bid}}/{key}", field_edit(key), methods=["POST"])
          for key in ("enabled", "label", "width", "speed_limit")),
        Route("/api/borders/{bid}/region", region),
        Route("/api/borders/{bid}", remove, methods=["DELETE"]),
        Route("/api/undo", undo, methods=["POST"]),
        Route("/api/teaching/{what}", teaching, methods=["POST"]),
        Route("/api/download/{role}", download),
        Route("/api/camera.jpg", camera),
        WebSocketRoute("/ws", ws),
    ]
    app = Starlette(routes=routes, lifespan=lifespan)
    app.state.hub = hub
    return Guard(app, access)


# ------------------------------------------------------------------------------ running it


@dataclass
class Served:
    """A running server: its URL (with the token), and how to stop it."""

    url: str
    access: Access
    server: Any
    thread: threading.Thread | None = None

    def stop(self, timeout_s: float = 5.0) -> None:
        self.server.should_exit = True
        if self.thread is not None:
            self.thread.join(timeout_s)


def bind_socket(host: str, port: int) -> socket.socket:
    """The listening socket (port 0: a free one). ConfigError naming --port when it is taken."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as exc:
        sock.close()
        raise ConfigError(f"argument --port: cannot listen on {host}:{port} ({exc.strerror or exc})") from None
    sock.listen(128)
    sock.set_inheritable(True)
    return sock


def url_of(host: str, port: int, token: str, allow_hosts: tuple[str, ...] = ()) -> str:
    shown = host
    if host in ("0.0.0.0", "::", ""):
        shown = allow_hosts[0]
    if ":" in shown:
        shown = f"[{shown}]"
    return f"http://{shown}:{port}/?{TOKEN_QUERY}={token}"


def prepare(
    backend: Backend,
    host: str = "127.0.0.1",
    port: int = 8765,
    allow_hosts: tuple[str, ...] = (),
    token: str | None = None,
    poll_s: float = POLL_S,
) -> tuple[Served, socket.socket]:
    """Bind, build the app and the uvicorn server (not started)."""
    try:
        import starlette  # noqa: F401
        import uvicorn
    except ImportError as exc:
        raise ConfigError(
            f"web page: {exc.name} is not installed (pip install 'virtual-borders[web]')"
        ) from None

    if host in ("0.0.0.0", "::") or not is_loopback(host):
        # Checked before binding, so a missing --allow-host costs nothing.
        Access.for_bind(host, 1, allow_hosts, token)
    sock = bind_socket(host, port)
    real_port = int(sock.getsockname()[1])
    access = Access.for_bind(host, real_port, allow_hosts, token)
    app = build_app(backend, access, poll_s)
    threading.Thread(target=backend.warm, name="vborders-web-images", daemon=True).start()
    config = uvicorn.Config(app, log_level="warning", access_log=False, lifespan="on", ws="websockets-sansio"
                            if _has_sansio() else "auto")
    server = uvicorn.Server(config)
    return Served(url_of(host, real_port, access.token, allow_hosts), access, server), sock


def _has_sansio() -> bool:
    try:
        import uvicorn.protocols.websockets.websockets_sansio_impl  # noqa: F401
    except ImportError:
        return False
    return True


def warn_if_exposed(host: str) -> None:
    if not is_loopback(host):
        print(
            f"warning: serving on {host}: anyone on the network who has the token can edit the map; "
            "only the hosts given with --allow-host are accepted",
            file=sys.stderr,
        )


def serve_forever(backend: Backend, host: str = "127.0.0.1", port: int = 8765,
                  allow_hosts: tuple[str, ...] = (), announce: Callable[[str], None] = print) -> None:
    """Serve until interrupted (Ctrl+C), in this thread."""
    served, sock = prepare(backend, host, port, allow_hosts)
    warn_if_exposed(host)
    announce(served.url)
    try:
        served.server.run(sockets=[sock])
    finally:
        sock.close()


def serve_in_thread(backend: Backend, host: str = "127.0.0.1", port: int = 0,
                    allow_hosts: tuple[str, ...] = (), token: str | None = None,
                    poll_s: float = POLL_S) -> Served:
    """Serve in a daemon thread (the simulator's --web, the ROS node, tests); returns once it
    accepts connections."""
    served, sock = prepare(backend, host, port, allow_hosts, token, poll_s)
    warn_if_exposed(host)

    def run() -> None:
        try:
            served.server.run(sockets=[sock])
        finally:
            sock.close()

    served.thread = threading.Thread(target=run, name="vborders-web", daemon=True)
    served.thread.start()
    import time

    deadline = time.monotonic() + 10.0
    while not served.server.started and served.thread.is_alive() and time.monotonic() < deadline:
        time.sleep(0.01)
    if not served.server.started:
        raise ConfigError(f"web page: the server on {host}:{sock.getsockname()[1]} did not start")
    return served


@dataclass
class LivePage:
    """The page bound to a running teaching service (the ROS node's ``~web_port``): call
    ``frame`` after each processed frame, under the service's lock."""

    backend: ServiceBackend
    served: Served

    @property
    def url(self) -> str:
        return self.served.url

    def frame(self, t: float, pose: Any, image: Any = None) -> None:
        self.backend.feed.frame(t, pose, image)

    def stop(self) -> None:
        self.served.stop()


def serve_service(service: Any, lock: Any, port: int, host: str = "127.0.0.1",
                  on_change: Callable[[], None] | None = None,
                  log: Callable[[str], None] = print) -> LivePage:
    """Serve the live page for ``service`` (shared ``lock``) in a thread and log its URL.
    ``on_change`` runs under the lock after every edit made on the page."""
    backend = ServiceBackend(service, lock)
    if on_change is not None:
        backend.on_change.append(on_change)
    served = serve_in_thread(backend, host, port)
    log(f"web page: {served.url}")
    return LivePage(backend, served)
