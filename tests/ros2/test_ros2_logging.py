"""Logging at a severity chosen at run time through a real rclpy logger (``ros2.rclog.log_at``).

rclpy keeps one severity per call site and raises ``ValueError`` when that call site logs at
another. The ROS 2 simulator's bridge logged every level through one line: after a restart
("restart requested", info) a time limit ("trial … failed", error) would have raised there
instead of stopping the simulator."""

from __future__ import annotations

from typing import Any

import pytest

from virtual_borders.app.service import LogLevel
from virtual_borders.ros2.rclog import log_at


def _node(ctx: Any, name: str) -> Any:
    from rclpy.node import Node

    return Node(name, context=ctx)


def test_one_call_site_at_two_severities_is_refused_by_rclpy(rclpy_context: Any) -> None:
    """The rule log_at works around (a helper with one logging line, as the bridge had)."""
    node = _node(rclpy_context, "vb_log_naive")
    logger = node.get_logger()

    def naive(level: str, message: str) -> None:
        getattr(logger, {"info": "info", "error": "error"}[level])(message)

    try:
        naive("info", "restart requested")
        with pytest.raises(ValueError, match="severity cannot be changed"):
            naive("error", "trial 0 failed")
    finally:
        node.destroy_node()


def test_log_at_logs_every_severity_throttled_or_not_from_one_helper(rclpy_context: Any) -> None:
    node = _node(rclpy_context, "vb_log_at")
    logger = node.get_logger()
    try:
        levels: tuple[LogLevel, ...] = ("info", "warn", "error", "debug", "info", "error")
        for level in levels:
            log_at(logger, level, f"{level} message")
            log_at(logger, level, f"{level} throttled", throttle_s=5.0)
    finally:
        node.destroy_node()
