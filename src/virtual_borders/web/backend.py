"""What the page is bound to: a workspace (the editor) or a running teaching service (live).

Both backends give the server the same operations (borders with their drawings, the map image,
edits, downloads by role) and publish every change as a JSON-friendly message through
``publish``. Every method takes the backend's lock: the service's front end and the page share
one lock, so the simulator thread or the ROS callbacks never run while the page edits.

Drawn borders are validated exactly like the CLI's: the border model's own checks (at least three
distinct points, a non-zero area, a value in 1..100) and "it must cover a cell of the map"; the
message is the project's one-line error.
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

from ..core.border import Border, KeepOffSide, polygon_miss
from ..core.fusion import border_cells
from ..core.grid import OCCUPIED, OccupancyGrid
from ..core.kinds import TaughtBorder, spec_of
from ..errors import BorderError, ConfigError, VirtualBordersError
from ..io.registry import borders_summary
from ..io.workspace import BundlePaths, Workspace

# Drawn borders carry this source in the registry (taught ones say "teaching", CLI ones "cli").
DRAWN_SOURCE = "drawn"
# The overview image's longest side (px): small enough to arrive and decode at once on a 4000 x
# 4000 map, large enough to work on before the full image replaces it.
OVERVIEW_MAX_PX = 1024
MAX_LABEL_CHARS = 200
MAX_VERTICES = 10_000
# The files a download role gives (never a path from the request).
DOWNLOAD_ROLES = ("posterior", "keepout")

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


def drawn_border(body: Any, grid: OccupancyGrid, created: float) -> Border:
    """A border from the page's JSON: ``polygon`` [[x, y], ...] (map frame, m), and either
    ``side`` ("inside"/"outside": keep off that side) or ``seed`` [x, y] (the keep-off point);
    optional ``label`` and ``value``. Raises BorderError with the one-line message the CLI gives."""
    if not isinstance(body, dict):
        raise BorderError("border: expected a JSON object")
    poly = body.get("polygon")
    if not isinstance(poly, list) or len(poly) > MAX_VERTICES:
        raise BorderError(f"polygon: expected a list of at most {MAX_VERTICES} [x, y] points")
    points = np.array([_number_pair(p, f"polygon point {i + 1}") for i, p in enumerate(poly)], dtype=np.float64)
    if len(points) < 3:
        raise BorderError(f"polygon: expected at least 3 points, got {len(points)}")
    label = body.get("label", "")
    if not isinstance(label, str) or len(label) > MAX_LABEL_CHARS:
        raise BorderError(f"label: expected a string of at most {MAX_LABEL_CHARS} characters")
    value = body.get("value", OCCUPIED)
    if isinstance(value, bool) or not isinstance(value, int):
        raise BorderError(f"value: expected an integer in 1..100, got {value!r}")
    common: dict[str, Any] = {"value": value, "source": DRAWN_SOURCE, "created": float(created), "label": label}
    try:
        if body.get("seed") is not None:
            seed = np.array(_number_pair(body["seed"], "seed"))
            border = Border(points, seed, **common)
        else:
            side = body.get("side")
            sides = [s.value for s in KeepOffSide]
            if side not in sides:
                raise BorderError(f"side: expected one of {', '.join(sides)} (or a seed point), got {side!r}")
            border = Border.with_side(points, KeepOffSide(side), **common)
    except BorderError as exc:
        raise BorderError(f"polygon: {exc}") from None
    check_covers_cells(grid, border)
    return border


def check_covers_cells(grid: OccupancyGrid, border: Border) -> None:
    """Refuse a border that would change nothing, with the CLI's wording (``polygon_miss``)."""
    if border_cells(grid, border) > 0:
        return
    raise BorderError(f"polygon: {polygon_miss(grid, border.polygon)} of the map; nothing written")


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

    def add(self, border: Border) -> str:
        raise NotImplementedError

    def remove(self, border_id: str) -> str:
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
                "borders": self.borders_message(),
                "teaching": self.live_snapshot(),
            }

    def draw(self, body: Any) -> dict[str, Any]:
        with self.lock:
            grid = self.grid()
            if grid is None:
                raise EditRefusedError("no map yet: waiting for the prior map")
            border = drawn_border(body, grid, created=time.time())
            return {"message": self.add(border), **self._changed()}

    def edit(self, what: str, border_id: str = "", arg: Any = None) -> dict[str, Any]:
        """``what``: remove, undo, enabled (``arg`` bool) or label (``arg`` str)."""
        with self.lock:
            if what == "remove":
                message = self.remove(border_id)
            elif what == "undo":
                message = self.undo()
            elif what == "enabled":
                if not isinstance(arg, bool):
                    raise BorderError(f"enabled: expected true or false, got {arg!r}")
                message = self.set_enabled(border_id, arg)
            elif what == "label":
                if not isinstance(arg, str) or len(arg) > MAX_LABEL_CHARS:
                    raise BorderError(f"label: expected a string of at most {MAX_LABEL_CHARS} characters")
                message = self.relabel(border_id, arg)
            else:
                raise ConfigError(f"edit: unknown action {what!r}")
            return {"message": message, **self._changed()}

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
        filter parameters), encoded from the current registry, named like the bundle's files."""
        if role not in DOWNLOAD_ROLES:
            raise ConfigError(f"download: expected one of {', '.join(DOWNLOAD_ROLES)}, got {role!r}")
        with self.lock:
            ws = self._workspace()
            if ws is None:
                raise EditRefusedError("no map yet: waiting for the prior map")
            # An in-memory workspace (a node without an output) still names its files as a bundle.
            paths = ws.paths or BundlePaths.for_posterior(Path("posterior.yaml"))
            files = ws.encode_output(role, paths)
            stem = (paths.posterior if role == "posterior" else paths.keepout).stem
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

    def add(self, border: Border) -> str:
        return f"added border {self.workspace.add(border).id}; saved"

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

    def add(self, border: Border) -> str:
        return self._quiet(lambda: self.service.add_border(border))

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
