"""The ``vborders`` command. Each subcommand lives in its own module with ``register(subparsers)``;
heavy imports (cv2, matplotlib, rospy) happen inside the handlers, so ``--help`` stays fast.

Ctrl-C at any moment, even while the modules are still being imported, ends with the one line
``error: interrupted`` and exit code 130 (128 + SIGINT), never a traceback: ``main`` catches it
around everything, and the console script's entry point is ``main`` itself."""

from __future__ import annotations

import sys

TYPE_CHECKING = False  # typing itself is imported inside main, where Ctrl-C is caught
if TYPE_CHECKING:  # argparse and typing helpers are imported inside main, where Ctrl-C is caught
    import argparse
    from collections.abc import Sequence

_INTERRUPTED = 130

# Modules that add subcommands; each defines register(sub) and sets a ``func(args) -> int`` default.
_COMMAND_MODULES = ("maps", "markers", "sim", "evaluate", "ros", "ros2", "web")

# The environment variable the map reader takes its pixel limit from (io.mapfile.MAX_PIXELS_ENV;
# spelled here too so that building the parser imports nothing heavy).
_MAX_PIXELS_ENV = "VBORDERS_MAX_PIXELS"


def build_parser() -> argparse.ArgumentParser:
    import argparse
    import importlib
    from typing import NoReturn

    class _Parser(argparse.ArgumentParser):
        """argparse with a one-line error (no usage dump), like every other error of the command."""

        def error(self, message: str) -> NoReturn:
            self.exit(2, f"error: {self.prog}: {message} (see --help)\n")

    parser = _Parser(
        prog="vborders",
        description="Teach a mobile robot virtual borders and merge them into its occupancy grid map.",
        epilog="Run `vborders COMMAND --help` for the options of each command.",
    )
    parser.add_argument(
        "--max-pixels",
        type=_positive_int,
        default=None,
        metavar="N",
        help=f"largest map image read, in pixels (default 100000000; or set {_MAX_PIXELS_ENV})",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in _COMMAND_MODULES:
        try:
            module = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
            continue
        module.register(sub)
    _add_to_subcommands(sub)
    return parser


def _add_to_subcommands(action: object) -> None:
    """Accept ``--max-pixels`` after the subcommand too (``vborders apply --max-pixels N …``).
    SUPPRESS keeps a subcommand from overwriting a value given before it."""
    import argparse

    for p in getattr(action, "choices", {}).values():
        if not any("--max-pixels" in a.option_strings for a in p._actions):
            p.add_argument("--max-pixels", type=_positive_int, default=argparse.SUPPRESS, help=argparse.SUPPRESS)
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                _add_to_subcommands(a)


def _positive_int(text: str) -> int:
    import argparse

    try:
        value = int(text.replace("_", ""))
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


_interrupt_seen = False


def _on_sigint(signum: int, frame: object) -> None:
    # Python's own handler, plus a note: C code that imports a module (numpy's
    # PyCapsule_Import of datetime) can turn the KeyboardInterrupt into an ImportError.
    global _interrupt_seen
    _interrupt_seen = True
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    try:
        return _main(argv)
    except KeyboardInterrupt:
        return _interrupted()
    except Exception:
        if _interrupt_seen:  # whatever the interrupt turned into on its way up
            return _interrupted()
        raise


def _main(argv: Sequence[str] | None) -> int:
    import signal

    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _on_sigint)
    import os

    # OpenCV writes its own "[ERROR:0@…]" lines to stderr before our one-line error; it reads
    # this when it first logs. An explicit setting by the user wins.
    os.environ.setdefault("OPENCV_LOG_LEVEL", "OFF")
    from ..errors import VirtualBordersError

    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "max_pixels", None) is not None:
        # An environment variable so worker processes (evaluate's parallel runner) inherit it.
        os.environ[_MAX_PIXELS_ENV] = str(args.max_pixels)
    try:
        return int(args.func(args) or 0)
    except VirtualBordersError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


def _interrupted() -> int:
    try:
        print("error: interrupted", file=sys.stderr)
        sys.stderr.flush()
    except BaseException:  # a second Ctrl-C while printing, or a closed stderr: exit anyway
        pass
    return _INTERRUPTED


def entry_point() -> None:
    """The console script: ``main`` with a last guard for a Ctrl-C that lands between its return
    and the interpreter's exit."""
    try:
        code = main()
    except KeyboardInterrupt:
        code = _interrupted()
    sys.exit(code)


if __name__ == "__main__":
    entry_point()
