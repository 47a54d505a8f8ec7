"""Moved to ``app/rosmsg.py`` (the ROS 2 node uses it too, and front ends do not import each
other); re-exported here for the ROS 1 node and its users."""

from ..app.rosmsg import *  # noqa: F403
from ..app.rosmsg import __all__  # noqa: F401
