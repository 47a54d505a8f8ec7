"""What the page is bound to: a workspace (the editor) or a running teaching service (live).

Both backends give the server the same operations (borders with their drawings, the map image,
edits, downloads by role) and publish every change as a JSON-friendly message through
``publish``. Every method takes the backend's lock: the service's front end and the page share
one lock, so the simulator thread or the ROS callbacks never run while the page edits.

Drawn borders of every kind (polygon, wall, split, zone) are validated like the CLI's ``apply``:
the kind's own checks in the core (points, area, width, the split's leak and map-edge errors, the
speed limit's syntax), a simple polygon, coordinates within the core's bounds and "it must cover
a cell of the map"; a zone whose unit differs from the other zones' is refused with the speed
mask's own error. The message is the project's one-line error, naming the JSON key, and nothing
is written.
"""

from __future__ import annotations

import contextlib
import io
import math
import threading
import time
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.border import Border, KeepOffSide, check_coordinates, check_seed_clear, check_simple, polygon_miss
from ..core.fusion import border_cells
from ..core.grid import OCCUPIED, OccupancyGrid
from ..core.kinds import TaughtBorder, kind_names, spec_of
from ..core.kinds.common import DEFAULT_EXTEND_M
from ..core.kinds.split import Split, make_split
from ..core.kinds.wall import DEFAULT_WALL_WIDTH_M, Wall, make_wall
from ..core.kinds.zone import SpeedLimit, Zone
from ..errors import BorderError, ConfigError, VirtualBordersError
from ..io.registry import borders_summary
from ..io.speedmask import speed_encoding
from ..io.workspace import BundlePaths, Workspace

# Drawn borders carry this source in the registry (taught ones say "teaching", CLI ones "cli").
DRAWN_SOURCE = "drawn"
# The overview image's longest side (px): small enough to arrive and decode at once on a 4000 x
# 4000 map, large enough to work on before the full image replaces it.
OVERVIEW_MAX_PX = 1024
MAX_LABEL_CHARS = 200
MAX_VERTICES = 10_000
# The files a download role gives (never a path from the request); "speed" only while an enabled
# speed zone exists (the page offers it then).
DOWNLOAD_ROLES = ("posterior", "keepout", "speed")
# A preview's region image is downscaled to this longest side (px): it only has to be seen.
PREVIEW_MAX_PX = 2048

Publish = Callable[[dict[str, Any]], None]


class EditRefusedError(VirtualBordersError):
    """The teaching service refused an edit (e.g. a teaching is under way); one line."""


# ------------------------------------------------------------------------------ payloads


def _points(a: Any) -> list[list[float]]:
    return [[round(float(x), 4), round(float(y), 4)] for x, y in np.asarray(a, dtype=np.float64).reshape(-1, 2)]


def border_payload(borders: tuple[TaughtBorder, ...]) -> list[dict[str, Any]]:
    """The listing rows (``borders_summary``) with each border's drawing from its kind spec."""
    rows = borders_summary(borders)
    for row, b in zip(rows, borders):
        d = spec_of(b).drawing(b)
        row["drawing"] = {
            "outlines": [{"points": _points(p), "closed": bool(closed)} for p, closed in d.outlines],
            "fills": [_points(r) for r in d.fills],
            "keep_off": d.keep_off,
            "seed": None if d.seed is None else _points(d.seed)[0],
            "width": float(d.width),
        }
        row["created"] = float(b.created)
    return rows


def map_meta(grid: OccupancyGrid, name: str) -> dict[str, Any]:
    """What the page needs to place the image in the map frame: cells, resolution, origin."""
    o = grid.origin
    return {
        "name": name,
        "width": grid.width,
        "height": grid.height,
        "resolution": float(grid.resolution),
        "origin": [float(o.x), float(o.y), float(o.theta)],
        "overview_scale": overview_scale(grid),
    }


def overview_scale(grid: OccupancyGrid) -> float:
    """Overview pixels per cell (1 when the map is small enough to send whole)."""
    return min(1.0, OVERVIEW_MAX_PX / max(grid.width, grid.height))


