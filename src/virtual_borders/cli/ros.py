"""ROS 1 subcommands: ``ros teach`` (the teaching node) and ``ros sim`` (the simulator as a robot).

rospy is imported only inside the handlers, so the CLI works where ROS is not installed.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

_ROS_ARGS_HELP = (
    "ROS remappings and private parameters, e.g. camera/image_raw:=/camera/rgb/image_raw "
    "cmd_vel:=/mobile_base/commands/velocity _prior_map_yaml:=/maps/lab.yaml"
)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    ros = sub.add_parser(
        "ros",
        help="ROS 1: the teaching node and the simulator bridge",
        description="ROS 1 nodes (Debian's python3-rospy; run with a venv made with --system-site-packages).",
    )
    rsub = ros.add_subparsers(dest="ros_command", metavar="NODE")
    rsub.required = True

    t = rsub.add_parser(
        "teach",
        help="run the teaching node `virtual_borders` (camera + tf in, cmd_vel + maps out)",
        description=(
            "Run the rospy node virtual_borders: it follows the marker cube shown to the robot's "
            "camera, records the border, merges it into the prior map and publishes the posterior "
            "(/virtual_borders/map), a Nav2-style keepout mask, RViz markers and the teaching state. "
            "Services ~cancel, ~undo, ~save (std_srvs/Trigger); a border id on the topic ~remove "
            "(std_msgs/String) removes that border."
        ),
    )
    t.add_argument("ros_args", nargs=argparse.REMAINDER, metavar="ROS_ARG", help=_ROS_ARGS_HELP)
    t.set_defaults(func=cmd_teach)

    s = rsub.add_parser(
        "sim",
        help="run the simulator as the robot on ROS topics (camera, odom, tf, /map, /clock)",
        description=(
            "Run a scenario's simulated robot, camera and teacher as the ROS node virtual_borders_sim: "
            "it publishes camera images + camera_info, odom, tf map -> odom -> base_link, the prior "
            "on /map and the ground-truth posterior, and drives the robot by cmd_vel. Time is "
            "simulated and published on /clock (set use_sim_time true for every node)."
        ),
    )
    s.add_argument("scenario", type=Path, metavar="SCENARIO.yaml", help="the simulator scenario")
    _add_sim_options(s)
    s.add_argument("ros_args", nargs=argparse.REMAINDER, metavar="ROS_ARG", help=_ROS_ARGS_HELP)
    s.set_defaults(func=cmd_sim)

    k = rsub.add_parser(
        "package-path",
        help="print the folder to add to ROS_PACKAGE_PATH for roslaunch",
        description=(
            "Print the folder that holds the ROS package virtual_borders (package.xml, the node "
            "scripts and the launch files): export ROS_PACKAGE_PATH=\"$(vborders ros package-path):$ROS_PACKAGE_PATH\""
        ),
    )
    k.set_defaults(func=cmd_package_path)


def _add_sim_options(s: argparse.ArgumentParser, exclusive: bool = True) -> None:
    pace: Any = s.add_mutually_exclusive_group() if exclusive else s
    pace.add_argument(
        "--lockstep",
        action="store_true",
        help="after each camera frame wait until the teaching node has handled it "
        "(virtual_borders/frame_done, in this node's namespace), so the run is as fast as the node "
        "and never drops frames",
    )
    pace.add_argument(
        "--speed",
        type=float,
        metavar="FACTOR",
        help="real-time factor when not in lock-step (default 1: simulated time runs as the wall clock)",
    )
    s.add_argument("--encoding", choices=["mono8", "bgr8"], help="camera image encoding (default mono8)")
    s.add_argument(
        "--lockstep-timeout",
        type=float,
        metavar="S",
        help="in lock-step, wall seconds to wait for a frame to be handled before going on (default 2)",
    )
    s.add_argument("--seed", type=int, help="override the scenario's random seed")
    s.add_argument(
        "--camera-dropout",
        metavar="START:DURATION",
        help="publish no camera frame from START for DURATION seconds of trial time (a stalled camera)",
    )
    s.add_argument(
        "--localization-jump",
        metavar="START:DISTANCE[:DURATION]",
        help="fault injection: from START (trial time, s) the published map -> odom jumps by DISTANCE "
        "metres along map x, for DURATION seconds or for good (a localizer gone wrong)",
    )


def split_ros_args(items: list[str]) -> tuple[list[str], list[str]]:
    """(ROS arguments NAME:=VALUE, the others) in their order."""
    ros = [a for a in items if ":=" in a]
    rest = [a for a in items if ":=" not in a]
    return ros, rest


def cmd_teach(args: argparse.Namespace) -> int:
    from ..errors import ConfigError
    from ..ros.node import run_teach_node

    ros, rest = split_ros_args(list(args.ros_args))
    if rest:
        raise ConfigError(f"ros teach: expected ROS arguments NAME:=VALUE, got {rest[0]!r}")
    from ..web.server import serve_service  # ~web_port's page: a front end never imports another

    return run_teach_node(ros, web=serve_service)


def cmd_sim(args: argparse.Namespace) -> int:
    from ..ros.bridge import run_sim_bridge

    ros, rest = split_ros_args(list(args.ros_args))
    return run_sim_bridge(sim_options(args, rest, "ros sim"), ros)


def sim_options(args: argparse.Namespace, rest: list[str], prog: str) -> Any:
    """The bridge's SimBridgeOptions from ``args`` and the options in ``rest`` (those after the
    scenario, which argparse's REMAINDER took with the ROS arguments)."""
    from ..errors import ConfigError
    from ..ros.bridge import SimBridgeOptions

    late = argparse.ArgumentParser(
        prog=f"vborders {prog}", argument_default=argparse.SUPPRESS, add_help=False, exit_on_error=False
    )
    _add_sim_options(late, exclusive=False)
    try:
        extra, unknown = late.parse_known_args(rest)
    except argparse.ArgumentError as exc:
        raise ConfigError(f"{prog}: {exc}") from None
    if unknown:
        raise ConfigError(f"{prog}: unrecognized argument {unknown[0]!r} (ROS arguments are NAME:=VALUE)")
    for key, value in vars(extra).items():
        setattr(args, key, value)
    if args.lockstep and args.speed is not None:
        raise ConfigError(f"{prog}: --lockstep and --speed exclude each other")
    args.speed = 1.0 if args.speed is None else args.speed
    args.encoding = args.encoding or "mono8"
    args.lockstep_timeout = 2.0 if args.lockstep_timeout is None else args.lockstep_timeout
    if not args.speed > 0:
        raise ConfigError(f"argument --speed: expected a factor > 0, got {args.speed}")
    if not args.lockstep_timeout > 0:
        raise ConfigError(f"argument --lockstep-timeout: expected seconds > 0, got {args.lockstep_timeout}")
    dropout = None
    text = getattr(args, "camera_dropout", None)
    if text:
        try:
            start, duration = (float(v) for v in str(text).split(":"))
        except ValueError:
            raise ConfigError(f"argument --camera-dropout: expected START:DURATION, got {text!r}") from None
        if not (start >= 0 and duration > 0):
            raise ConfigError(f"argument --camera-dropout: expected START >= 0 and DURATION > 0, got {text!r}")
        dropout = (start, duration)
    jump = None
    text = getattr(args, "localization_jump", None)
    if text:
        jump = parse_localization_jump(str(text))
    return SimBridgeOptions(
        scenario=args.scenario,
        lockstep=bool(args.lockstep),
        speed=float(args.speed),
        encoding=args.encoding,
        lockstep_timeout_s=float(args.lockstep_timeout),
        seed=args.seed,
        camera_dropout=dropout,
        localization_jump=jump,
    )


def parse_localization_jump(text: str) -> tuple[float, float, float | None]:
    """``START:DISTANCE[:DURATION]`` of --localization-jump; ConfigError naming the argument."""
    import math

    from ..errors import ConfigError

    where = "argument --localization-jump: expected START:DISTANCE[:DURATION]"
    parts = text.split(":")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        raise ConfigError(f"{where}, got {text!r}") from None
    if len(values) not in (2, 3) or not all(math.isfinite(v) for v in values):
        raise ConfigError(f"{where} (finite numbers), got {text!r}")
    if values[0] < 0 or (len(values) == 3 and values[2] <= 0):
        raise ConfigError(f"{where} with START >= 0 and DURATION > 0, got {text!r}")
    return values[0], values[1], values[2] if len(values) == 3 else None


def cmd_package_path(args: argparse.Namespace) -> int:
    from .. import ros

    print(Path(ros.__file__).resolve().parent)
    return 0
