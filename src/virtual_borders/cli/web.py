"""``vborders serve``: the web page on a taught map; and the ``--web`` mode of simulate/demo."""

from __future__ import annotations

import argparse
import contextlib
import sys
import threading
import time
from pathlib import Path
from typing import Any

from ..errors import ConfigError

DEFAULT_PORT = 8765
DEFAULT_HOST = "127.0.0.1"


def _add_server_args(p: argparse.ArgumentParser, port: int = DEFAULT_PORT) -> None:
    p.add_argument("--port", type=int, default=port, help=f"TCP port (default {port}; 0 picks a free one)")
    p.add_argument("--host", default=DEFAULT_HOST,
                   help=f"address to listen on (default {DEFAULT_HOST}; 0.0.0.0 exposes the page to the network, "
                   "with a warning, and then needs --allow-host)")
    p.add_argument("--allow-host", action="append", default=[], metavar="NAME",
                   help="a host name or address the page may be opened by (Host/Origin check against DNS "
                   "rebinding); repeatable")


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "serve",
        help="open a taught map in a web page: see, draw, remove and toggle borders",
        description=(
            "Serve a web page on MAP.yaml: the map with every border, a list of them, drawing new "
            "ones, removing, undoing, enabling/disabling and labelling them. Every edit is saved at "
            "once as a whole bundle (posterior, registry, Nav2 mask and its parameters). MAP.yaml "
            "is a posterior with its registry (opened in place), or a prior with -o naming the "
            "posterior to write (the prior is never written). Prints the URL with its access token."
        ),
    )
    p.add_argument("map", type=Path, metavar="MAP.yaml", help="a posterior with its registry, or a prior (with -o)")
    p.add_argument("-o", "--out", type=Path, metavar="POSTERIOR.yaml",
                   help="the posterior to write when MAP.yaml is a prior")
    _add_server_args(p)
    p.set_defaults(func=cmd_serve)


def _check_port(port: int) -> None:
    if not 0 <= port <= 65535:
        raise ConfigError(f"argument --port: expected 0..65535, got {port}")


def cmd_serve(args: argparse.Namespace) -> int:
    from ..io.registry import registry_path_for
    from ..io.workspace import Workspace
    from ..web.backend import EditorBackend
    from ..web.server import serve_forever

    _check_port(args.port)
    if args.out is None and not registry_path_for(args.map).exists():
        raise ConfigError(
            f"argument MAP.yaml: {args.map} has no registry beside it; to start from a prior, give "
            "-o POSTERIOR.yaml (the prior is never written)"
        )
    ws = Workspace.open(args.map, args.out, autosave=True, arg="argument -o")
    for note in ws.notes:
        print(f"note: {note}", file=sys.stderr)
    for problem in ws.problems:
        print(f"warning: {problem}", file=sys.stderr)
    # A prior with -o: nothing is written until the first edit (which writes the whole bundle).
    backend = EditorBackend(ws)
    paths = ws.paths
    assert paths is not None

    def announce(url: str) -> None:
        print(f"serving {paths.posterior} ({len(ws.borders)} border(s)); open {url}", flush=True)

    with contextlib.suppress(KeyboardInterrupt):
        serve_forever(backend, args.host, args.port, tuple(args.allow_host), announce)
    return 0


# ------------------------------------------------------------------ simulate/demo --web


def add_web_args(p: argparse.ArgumentParser) -> None:
    """The ``--web`` options of simulate and demo."""
    g = p.add_argument_group("live web page (--web)")
    g.add_argument("--web", action="store_true",
                   help="serve the live teaching page while the simulation runs at --speed (default real time)")
    g.add_argument("--speed", type=float, default=1.0,
                   help="with --web: simulated seconds per wall second (0: as fast as possible)")
    g.add_argument("--port", type=int, default=DEFAULT_PORT, help=f"with --web: TCP port (default {DEFAULT_PORT})")
    g.add_argument("--host", default=DEFAULT_HOST, help=f"with --web: address to listen on (default {DEFAULT_HOST})")
    g.add_argument("--allow-host", action="append", default=[], metavar="NAME",
                   help="with --web: a further host name the page may be opened by")


def start_live(scenario: Any, out: Path, speed: float, host: str = DEFAULT_HOST, port: int = 0,
               allow_hosts: tuple[str, ...] = (), token: str | None = None) -> tuple[Any, Any, Any]:
    """A simulated robot teaching through a service, and the page bound to it (both started).
    Returns (sim robot, backend, served)."""
    from ..app.simrobot import SimRobot
    from ..io.atomic import ensure_dir
    from ..web.backend import ServiceBackend
    from ..web.security import Access
    from ..web.server import serve_in_thread

    if not speed >= 0:
        raise ConfigError(f"argument --speed: expected a number >= 0, got {speed}")
    _check_port(port)
    Access.for_bind(host, 1, allow_hosts)  # a bad --host/--allow-host fails before anything is made
    ensure_dir(out)
    lock = threading.Lock()
    robot = SimRobot(scenario, output=Path(out) / "posterior.yaml", speed=speed, lock=lock)
    backend = ServiceBackend(robot.service, lock, name=scenario.name)
    robot.on_frame = backend.feed.frame
    served = serve_in_thread(backend, host, port, allow_hosts, token)
    robot.start()
    return robot, backend, served


def run_web(scenario: Any, args: argparse.Namespace) -> int:
    """simulate/demo --web: serve the live page, run the teaching, keep serving until Ctrl+C."""
    robot, _backend, served = start_live(scenario, args.out, args.speed, args.host, args.port,
                                        tuple(args.allow_host))
    print(f"teaching {scenario.name} at {args.speed:g}x real time; open {served.url}", flush=True)
    try:
        while robot.running:
            time.sleep(0.2)
        if robot.error is not None:
            raise robot.error
        end = robot.end
        if end is not None:
            what = end.outcome or "stopped"
            print(f"{scenario.name}: {what} ({end.reason}) at t = {end.sim_time_s:.1f} s; "
                  f"borders -> {Path(args.out) / 'posterior.yaml'}; serving until Ctrl+C", flush=True)
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    finally:
        robot.stop()
        served.stop()
    end = robot.end
    return 0 if end is not None and end.outcome == "done" else 1