def map_image(grid: OccupancyGrid, level: str) -> bytes:
    """The grid as a grey PNG for the page, top row = highest cell row (row 0 is the lowest y, so
    the image is flipped like map_server's): free white, occupied black, in between grey, unknown
    map_server's 205. ``level`` "overview" is downscaled to ``OVERVIEW_MAX_PX``, "full" is one
    pixel per cell."""
    import cv2

    grey: Any = _GREY_LUT[grid.data.view(np.uint8)][::-1]
    if level == "overview":
        scale = overview_scale(grid)
        if scale < 1.0:
            size = (max(1, round(grid.width * scale)), max(1, round(grid.height * scale)))
            grey = cv2.resize(grey, size, interpolation=cv2.INTER_AREA)
    elif level != "full":
        raise ConfigError(f"map image level: expected overview or full, got {level!r}")
    ok, buf = cv2.imencode(".png", np.ascontiguousarray(grey), [cv2.IMWRITE_PNG_COMPRESSION, 1])
    if not ok:
        raise ConfigError("map image: PNG encoding failed")
    return bytes(buf)


def _grey_lut() -> NDArray[np.uint8]:
    """Grey level by cell value, indexed by the value's byte (so -1 is index 255)."""
    values = np.arange(256, dtype=np.int16)
    values[values > 127] -= 256
    grey = 254 - (np.clip(values, 0, 100) * 254) // 100
    grey[values < 0] = 205
    return grey.astype(np.uint8)


_GREY_LUT = _grey_lut()


# ------------------------------------------------------------------------------ drawn borders


def _number_pair(value: Any, what: str) -> tuple[float, float]:
    if not (isinstance(value, (list, tuple)) and len(value) == 2):
        raise BorderError(f"{what}: expected [x, y] in metres, got {value!r}")
    try:
        x, y = float(value[0]), float(value[1])
    except (TypeError, ValueError):
        raise BorderError(f"{what}: expected numbers, got {value!r}") from None
    if isinstance(value[0], bool) or isinstance(value[1], bool) or not (math.isfinite(x) and math.isfinite(y)):
        raise BorderError(f"{what}: expected finite numbers, got {value!r}")
    return x, y


def _points_of(body: dict[str, Any], key: str, minimum: int) -> NDArray[np.float64]:
    value = body.get(key)
    if not isinstance(value, list) or len(value) > MAX_VERTICES:
        raise BorderError(f"{key}: expected a list of at most {MAX_VERTICES} [x, y] points")
    points = np.array([_number_pair(p, f"{key} point {i + 1}") for i, p in enumerate(value)], dtype=np.float64)
    if len(points) < minimum:
        raise BorderError(f"{key}: expected at least {minimum} points, got {len(points)}")
    check_coordinates(points.reshape(-1, 2), key)
    return points


def _distance(body: dict[str, Any], key: str, default: float | None) -> float | None:
    """A distance in metres from ``body[key]`` (absent or null: ``default``), finite and > 0 for a
    width, >= 0 for an extension."""
    value = body.get(key)
    if value is None:
        return default
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise BorderError(f"{key}: expected a number of metres, got {value!r}")
    return float(value)


def _common(body: dict[str, Any], created: float, value: bool = True) -> dict[str, Any]:
    label = body.get("label", "")
    if not isinstance(label, str) or len(label) > MAX_LABEL_CHARS:
        raise BorderError(f"label: expected a string of at most {MAX_LABEL_CHARS} characters")
    common: dict[str, Any] = {"source": DRAWN_SOURCE, "created": float(created), "label": label}
    if value:
        v = body.get("value", OCCUPIED)
        if isinstance(v, bool) or not isinstance(v, int):
            raise BorderError(f"value: expected an integer in 1..100, got {v!r}")
        common["value"] = v
    elif body.get("value") is not None:
        raise BorderError("value: not allowed for a speed zone (a speed zone keeps nothing off)")
    return common


def parse_speed_limit(value: Any) -> SpeedLimit:
    """'30%' or '0.3m/s' (the core's syntax and error), for the key ``speed_limit``."""
    try:
        return SpeedLimit.parse(value)
    except BorderError as exc:
        raise BorderError(f"speed_limit: {str(exc).removeprefix('speed limit: ')}") from None


