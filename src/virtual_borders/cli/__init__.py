"""The ``vborders`` command. Each subcommand lives in its own module with ``register(subparsers)``;
heavy imports (cv2, matplotlib, rospy) happen inside the handlers, so ``--help`` stays fast."""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from typing import NoReturn

from ..errors import VirtualBordersError

# Modules that add subcommands; each defines register(sub) and sets a ``func(args) -> int`` default.
_COMMAND_MODULES = ("maps", "markers", "sim", "evaluate", "ros", "web")


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage dump), like every other error of the command."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"error: {self.prog}: {message} (see --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="vborders",
        description="Teach a mobile robot virtual borders and merge them into its occupancy grid map.",
        epilog="Run `vborders COMMAND --help` for the options of each command.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in _COMMAND_MODULES:
        try:
            module = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
            continue
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except VirtualBordersError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
