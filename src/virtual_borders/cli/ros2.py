"""ROS 2 subcommands: ``ros2 teach`` (the teaching node) and ``ros2 sim`` (the simulator as a robot).

rclpy is imported only inside the handlers. With the PyPI wheels the command first re-executes
itself with the environment they need (``ros2.env``), so ``vborders ros2 …`` works from the venv
without sourcing anything.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .ros import _add_sim_options, sim_options

_ROS_ARGS_HELP = (
    "ROS 2 arguments, e.g. --ros-args -p prior_map_yaml:=/maps/lab.yaml -p use_sim_time:=true "
    "-r cmd_vel:=/cmd_vel_teach"
)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    ros2 = sub.add_parser(
        "ros2",
        help="ROS 2: the teaching node and the simulator bridge",
        description="ROS 2 nodes (rclpy: the ros-kilted-* wheels in a venv of their own, or a sourced ROS 2).",
    )
    rsub = ros2.add_subparsers(dest="ros2_command", metavar="NODE")
    rsub.required = True

    t = rsub.add_parser(
        "teach",
        help="run the teaching node virtual_borders (camera + amcl_pose + odom in; cmd_vel, maps, mask out)",
        description=(
            "Run the rclpy node virtual_borders: it follows the marker cube shown to the robot's camera, "
            "records the border, merges it into the prior map and publishes the posterior "
            "(~/map), the Nav2 keepout mask (~/keepout_mask), RViz markers and the teaching state, all "
            "transient local. Services ~/cancel, ~/undo, ~/save (std_srvs/Trigger); ~/remove (std_msgs/String)."
        ),
    )
    _add_ros_args(t)
    t.set_defaults(func=cmd_teach)

    s = rsub.add_parser(
        "sim",
        help="run the simulator as the robot on ROS 2 topics (camera, odom, amcl_pose, map, /clock)",
        description=(
            "Run a scenario's simulated robot, camera and teacher as the ROS 2 node virtual_borders_sim: "
            "camera images + camera_info, odom, amcl_pose, the prior on map and the ground truth, driven "
            "by cmd_vel. Time is simulated and published on /clock (start the teaching node with "
            "-p use_sim_time:=true)."
        ),
    )
    s.add_argument("scenario", type=Path, metavar="SCENARIO.yaml", help="the simulator scenario")
    _add_sim_options(s)
    _add_ros_args(s)
    s.set_defaults(func=cmd_sim)


def _add_ros_args(p: argparse.ArgumentParser) -> None:
    # Everything after --ros-args goes to rclpy as it is (ROS 2's own command-line syntax).
    p.add_argument("--ros-args", dest="ros_args", nargs=argparse.REMAINDER, default=None, metavar="ARG",
                   help=_ROS_ARGS_HELP)


def ros2_args(args: argparse.Namespace) -> list[str]:
    """The arguments for rclpy.init: ``--ros-args`` and what followed it (empty without)."""
    return [] if args.ros_args is None else ["--ros-args", *args.ros_args]


def _reexec() -> None:
    from ..ros2.env import ensure_environment

    ensure_environment(sys.argv[1:])


def cmd_teach(args: argparse.Namespace) -> int:
    _reexec()
    from ..ros2.node import run_teach_node

    return run_teach_node(ros2_args(args))


def cmd_sim(args: argparse.Namespace) -> int:
    options = sim_options(args, [], "ros2 sim")
    _reexec()
    from ..ros2.sim import run_sim_bridge

    return run_sim_bridge(options, ros2_args(args))
