"""Nav2 speed filter export: speed zones as a speed filter mask map plus the filter's parameters.

Nav2's SpeedFilter reads a mask OccupancyGrid served by a map_server and announced by
``costmap_filter_info_server``. A mask cell value v turns into a speed limit as

    v == 0 (or -1)  ->  no limit
    v in 1..100     ->  limit = base + multiplier * v

in percent of the robot's maximum speed for filter ``type: 1`` (the result must lie in
(0, 100]) or in m/s for ``type: 2``. This module writes:

* percent zones: type 1, base 0.0, multiplier 1.0, so v is the limit in percent (30 % -> 30);
* m/s zones: type 2, base 0.0, multiplier = the smallest of 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0
  m/s that lets v = limit / multiplier reach the fastest zone within 100 (so 0.3 m/s with a
  0.01 step is v = 30).

A limit between two steps is rounded down (the robot is never allowed faster than asked); a
limit that would round to 0 (which means "no limit") is refused. One mask holds one type, so
percent and m/s zones cannot be mixed. Where zones overlap, the lowest limit wins. Cells outside
every zone are 0: no limit.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..core.grid import OccupancyGrid
from ..core.kinds.zone import SpeedLimit, SpeedUnit
from ..errors import BorderError
from .mapfile import MapMode, PathLike, save_map
from .nav2 import DEFAULT_FRAME_ID, check_frame_id, check_topic, filter_servers_yaml, write_params_text

DEFAULT_SPEED_MASK_TOPIC = "/speed_filter_mask"
DEFAULT_SPEED_INFO_TOPIC = "/speed_costmap_filter_info"
DEFAULT_SPEED_LIMIT_TOPIC = "/speed_limit"

PERCENT_TYPE = 1
ABSOLUTE_TYPE = 2
# m/s per mask step, finest first: the finest that still reaches the fastest zone is used.
ABSOLUTE_STEPS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0)
MAX_MASK_VALUE = 100



@dataclass(frozen=True)
class SpeedEncoding:
    """How the mask's values map to limits: limit = base + multiplier * v for v in 1..100."""

    filter_type: int
    base: float
    multiplier: float

    @property
    def unit(self) -> SpeedUnit:
        return SpeedUnit.PERCENT if self.filter_type == PERCENT_TYPE else SpeedUnit.MPS

    def limit_of(self, value: int) -> float | None:
        """The limit Nav2 applies on a mask cell of ``value`` (None: no limit)."""
        if value <= 0:
            return None
        return self.base + self.multiplier * value

    def value_of(self, limit: SpeedLimit) -> int:
        """The mask value for ``limit``, rounded down to a step; refused if that is 0."""
        if limit.unit is not self.unit:
            raise BorderError(f"speed zones: cannot mix {self.unit.value} and {limit.unit.value} limits in one mask")
        # The small tolerance keeps 0.3 / 0.01 (29.999...) at 30.
        v = math.floor((limit.value - self.base) / self.multiplier + 1e-9)
        if v < 1:
            raise BorderError(
                f"speed limit {limit}: below the mask's smallest step of {self.multiplier:g}{self.unit.value}"
            )
        return min(v, MAX_MASK_VALUE)


SpeedZone = tuple[NDArray[np.bool_], SpeedLimit]


def speed_encoding(limits: Sequence[SpeedLimit]) -> SpeedEncoding:
    """The encoding for a set of limits (one unit only)."""
    if not limits:
        raise BorderError("speed zones: expected at least one zone")
    units = {lim.unit for lim in limits}
    if len(units) > 1:
        raise BorderError("speed zones: cannot mix % and m/s limits in one mask (Nav2's mask has one type)")
    if units == {SpeedUnit.PERCENT}:
        return SpeedEncoding(PERCENT_TYPE, 0.0, 1.0)
    fastest = max(lim.value for lim in limits)
    for step in ABSOLUTE_STEPS:
        if fastest <= step * MAX_MASK_VALUE * (1 + 1e-12):
            return SpeedEncoding(ABSOLUTE_TYPE, 0.0, step)
    raise BorderError(
        f"speed limit {fastest:g}m/s: above the largest the mask can hold ({ABSOLUTE_STEPS[-1] * MAX_MASK_VALUE:g}m/s)"
    )


