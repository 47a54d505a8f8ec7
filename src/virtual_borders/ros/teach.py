"""Moved to ``app/params.py`` (the ROS 2 node declares the same parameters, and front ends do not
import each other); re-exported here for the ROS 1 node and its users."""

from ..app.params import *  # noqa: F403
from ..app.params import __all__  # noqa: F401
