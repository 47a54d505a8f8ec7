"""Nav2 keepout filter export: the borders as a keepout mask map plus the filter's parameters.

Nav2's KeepoutFilter reads a mask OccupancyGrid served by a second map_server
(``filter_mask_server``) and announced by ``costmap_filter_info_server`` (type 0 = keepout,
base 0.0, multiplier 1.0). A mask cell of 100 becomes lethal cost 254; 0 adds nothing (the filter
only raises costs), and -1 would mean "no information". Exporting the borders as a mask leaves
the prior map untouched and lets the keep-off zones change without rebuilding the static layer.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..core.fusion import virtual_mask
from ..core.grid import FREE, OCCUPIED, OccupancyGrid
from ..core.kinds import TaughtBorder
from ..errors import ConfigError
from .atomic import atomic_write_text
from .mapfile import MapMode, PathLike, save_map

DEFAULT_MASK_TOPIC = "/keepout_filter_mask"
DEFAULT_INFO_TOPIC = "/costmap_filter_info"
DEFAULT_FRAME_ID = "map"

# ROS 2 topic names: tokens of [A-Za-z0-9_] not starting with a digit, '/'-separated, optionally
# absolute ('/') or private ('~/'); no '//' and no trailing '/'.
_TOPIC = re.compile(r"(?:/|~/)?[A-Za-z_][A-Za-z0-9_]*(?:/[A-Za-z_][A-Za-z0-9_]*)*")
# tf2 (ROS 2) rejects frame ids with a leading '/'; whitespace would break every consumer.
_FRAME = re.compile(r"[^/\s]\S*")


def keepout_mask(like: OccupancyGrid, borders: Sequence[TaughtBorder]) -> OccupancyGrid:
    """The keepout mask grid of the borders: 100 on every kept-off cell, 0 elsewhere (the prior's
    unknown cells included: the filter only raises costs, so 0 adds nothing)."""
    kept_off = virtual_mask(like, borders)
    return like.with_data(np.where(kept_off, np.int8(OCCUPIED), np.int8(FREE)))


def export_keepout_mask(
    like: OccupancyGrid, borders: Sequence[TaughtBorder], yaml_path: PathLike
) -> Path:
    """Write a keepout mask with ``like``'s geometry: 100 on every cell the borders keep off,
    0 elsewhere (unknown cells of ``like`` included). Returns the mask YAML path.

    The mask is saved in trinary mode: pixels 0 (keep off) and 254 (free) with thresholds
    0.65 / 0.196, which every nav2_map_server version loads to exactly 100 and 0.
    """
    return save_map(keepout_mask(like, borders), yaml_path, mode=MapMode.TRINARY)


# nav2_msgs/CostmapFilterInfo's type of a keepout mask (base 0, multiplier 1: a mask value is the
# occupancy it raises the cost to).
KEEPOUT_FILTER_TYPE = 0


def keepout_filter_params(
    mask_yaml_path: PathLike,
    mask_topic: str = DEFAULT_MASK_TOPIC,
    info_topic: str = DEFAULT_INFO_TOPIC,
    frame_id: str = DEFAULT_FRAME_ID,
) -> str:
    """A Nav2 params YAML snippet for the two filter servers (the ``ros__parameters`` layout of
    nav2_costmap_filters_demo's keepout_params.yaml), headed by a comment that shows how to enable
    the KeepoutFilter plugin in the costmaps. ``yaml_filename`` is written as an absolute path,
    since map_server resolves a relative one against its own working directory."""
    check_topic("mask_topic", mask_topic)
    check_topic("info_topic", info_topic)
    check_frame_id(frame_id)
    mask_yaml = os.path.abspath(Path(mask_yaml_path).expanduser())
    q = json.dumps  # JSON strings are valid YAML double-quoted scalars, escapes included
    header = f"""\
# Nav2 keepout filter for virtual borders (written by virtual-borders).
# Run both servers as lifecycle nodes and add them to a lifecycle manager's node_names:
#   filter_mask_server:         package nav2_map_server, executable map_server
#   costmap_filter_info_server: package nav2_map_server, executable costmap_filter_info_server
# Then enable the filter in each costmap that must respect the borders (global and/or local):
#   global_costmap:
#     global_costmap:
#       ros__parameters:
#         filters: ["keepout_filter"]
#         keepout_filter:
#           plugin: "nav2_costmap_2d::KeepoutFilter"
#           enabled: True
#           filter_info_topic: {q(info_topic)}
#   local_costmap:
#     local_costmap:
#       ros__parameters:
#         filters: ["keepout_filter"]
#         keepout_filter:
#           plugin: "nav2_costmap_2d::KeepoutFilter"
#           enabled: True
#           filter_info_topic: {q(info_topic)}
# A robot already inside a zone cannot plan out of it; KeepoutFilter's override_lethal_cost
# (with lethal_override_cost) lets it leave. Add use_sim_time: true to both servers in simulation.
"""
    body = filter_servers_yaml("costmap_filter_info_server", "filter_mask_server", KEEPOUT_FILTER_TYPE, 0.0, 1.0,
                               info_topic, mask_topic, frame_id, mask_yaml)
    return header + body


def filter_servers_yaml(
    info_server: str,
    mask_server: str,
    filter_type: int,
    base: float,
    multiplier: float,
    info_topic: str,
    mask_topic: str,
    frame_id: str,
    mask_yaml: str,
) -> str:
    """The ``ros__parameters`` of a costmap filter's two servers (costmap_filter_info_server and
    the map_server of its mask), named ``info_server`` and ``mask_server``: one layout for the
    keepout and the speed filter. Topics and the frame are checked by the caller."""
    q = json.dumps  # JSON strings are valid YAML double-quoted scalars, escapes included
    return f"""\
{info_server}:
  ros__parameters:
    type: {filter_type}
    filter_info_topic: {q(info_topic)}
    mask_topic: {q(mask_topic)}
    base: {float(base)!r}
    multiplier: {float(multiplier)!r}
{mask_server}:
  ros__parameters:
    frame_id: {q(frame_id)}
    topic_name: {q(mask_topic)}
    yaml_filename: {q(mask_yaml)}
"""


def write_params_text(path: PathLike, text: str) -> Path:
    """Write a filter params file atomically; returns its path (a bad path: ConfigError)."""
    target = Path(path).expanduser()
    try:
        atomic_write_text(target, text)
    except OSError as exc:
        raise ConfigError(f"{target}: expected a writable params file path, got {exc}") from None
    return target


def write_keepout_filter_params(
    path: PathLike,
    mask_yaml_path: PathLike,
    mask_topic: str = DEFAULT_MASK_TOPIC,
    info_topic: str = DEFAULT_INFO_TOPIC,
    frame_id: str = DEFAULT_FRAME_ID,
) -> Path:
    """Write ``keepout_filter_params(...)`` to ``path`` atomically; returns ``path``."""
    return write_params_text(path, keepout_filter_params(mask_yaml_path, mask_topic, info_topic, frame_id))


def check_frame_id(frame_id: object) -> None:
    """Refuse a frame id that tf2 (ROS 2) or a YAML consumer would not take."""
    if not isinstance(frame_id, str) or not _FRAME.fullmatch(frame_id):
        raise ConfigError(f"frame_id: expected a tf2 frame id (no leading '/', no spaces), got {frame_id!r}")


def check_topic(name: str, topic: object) -> None:
    """Refuse a string that is not a ROS 2 topic name (``name`` says which parameter)."""
    if not isinstance(topic, str) or not _TOPIC.fullmatch(topic):
        raise ConfigError(f"{name}: expected a ROS 2 topic name such as '/a/b', got {topic!r}")