def speed_mask(like: OccupancyGrid, zones: Sequence[SpeedZone]) -> tuple[OccupancyGrid, SpeedEncoding]:
    """The mask grid (``like``'s geometry; values 0..100) and its encoding. Each zone is a boolean
    cell mask of ``like``'s shape (e.g. ``rasterize(polygon, like)``) and its limit."""
    encoding = speed_encoding([limit for _, limit in zones])
    # 255 = no zone yet; np.minimum then keeps the lowest limit where zones overlap, since a
    # lower value means a lower limit (multiplier > 0).
    acc = np.full(like.shape, 255, dtype=np.uint8)
    for k, (cells, limit) in enumerate(zones):
        m = np.asarray(cells)
        if m.shape != like.shape or m.dtype != np.bool_:
            raise BorderError(
                f"speed zone {k + 1}: expected a boolean cell mask of shape {like.shape}, got {m.dtype} {m.shape}"
            )
        np.minimum(acc, np.uint8(encoding.value_of(limit)), out=acc, where=m)
    acc[acc == 255] = 0
    return like.with_data(acc.astype(np.int8)), encoding


def export_speed_mask(
    like: OccupancyGrid, zones: Sequence[SpeedZone], yaml_path: PathLike
) -> tuple[Path, SpeedEncoding]:
    """Write the speed mask (see ``speed_mask``) as a scale-mode map, the mode of Nav2's speed
    filter tutorial; every value 0..100 reloads exactly. Returns the YAML path and the encoding
    to give ``speed_filter_params``. Nothing is written if a zone is refused."""
    mask, encoding = speed_mask(like, zones)
    return save_map(mask, yaml_path, mode=MapMode.SCALE), encoding


def speed_filter_params(
    mask_yaml_path: PathLike,
    encoding: SpeedEncoding,
    mask_topic: str = DEFAULT_SPEED_MASK_TOPIC,
    info_topic: str = DEFAULT_SPEED_INFO_TOPIC,
    frame_id: str = DEFAULT_FRAME_ID,
    speed_limit_topic: str = DEFAULT_SPEED_LIMIT_TOPIC,
) -> str:
    """A Nav2 params YAML snippet for the speed filter's two servers (the ``ros__parameters``
    layout of io/nav2.py's keepout params), headed by a comment on enabling the SpeedFilter."""
    check_topic("mask_topic", mask_topic)
    check_topic("info_topic", info_topic)
    check_topic("speed_limit_topic", speed_limit_topic)
    check_frame_id(frame_id)
    mask_yaml = os.path.abspath(Path(mask_yaml_path).expanduser())
    q = json.dumps  # JSON strings are valid YAML double-quoted scalars, escapes included
    unit = "percent of the maximum speed" if encoding.filter_type == PERCENT_TYPE else "m/s"
    header = f"""\
# Nav2 speed filter for virtual-border speed zones (written by virtual-borders).
# Mask value v: 0 = no limit; 1..100 = limit {encoding.base:g} + {encoding.multiplier:g} * v ({unit}).
# Run both servers as lifecycle nodes and add them to a lifecycle manager's node_names:
#   speed_filter_mask_server:         package nav2_map_server, executable map_server
#   speed_costmap_filter_info_server: package nav2_map_server, executable costmap_filter_info_server
# Then enable the filter in a costmap (the controller server reads {speed_limit_topic}):
#   global_costmap:
#     global_costmap:
#       ros__parameters:
#         filters: ["speed_filter"]
#         speed_filter:
#           plugin: "nav2_costmap_2d::SpeedFilter"
#           enabled: True
#           filter_info_topic: {q(info_topic)}
#           speed_limit_topic: {q(speed_limit_topic)}
#   controller_server:
#     ros__parameters:
#       speed_limit_topic: {q(speed_limit_topic)}
"""
    body = filter_servers_yaml("speed_costmap_filter_info_server", "speed_filter_mask_server", encoding.filter_type,
                               encoding.base, encoding.multiplier, info_topic, mask_topic, frame_id, mask_yaml)
    return header + body


def write_speed_filter_params(
    path: PathLike,
    mask_yaml_path: PathLike,
    encoding: SpeedEncoding,
    mask_topic: str = DEFAULT_SPEED_MASK_TOPIC,
    info_topic: str = DEFAULT_SPEED_INFO_TOPIC,
    frame_id: str = DEFAULT_FRAME_ID,
    speed_limit_topic: str = DEFAULT_SPEED_LIMIT_TOPIC,
) -> Path:
    """Write ``speed_filter_params(...)`` to ``path`` atomically; returns ``path``."""
    text = speed_filter_params(mask_yaml_path, encoding, mask_topic, info_topic, frame_id, speed_limit_topic)
    return write_params_text(path, text)
