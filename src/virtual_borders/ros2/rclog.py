"""Logging through an rclpy logger at a severity chosen at run time.

rclpy keeps one severity, and one set of filters (throttling), per call site: the file, line and
bytecode offset that called the logger. A call site that logged at one severity raises
``ValueError: Logger severity cannot be changed between calls`` at another. So a helper that
takes the level as an argument needs a call site of its own for each severity and each filter.
"""

from __future__ import annotations

from typing import Any

from ..app.service import LogLevel


def log_at(logger: Any, level: LogLevel, message: str, throttle_s: float | None = None) -> None:
    """``message`` at ``level`` on ``logger`` (an rclpy logger), throttled to once per
    ``throttle_s`` seconds when given (one throttle per severity)."""
    if throttle_s is not None:
        if level == "debug":
            logger.debug(message, throttle_duration_sec=throttle_s)
        elif level == "info":
            logger.info(message, throttle_duration_sec=throttle_s)
        elif level == "warn":
            logger.warning(message, throttle_duration_sec=throttle_s)
        else:
            logger.error(message, throttle_duration_sec=throttle_s)
    elif level == "debug":
        logger.debug(message)
    elif level == "info":
        logger.info(message)
    elif level == "warn":
        logger.warning(message)
    else:
        logger.error(message)