def check_width(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
        raise BorderError(f"width: expected a width > 0 m, got {value!r}")
    return float(value)


def _extend_of(body: dict[str, Any], grid: OccupancyGrid, default: float | None) -> float | None:
    extend = _distance(body, "extend", default)
    if extend is None:
        return None
    if extend < 0:
        raise BorderError(f"extend: expected a distance >= 0 m, got {extend:g}")
    # A ray stops at the map's edge, so a longer search finds nothing more; the cap keeps a huge
    # number from costing a huge ray.
    diagonal = math.hypot(grid.width, grid.height) * grid.resolution
    return min(extend, diagonal)


def drawn_border(body: Any, grid: OccupancyGrid, created: float,
                 others: tuple[TaughtBorder, ...] = ()) -> TaughtBorder:
    """A border from the page's JSON, of ``kind`` (default "polygon"):

    * polygon: ``polygon`` [[x, y], ...] (map frame, m) and either ``side`` ("inside"/"outside":
      keep off that side) or ``seed`` [x, y] (the keep-off point); optional ``value``;
    * wall: ``line`` [[x, y], ...], ``width`` (m, default the CLI's), optional ``extend`` (m: extend
      the ends to the first occupied cell within that distance; null or absent: as drawn);
    * split: ``line``, ``seed`` (a point on the side to keep off), ``extend`` (default the CLI's);
    * zone: ``polygon`` and ``speed_limit`` ("30%" or "0.3m/s").

    Optional ``label`` for all. ``others``: the borders already there (a zone must not mix units
    with theirs). Raises BorderError with the one-line message the CLI gives, naming the key."""
    if not isinstance(body, dict):
        raise BorderError("border: expected a JSON object")
    kind = body.get("kind", "polygon")
    if kind not in kind_names():
        raise BorderError(f"kind: expected one of {', '.join(kind_names())}, got {kind!r}")
    border: TaughtBorder
    if kind in ("wall", "split"):
        line = _points_of(body, "line", 2)
        common = _common(body, created)
        if kind == "wall":
            width = check_width(body.get("width", DEFAULT_WALL_WIDTH_M))
            extend = _extend_of(body, grid, None)
        else:
            if body.get("width") is not None:
                raise BorderError("width: only for a wall; a split keeps off a region")
            seed = np.array(_number_pair(body.get("seed"), "seed"))
            check_coordinates(seed.reshape(1, 2), "seed")
            extend = _extend_of(body, grid, DEFAULT_EXTEND_M)
        try:
            if kind == "wall":
                border = make_wall(grid, line, width, extend, **common)
            else:
                border = make_split(grid, line, seed, DEFAULT_EXTEND_M if extend is None else extend, **common)
        except BorderError as exc:
            raise BorderError(f"line: {exc}; nothing written") from None
        check_covers_cells(grid, border)
        return border
    polygon = _points_of(body, "polygon", 3)
    if kind == "zone":
        limit = parse_speed_limit(body.get("speed_limit"))
        common = _common(body, created, value=False)
        try:
            # The kind's own checks first (they say "no area" for points on a line), then the
            # CLI's polygon rule: a zone that crosses itself has no clear inside either.
            border = Zone(polygon, limit, **common)
            check_simple(border.polygon, "zone polygon")
        except BorderError as exc:
            raise BorderError(f"polygon: {exc}") from None
        check_covers_cells(grid, border)
        check_speed_limits([*others, border])
        return border
    common = _common(body, created)
    try:
        if body.get("seed") is not None:
            seed = np.array(_number_pair(body["seed"], "seed"))
            border = Border(polygon, seed, **common)
        else:
            side = body.get("side")
            sides = [s.value for s in KeepOffSide]
            if side not in sides:
                raise BorderError(f"side: expected one of {', '.join(sides)} (or a seed point), got {side!r}")
            border = Border.with_side(polygon, KeepOffSide(side), **common)
        # The CLI's rule, after the border's own checks: a border that crosses itself has no clear inside.
        check_simple(border.polygon, "border polygon")
    except BorderError as exc:
        raise BorderError(f"polygon: {exc}") from None
    if body.get("seed") is not None:
        try:
            check_seed_clear(border, grid.resolution)
        except BorderError as exc:
            raise BorderError(f"seed: {exc}") from None
    check_covers_cells(grid, border)
    return border


def check_covers_cells(grid: OccupancyGrid, border: TaughtBorder) -> None:
    """Refuse a border that would change nothing, with the CLI's wording (``polygon_miss``)."""
    if border_cells(grid, border) > 0:
        return
    if isinstance(border, (Wall, Split)):
        key, miss = "line", polygon_miss(grid, border.polyline, "line")
    else:
        key, miss = "polygon", polygon_miss(grid, border.polygon) if isinstance(border, (Border, Zone)) else ""
    where = "" if miss.endswith("the map") else " of the map"
    raise BorderError(f"{key}: {miss or 'covers no cell'}{where}; nothing written")


def check_speed_limits(borders: tuple[TaughtBorder, ...] | list[TaughtBorder]) -> None:
    """Refuse enabled zones the speed mask cannot hold together (mixed % and m/s, a limit below
    the mask's step), with the mask's own error, before anything is changed: a live teaching's
    workspace saves later, and must not hold a border it cannot save."""
    limits = [b.limit for b in borders if isinstance(b, Zone) and b.enabled]
    if not limits:
        return
    try:
        encoding = speed_encoding(limits)
        for limit in limits:
            encoding.value_of(limit)
    except BorderError as exc:
        raise BorderError(f"speed_limit: {exc}; nothing written") from None


def region_image(grid: OccupancyGrid, region: NDArray[np.bool_]) -> dict[str, Any] | None:
    """The kept-off cells as a red, half-transparent PNG over their bounding box (a data URL),
    placed in image pixels (x, y of the top-left, w, h; the image's top row is the grid's last).
    Downscaled to ``PREVIEW_MAX_PX``: it is for the eye. None when the region is empty."""
    import base64

    import cv2

    rows = np.flatnonzero(region.any(axis=1))
    if not len(rows):
        return None
    cols = np.flatnonzero(region.any(axis=0))
    r0, r1, c0, c1 = int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1
    alpha: Any = region[r0:r1, c0:c1][::-1].astype(np.uint8) * 255
    scale = min(1.0, PREVIEW_MAX_PX / max(alpha.shape))
    if scale < 1.0:
        size = (max(1, round(alpha.shape[1] * scale)), max(1, round(alpha.shape[0] * scale)))
        alpha = cv2.resize(alpha, size, interpolation=cv2.INTER_AREA)
    bgra = np.zeros((*alpha.shape, 4), dtype=np.uint8)
    bgra[..., 0], bgra[..., 1], bgra[..., 2] = 0x3D, 0x26, 0xD7  # the page's keep-off red
    bgra[..., 3] = alpha
    ok, buf = cv2.imencode(".png", bgra, [cv2.IMWRITE_PNG_COMPRESSION, 1])
    if not ok:
        raise ConfigError("region image: PNG encoding failed")
    return {
        "href": "data:image/png;base64," + base64.b64encode(bytes(buf)).decode("ascii"),
        "x": c0, "y": grid.height - r1, "w": c1 - c0, "h": r1 - r0,
    }


def kept_off_cells(grid: OccupancyGrid, border: TaughtBorder) -> NDArray[np.bool_]:
    """The cells the border keeps off on ``grid`` (a zone: the cells it slows), through its kind."""
    out = np.zeros(grid.shape, dtype=np.int8)
    spec_of(border).raise_into(out, grid, border, np.int8(1))
    return out.view(np.bool_)


# ------------------------------------------------------------------------------ backends


def _file_stamp(path: Path) -> tuple[int, int, int] | None:
    """(inode, size, mtime): a save replaces the registry by rename, so the inode changes."""
    try:
        st = path.stat()
    except OSError:
        return None
    return st.st_ino, st.st_size, st.st_mtime_ns


class Backend:
    """The operations the server calls (each under ``lock``); subclasses bind them."""

    live = False

    def __init__(self, lock: threading.Lock | threading.RLock | None = None) -> None:
        self.lock = lock if lock is not None else threading.Lock()
        self.publish: Publish = lambda _msg: None
        self.version = 0  # bumped on every change of the border list the page hears about
        # Called (under the lock) after each change, e.g. the ROS node republishing its maps.
        self.on_change: list[Callable[[], None]] = []
        self._images: dict[tuple[int, str], bytes] = {}
        self._images_grid: OccupancyGrid | None = None
        self._image_lock = threading.Lock()
        self._seen_stamp: tuple[int, int, int] | None = None

    # -- to bind
    def _workspace(self) -> Workspace | None:
        raise NotImplementedError

    def name(self) -> str:
        raise NotImplementedError

    def add(self, border: TaughtBorder) -> str:
        raise NotImplementedError

    def remove(self, border_id: str) -> str:
        raise NotImplementedError

    def update(self, border_id: str, **changes: Any) -> str:
        """Change a border's fields (a wall's width, a zone's limit) through the one edit home."""
        raise NotImplementedError

    def undo(self) -> str:
        raise NotImplementedError

    def set_enabled(self, border_id: str, enabled: bool) -> str:
        raise NotImplementedError

    def relabel(self, border_id: str, label: str) -> str:
        raise NotImplementedError

    def refresh(self) -> bool:
        """Pick up another writer's save; True (and a published message) when there was one."""
        raise NotImplementedError

    def live_snapshot(self) -> dict[str, Any] | None:
        return None

    # -- common
    def grid(self) -> OccupancyGrid | None:
        ws = self._workspace()
        return ws.prior if ws is not None else None

    def borders_message(self) -> dict[str, Any]:
        ws = self._workspace()
        borders = ws.borders if ws is not None else ()
        return {"type": "borders", "version": self.version, "revision": ws.revision if ws else 0,
                "borders": border_payload(borders)}

    def _changed(self) -> dict[str, Any]:
        self.version += 1
        msg = self.borders_message()
        self.publish(msg)
        for callback in self.on_change:
            callback()
        return msg

    def snapshot(self) -> dict[str, Any]:
        """Everything the page shows (sent on connect and from /api/state)."""
        with self.lock:
            grid = self.grid()
            return {
                "type": "hello",
                "live": self.live,
                "map": None if grid is None else {**map_meta(grid, self.name()), "key": id(grid)},
                "roles": list(DOWNLOAD_ROLES),
                # The CLI's defaults (one home: the core), so the page's fields start from them.
                "defaults": {"wall_width_m": DEFAULT_WALL_WIDTH_M, "extend_m": DEFAULT_EXTEND_M},
                "borders": self.borders_message(),
                "teaching": self.live_snapshot(),
            }

    def _grid_or_refuse(self) -> OccupancyGrid:
        grid = self.grid()
        if grid is None:
            raise EditRefusedError("no map yet: waiting for the prior map")
        return grid

    def _borders(self) -> tuple[TaughtBorder, ...]:
        ws = self._workspace()
        return ws.borders if ws is not None else ()

    def draw(self, body: Any) -> dict[str, Any]:
        with self.lock:
            border = drawn_border(body, self._grid_or_refuse(), time.time(), self._borders())
            message = self.add(border)
            if isinstance(border, (Wall, Split)):
                # Where the ends went (extended to a wall, or found none): worth saying at once.
                message += f" ({spec_of(border).summary(border)['detail']})"
            return {"message": message, **self._changed()}

    def preview(self, body: Any) -> dict[str, Any]:
        """What ``draw`` would add, without adding it: the border's drawing (a line with its ends
        extended), the cells it keeps off (count, m²) and, for a split, the region as an image.
        The same validation and errors as ``draw``; nothing is written."""
        with self.lock:
            grid = self._grid_or_refuse()
            border = drawn_border(body, grid, time.time(), self._borders())
        # Outside the lock: the border is built, and the prior never changes while served.
        cells = kept_off_cells(grid, border)
        n = int(np.count_nonzero(cells))
        row = border_payload((border.replace(id="preview"),))[0]
        return {
            "type": "preview",
            "kind": border.kind,
            "drawing": row["drawing"],
            "detail": row["detail"],
            "cells": n,
            "area_m2": round(n * grid.resolution**2, 3),
            "region": region_image(grid, cells) if isinstance(border, Split) else None,
        }

    def region(self, border_id: str) -> dict[str, Any]:
        """A split's kept-off region as an image (see ``region_image``), for the map view: the
        split's drawing has no fill, since its region depends on the map."""
        with self.lock:
            grid = self._grid_or_refuse()
            border = next((b for b in self._borders() if b.id == border_id), None)
        if not isinstance(border, Split):
            raise BorderError(f"border {border_id!r}: expected the id of a split")
        return {"id": border_id, "region": region_image(grid, border.region(grid))}

    def edit(self, what: str, border_id: str = "", arg: Any = None) -> dict[str, Any]:
        """``what``: remove, undo, enabled (``arg`` bool), label (``arg`` str), width (a wall's,
        ``arg`` metres) or speed_limit (a zone's, ``arg`` "30%" or "0.3m/s")."""
        with self.lock:
            if what == "remove":
                message = self.remove(border_id)
            elif what == "undo":
                message = self.undo()
            elif what == "enabled":
                if not isinstance(arg, bool):
                    raise BorderError(f"enabled: expected true or false, got {arg!r}")
                self._check_zones_after(border_id, enabled=arg)
                message = self.set_enabled(border_id, arg)
            elif what == "label":
                if not isinstance(arg, str) or len(arg) > MAX_LABEL_CHARS:
                    raise BorderError(f"label: expected a string of at most {MAX_LABEL_CHARS} characters")
                message = self.relabel(border_id, arg)
            elif what == "width":
                self._of_kind(border_id, Wall, "width", "a wall")
                message = self.update(border_id, width=check_width(arg))
            elif what == "speed_limit":
                self._of_kind(border_id, Zone, "speed_limit", "a speed zone")
                limit = parse_speed_limit(arg)
                self._check_zones_after(border_id, limit=limit)
                message = self.update(border_id, limit=limit)
            else:
                raise ConfigError(f"edit: unknown action {what!r}")
            return {"message": message, **self._changed()}

    def _of_kind(self, border_id: str, cls: type, key: str, what: str) -> TaughtBorder:
        border = next((b for b in self._borders() if b.id == border_id), None)
        if border is None:
            raise BorderError(f"border {border_id!r}: no such border")
        if not isinstance(border, cls):
            raise BorderError(f"{key}: only {what} has one; border {border_id} is a {border.kind}")
        return border

    def _check_zones_after(self, border_id: str, **changes: Any) -> None:
        """``check_speed_limits`` on the borders as they would be after the change."""
        borders = self._borders()
        target = next((b for b in borders if b.id == border_id), None)
        if not isinstance(target, Zone):
            return
        check_speed_limits([target.replace(**changes) if b is target else b for b in borders])

    def poll(self) -> bool:
        """``refresh`` when the registry file changed since the last look (a stat is cheap; the
        poll runs every 0.3 s, and re-reading a large registry each time is not)."""
        ws = self._workspace()
        stamp = _file_stamp(ws.paths.registry) if ws is not None and ws.paths is not None else None
        if stamp is not None and stamp == self._seen_stamp:
            return False
        with self.lock:
            changed = self.refresh()
        self._seen_stamp = stamp
        return changed

    def image(self, level: str) -> bytes:
        """The map PNG at ``level`` (cached per prior grid: it never changes while served)."""
        with self.lock:
            grid = self.grid()
        if grid is None:
            raise EditRefusedError("no map yet: waiting for the prior map")
        # One encoder at a time: a request waits for the warm-up's image instead of encoding it twice.
        with self._image_lock:
            if self._images_grid is not grid:
                self._images, self._images_grid = {}, grid
            key = (id(grid), level)
            if key not in self._images:
                self._images[key] = map_image(grid, level)
            return self._images[key]

    def warm(self) -> None:
        """Encode the map images ahead of the first page (a 4000 x 4000 map takes a while)."""
        with contextlib.suppress(VirtualBordersError):
            self.image("overview")
            self.image("full")

    def download(self, role: str) -> tuple[str, bytes]:
        """A zip of the files of ``role`` (posterior: YAML + image; keepout: mask YAML + image +
        filter parameters; speed: the speed mask + its parameters, while an enabled zone exists),
        encoded from the current registry, named like the bundle's files."""
        if role not in DOWNLOAD_ROLES:
            raise ConfigError(f"download: expected one of {', '.join(DOWNLOAD_ROLES)}, got {role!r}")
        with self.lock:
            ws = self._workspace()
            if ws is None:
                raise EditRefusedError("no map yet: waiting for the prior map")
            # An in-memory workspace (a node without an output) still names its files as a bundle.
            paths = ws.paths or BundlePaths.for_posterior(Path("posterior.yaml"))
            files = ws.encode_output(role, paths)
            stem = {"posterior": paths.posterior, "keepout": paths.keepout, "speed": paths.speed}[role].stem
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            for path, data in files:
                z.writestr(Path(path).name, data)
        return f"{stem}.zip", buf.getvalue()


class EditorBackend(Backend):
    """A taught map opened with ``Workspace.open(..., autosave=True)``: every edit is one saved
    transaction; another writer's save is picked up by ``refresh``."""

    def __init__(self, workspace: Workspace, lock: threading.Lock | None = None) -> None:
        super().__init__(lock)
        if workspace.paths is None or not workspace.autosave:
            raise ConfigError("web editor: expected a workspace that saves every edit (autosave, with paths)")
        self.workspace = workspace

    def _workspace(self) -> Workspace:
        return self.workspace

    def name(self) -> str:
        paths = self.workspace.paths
        return paths.posterior.name if paths is not None else ""

    def add(self, border: TaughtBorder) -> str:
        return f"added border {self.workspace.add(border).id}; saved"

    def update(self, border_id: str, **changes: Any) -> str:
        return f"changed border {self.workspace.update(border_id, **changes).id}; saved"

    def remove(self, border_id: str) -> str:
        return f"removed border {self.workspace.remove(border_id).id}; saved"

    def undo(self) -> str:
        return f"removed border {self.workspace.undo().id}; saved"

    def set_enabled(self, border_id: str, enabled: bool) -> str:
        word = "enabled" if enabled else "disabled"
        return f"{word} border {self.workspace.set_enabled(border_id, enabled).id}; saved"

    def relabel(self, border_id: str, label: str) -> str:
        return f"labelled border {self.workspace.relabel(border_id, label).id}; saved"

    def refresh(self) -> bool:
        if not self.workspace.refresh():
            return False
        self._changed()
        return True


def _checked(result: Any) -> str:
    if not result.success:
        raise EditRefusedError(result.message)
    return str(result.message)


class ServiceBackend(Backend):
    """A running ``TeachingService``: edits go through the service (which refuses them while a
    teaching is under way and saves them when it auto-saves); its notifications and the live feed
    are published to the page."""

    live = True

    def __init__(self, service: Any, lock: threading.Lock | threading.RLock, name: str = "") -> None:
        super().__init__(lock)
        from .live import LiveFeed

        self.service = service
        self._name = name
        self.feed = LiveFeed(service, self._publish_live)
        self._in_edit = False
        service.subscribe(self._on_note)

    def _publish_live(self, msg: dict[str, Any]) -> None:
        self.publish(msg)

    def _on_note(self, note: Any) -> None:
        # Called under the service's lock, synchronously: only record and queue.
        if note.kind == "borders" and not self._in_edit:
            self._changed()
        self.feed.on_note(note)

    def _workspace(self) -> Workspace | None:
        ws: Workspace | None = self.service.workspace
        return ws

    def name(self) -> str:
        ws = self._workspace()
        if ws is not None and ws.paths is not None:
            return ws.paths.posterior.name
        return self._name or "live teaching"

    def _quiet(self, call: Callable[[], Any]) -> str:
        # The edit's own "borders" notification is answered by the edit's response instead.
        self._in_edit = True
        try:
            return _checked(call())
        finally:
            self._in_edit = False

    def add(self, border: TaughtBorder) -> str:
        return self._quiet(lambda: self.service.add_border(border))

    def update(self, border_id: str, **changes: Any) -> str:
        return self._quiet(lambda: self.service.update(border_id, **changes))

    def remove(self, border_id: str) -> str:
        return self._quiet(lambda: self.service.remove(border_id))

    def undo(self) -> str:
        return self._quiet(self.service.undo)

    def set_enabled(self, border_id: str, enabled: bool) -> str:
        return self._quiet(lambda: self.service.set_enabled(border_id, enabled))

    def relabel(self, border_id: str, label: str) -> str:
        # The service has no relabel of its own: a label changes no cell, so it needs neither the
        # idle check nor a new session prior; it is saved like every other edit.
        ws = self._workspace()
        if ws is None:
            raise EditRefusedError("no map yet: waiting for the prior map")
        ws.relabel(border_id, label)
        msg = f"labelled border {border_id}"
        if self.service.config.auto_save and self.service.config.output is not None:
            self.service.save()
            msg += "; saved"
        return msg

    def refresh(self) -> bool:
        return bool(self.service.refresh())  # its "borders" notification publishes the change

    def teaching(self, what: str) -> dict[str, Any]:
        """The live buttons: cancel, undo, save."""
        with self.lock:
            if what == "cancel":
                message = _checked(self.service.cancel())
            elif what == "undo":
                message = self.undo()
                return {"message": message, **self._changed()}
            elif what == "save":
                files = self.service.save()
                message = f"saved {len(files)} files"
            else:
                raise ConfigError(f"teaching: unknown action {what!r}")
            return {"message": message, **self.borders_message()}

    def live_snapshot(self) -> dict[str, Any] | None:
        return self.feed.snapshot()
