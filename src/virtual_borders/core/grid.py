"""Occupancy grids with nav_msgs/OccupancyGrid semantics.

Cells are int8: 0 free … 100 occupied, -1 unknown. ``data[iy, ix]``: row 0 holds the lowest y,
as in the ROS message (and upside down compared with a map image). ``origin`` is the pose of the
lower-left corner of cell (0, 0) in the map frame, yaw included.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .geometry import FloatArray, Pose2D, as_points

UNKNOWN = -1
FREE = 0
OCCUPIED = 100
# A cell at or above this value counts as an obstacle (nav2_map_server's default occupied_thresh
# 0.65 on the 0..100 scale): the one home of the threshold for collision, metrics and map saving.
OCCUPIED_THRESHOLD = 65


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """An immutable occupancy grid. ``data`` is made read-only so a prior cannot change by accident."""

    data: NDArray[np.int8]
    resolution: float
    origin: Pose2D = field(default_factory=Pose2D)

    def __post_init__(self) -> None:
        d = np.asarray(self.data)
        if d.ndim != 2:
            raise ValueError(f"grid data: expected a 2-D array, got shape {d.shape}")
        if d.dtype != np.int8:
            if d.size and (d.min() < -128 or d.max() > 127):
                raise ValueError(f"grid data: expected values in -1..100, got {d.min()}..{d.max()}")
            d = d.astype(np.int8)
        # A read-only view, not a copy: fusion hands over fresh arrays and copying 16 MB grids twice
        # would double its cost. Whoever still holds the writable original must not mutate it.
        d = d.view()
        d.flags.writeable = False
        object.__setattr__(self, "data", d)
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f"grid resolution: expected a finite number > 0, got {self.resolution}")
        if not all(math.isfinite(v) for v in self.origin.as_tuple()):
            raise ValueError(f"grid origin: expected finite numbers, got {self.origin}")

    @classmethod
    def filled(
        cls, width: int, height: int, resolution: float, value: int = FREE, origin: Pose2D | None = None
    ) -> OccupancyGrid:
        return cls(np.full((height, width), value, dtype=np.int8), resolution, origin or Pose2D())

    @property
    def width(self) -> int:
        return int(self.data.shape[1])

    @property
    def height(self) -> int:
        return int(self.data.shape[0])

    @property
    def shape(self) -> tuple[int, int]:
        return (self.height, self.width)

    def with_data(self, data: NDArray[np.int8]) -> OccupancyGrid:
        """A grid with the same geometry and new cells (shape must match)."""
        if data.shape != self.data.shape:
            raise ValueError(f"grid data: expected shape {self.data.shape}, got {data.shape}")
        return OccupancyGrid(data, self.resolution, self.origin)

    def same_geometry(self, other: OccupancyGrid) -> bool:
        return (
            self.shape == other.shape
            and self.resolution == other.resolution
            and self.origin == other.origin
        )

    def grid_from_world(self, points: ArrayLike) -> FloatArray:
        """Continuous cell coordinates (N, 2) (u along columns, v along rows, in cells) of map points.

        Cell (ix, iy) covers [ix, ix+1) x [iy, iy+1); its centre is (ix + 0.5, iy + 0.5).
        """
        p = as_points(points)
        o = self.origin
        c, s = math.cos(o.theta), math.sin(o.theta)
        dx = p[:, 0] - o.x
        dy = p[:, 1] - o.y
        out = np.empty_like(p)
        out[:, 0] = (c * dx + s * dy) / self.resolution
        out[:, 1] = (-s * dx + c * dy) / self.resolution
        return out

    def world_from_grid(self, uv: ArrayLike) -> FloatArray:
        """Map-frame points (N, 2) of continuous cell coordinates (the inverse of ``grid_from_world``)."""
        q = as_points(uv) * self.resolution
        return self.origin.transform_points(q)

    def cell_from_world(self, points: ArrayLike) -> NDArray[np.int64]:
        """Integer cell indices (N, 2) as (ix, iy) of the cells containing map points; index ``data[iy, ix]``.

        Points outside the map give indices outside [0, width) x [0, height); see ``in_bounds``.
        """
        return np.floor(self.grid_from_world(points)).astype(np.int64)

    def world_from_cell(self, cells: ArrayLike) -> FloatArray:
        """Map-frame centres (N, 2) of cells given as (ix, iy)."""
        c = np.asarray(cells, dtype=np.float64).reshape(-1, 2) + 0.5
        return self.world_from_grid(c)

    def in_bounds(self, cells: ArrayLike) -> NDArray[np.bool_]:
        c = np.asarray(cells).reshape(-1, 2)
        return (c[:, 0] >= 0) & (c[:, 0] < self.width) & (c[:, 1] >= 0) & (c[:, 1] < self.height)

    def values_at(self, points: ArrayLike, outside: int = UNKNOWN) -> NDArray[np.int8]:
        """Cell values (N,) at map points; ``outside`` for points off the map."""
        cells = self.cell_from_world(points)
        ok = self.in_bounds(cells)
        out = np.full(len(cells), outside, dtype=np.int8)
        out[ok] = self.data[cells[ok, 1], cells[ok, 0]]
        return out

    def counts(self) -> dict[str, int]:
        """Free (0), occupied (>= 65, nav2's default lethal threshold), other-known and unknown cell counts."""
        d = self.data
        unknown = int(np.count_nonzero(d < 0))
        free = int(np.count_nonzero(d == 0))
        occupied = int(np.count_nonzero(d >= 65))
        return {
            "free": free,
            "occupied": occupied,
            "intermediate": int(d.size) - unknown - free - occupied,
            "unknown": unknown,
        }

    def extent(self) -> FloatArray:
        """The four map-frame corners (4, 2) of the grid, counter-clockwise from the origin."""
        w, h = self.width, self.height
        return self.world_from_grid([[0, 0], [w, 0], [w, h], [0, h]])

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, OccupancyGrid):
            return NotImplemented
        return self.same_geometry(other) and bool(np.array_equal(self.data, other.data))

    __hash__ = None  # type: ignore[assignment]
