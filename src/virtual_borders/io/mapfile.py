"""ROS map_server map files: a YAML description plus an image, read and written as nav2 does.

Loading follows nav2_map_server's ``map_io.cpp`` as of its vectorised (Eigen) loader, ROS 2
rolling/kilted 2025 (navigation2 PR #5071):

* The image is reduced to one 8-bit grey level per pixel the way GraphicsMagick's grayscale
  conversion does it: Rec.601 luma with GraphicsMagick's integer weights,
  ``(306 R + 601 G + 117 B) >> 10`` (grey pixels keep their value exactly). 16-bit images are
  reduced to 8 bits as GraphicsMagick's 16-bit build (the one Debian and Ubuntu ship) exports
  them, ``v // 257``; PGM/PPM files whose maxval is not 255 or 65535 are first stretched to the
  full range, as GraphicsMagick's PNM reader does (OpenCV returns the stored numbers unscaled).
* Trinary and scale: ``occ = 1 - grey/255`` (``grey/255`` with ``negate``), computed in float32
  as nav2 does. ``occ >= occupied_thresh`` gives 100, ``occ <= free_thresh`` gives 0 (free wins
  if both). Scale mode maps ``free < occ < occupied`` to
  ``round((occ - free) / (occupied - free) * 100)`` (half away from zero); trinary makes them -1.
  A pixel with alpha < 255 is -1 in both modes.
* Raw: the grey level is the cell value when it is 0..100, else -1; ``negate`` and alpha are
  ignored.
* Image row 0 (the top) becomes the highest cell row: cell row 0 is the bottom image row.

Older nav2 releases (the per-pixel GraphicsMagick loop) differ only at the edges: they compared
with ``>``/``<`` (occupied checked first), averaged R, G, B instead of taking luma, and in trinary
mode averaged alpha into the shade instead of marking transparent pixels unknown. Files written
by ``save_map`` avoid every one of those edges, so both versions load them to the same cells.

The YAML is checked more strictly than nav2 does: nav2 does not check thresholds on load and
accepts numbers written as quoted strings; here thresholds must satisfy
``0 <= free_thresh < occupied_thresh <= 1`` and every number must be a YAML number.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import stat
import struct
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..checks import (
    MAX_COORDINATE_M,
    check_coordinate,
    check_number,
    check_positive,
    check_str,
    fail,
    is_number,
    os_reason,
    show,
)
from ..core.geometry import Pose2D
from ..core.grid import UNKNOWN, OccupancyGrid
from ..errors import MapFileError
from .atomic import atomic_write_bytes, atomic_write_text
from .yamlio import load_yaml_file

PathLike = str | os.PathLike[str]

# nav2 map_saver's default thresholds (checkSaveParameters).
DEFAULT_OCCUPIED_THRESH = 0.65
DEFAULT_FREE_THRESH = 0.25

# What a trinary YAML written here records. The image holds only 0 (occupied), 205 (unknown) and
# 254 (free), i.e. occ = 1.0, 0.196078 and 0.003922. nav2 map_saver records its save thresholds,
# by default free 0.25, and then 205 reloads as FREE (0.196 <= 0.25): unknown space silently turns
# free (nav2_bringup's depot maps show it). ROS 1 map_saver's 0.65 / 0.196 keep all three levels
# apart under both nav2 comparison rules (>=/<= today, >/< before): 0.003922 < 0.196 < 0.196078
# < 0.65 < 1.0, with margins far above float32 rounding.
TRINARY_YAML_OCCUPIED_THRESH = 0.65
TRINARY_YAML_FREE_THRESH = 0.196

# map_saver's grey levels for trinary images.
_PIXEL_OCCUPIED = 0
_PIXEL_UNKNOWN = 205
_PIXEL_FREE = 254

IMAGE_FORMATS = ("pgm", "png", "bmp")

# Largest map image read, in pixels, unless raised with VBORDERS_MAX_PIXELS (the CLI's
# --max-pixels sets it). 100 M pixels is a 1 km x 1 km building at 10 cm, about 1.5 GB while
# decoding; the check reads only the header, so a file that merely claims 10^10 pixels costs
# nothing and never reaches OpenCV (whose own limit, 2^30, raises an unexplained cv2.error).
DEFAULT_MAX_PIXELS = 100_000_000
MAX_PIXELS_ENV = "VBORDERS_MAX_PIXELS"
# OpenCV refuses more than this (CV_IO_MAX_IMAGE_PIXELS) whatever we allow.
_OPENCV_MAX_PIXELS = 1 << 30
_REQUIRED_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")


class MapMode(Enum):
    """How grey levels map to occupancy (nav2 ``MapMode``)."""

    TRINARY = "trinary"
    SCALE = "scale"
    RAW = "raw"

    @classmethod
    def parse(cls, value: MapMode | str, where: str = "mode") -> MapMode:
        """A mode from an enum member or its name, case-insensitive as nav2 reads it."""
        if isinstance(value, MapMode):
            return value
        if isinstance(value, str):
            with contextlib.suppress(ValueError):
                return cls(value.strip().lower())
        raise MapFileError(f"{where}: expected one of trinary, scale, raw, got {show(value)}")


@dataclass(frozen=True)
class MapMetadata:
    """The validated content of a map YAML. ``image`` is an absolute path (not symlink-resolved,
    like nav2's dirname join); ``resolution`` in metres per cell; ``origin`` the pose of the
    lower-left corner of cell (0, 0); thresholds are occupancy probabilities in [0, 1]."""

    image: Path
    resolution: float
    origin: Pose2D
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: MapMode = MapMode.TRINARY


# --------------------------------------------------------------------------------------------
# Reading


def read_map_yaml(yaml_path: PathLike) -> MapMetadata:
    """Parse and validate a map_server YAML; raises MapFileError naming the file and the key."""
    path = Path(yaml_path).expanduser()
    doc = _load_yaml_mapping(path)
    where = str(path)
    for key in _REQUIRED_KEYS:
        if key not in doc:
            raise MapFileError(f"{path}: key '{key}': expected a value (nav2 requires it), got no such key")

    image = check_str(doc["image"], where, "image", nonempty=True, error=MapFileError)
    image_path = Path(image)
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    image_path = Path(os.path.abspath(image_path))

    resolution = check_positive(doc["resolution"], where, "resolution", error=MapFileError)
    if resolution > MAX_COORDINATE_M:
        fail(where, "resolution", f"a cell size <= {MAX_COORDINATE_M:g} m", doc["resolution"], MapFileError)
    origin = doc["origin"]
    if not isinstance(origin, (list, tuple)) or len(origin) != 3:
        fail(where, "origin", "a list of 3 finite numbers [x, y, yaw]", origin, MapFileError)
    ox = check_coordinate(origin[0], where, "origin[0]", error=MapFileError)
    oy = check_coordinate(origin[1], where, "origin[1]", error=MapFileError)
    oyaw = check_number(origin[2], where, "origin[2]", error=MapFileError)

    negate = doc["negate"]
    # nav2 reads negate as an int (non-zero = true) and falls back to a bool.
    if not isinstance(negate, int):  # bool is an int subclass
        fail(where, "negate", "0, 1 or a boolean", negate, MapFileError)
    negate_flag = bool(negate)

    occupied = _number(path, "occupied_thresh", doc["occupied_thresh"])
    free = _number(path, "free_thresh", doc["free_thresh"])
    _check_thresholds(str(path), occupied, free)

    mode = MapMode.TRINARY
    if "mode" in doc:
        mode = MapMode.parse(doc["mode"], where=f"{path}: key 'mode'")

    return MapMetadata(
        image=image_path,
        resolution=resolution,
        origin=Pose2D(ox, oy, oyaw),
        negate=negate_flag,
        occupied_thresh=occupied,
        free_thresh=free,
        mode=mode,
    )


def load_map(yaml_path: PathLike) -> OccupancyGrid:
    """Load a map_server map (YAML + image) into an OccupancyGrid, cell for cell as nav2 does."""
    import cv2

    meta = read_map_yaml(yaml_path)
    grey, alpha = _read_grey_alpha(meta.image, Path(yaml_path).expanduser())
    lut = decode_lut(meta)
    # cv2's flip + table lookup run 5-10x faster than numpy fancy indexing on 8-bit images
    # (~0.4 ms vs ~3.8 ms for the 1.7 Mpixel warehouse map); the int8 table rides as uint8 bytes.
    cells = cv2.LUT(cv2.flip(grey, 0), lut.view(np.uint8)).view(np.int8)
    if alpha is not None and meta.mode is not MapMode.RAW:
        cells[alpha[::-1] < 255] = UNKNOWN
    return OccupancyGrid(cells, meta.resolution, meta.origin)


def decode_lut(meta: MapMetadata) -> NDArray[np.int8]:
    """Cell value (256,) of every 8-bit grey level under ``meta``'s mode, negate and thresholds
    (alpha aside). The arithmetic is float32 like nav2's, so threshold ties resolve identically."""
    levels = np.arange(256)
    if meta.mode is MapMode.RAW:
        return np.where(levels <= 100, levels, UNKNOWN).astype(np.int8)
    shade = levels.astype(np.float32) / np.float32(255.0)
    occ = shade if meta.negate else np.float32(1.0) - shade
    occ_t = np.float32(meta.occupied_thresh)
    free_t = np.float32(meta.free_thresh)
    lut = np.full(256, UNKNOWN, dtype=np.int8)
    if meta.mode is MapMode.SCALE:
        between = (occ > free_t) & (occ < occ_t)
        # nav2 subtracts the thresholds in double and divides the float array by the result.
        span = np.float32(meta.occupied_thresh - meta.free_thresh)
        scaled = (occ - free_t) / span * np.float32(100.0)
        # Eigen's round() is half away from zero; values here are positive and float32, so
        # floor(x + 0.5) in float64 is that rounding, exactly.
        lut[between] = np.floor(scaled[between].astype(np.float64) + 0.5).astype(np.int8)
    lut[occ >= occ_t] = 100
    lut[occ <= free_t] = 0
    return lut


def _load_yaml_mapping(path: Path) -> dict[Any, Any]:
    doc = load_yaml_file(path, "an existing map YAML file", MapFileError)
    if not isinstance(doc, dict):
        got = "an empty file" if doc is None else f"a {type(doc).__name__}"
        raise MapFileError(f"{path}: expected a YAML mapping of map keys, got {got}")
    return doc


def _is_number(v: object) -> bool:
    return is_number(v)


def _number(path: Path, key: str, value: object) -> float:
    if not _is_number(value):
        raise MapFileError(f"{path}: key '{key}': expected a number, got {show(value)}")
    try:
        return float(value)  # type: ignore[arg-type]
    except OverflowError:
        raise MapFileError(f"{path}: key '{key}': expected a finite number, got {show(value)}") from None


def _check_thresholds(where: str, occupied: float, free: float, kind: str = "key") -> None:
    """nav2 map_saver's threshold rules (its loader checks none): 0 <= free < occupied <= 1.
    ``kind`` names what carries them: a YAML "key" or a save_map "argument"."""
    if not (math.isfinite(occupied) and 0.0 <= occupied <= 1.0):
        raise MapFileError(
            f"{where}: {kind} 'occupied_thresh': expected a number in [0, 1], got {occupied!r}"
        )
    if not (math.isfinite(free) and 0.0 <= free <= 1.0):
        raise MapFileError(f"{where}: {kind} 'free_thresh': expected a number in [0, 1], got {free!r}")
    if occupied <= free:
        raise MapFileError(
            f"{where}: {kind}s 'occupied_thresh'/'free_thresh': expected occupied_thresh > "
            f"free_thresh, got {occupied!r} <= {free!r}"
        )


def _read_grey_alpha(
    image: Path, yaml_path: Path
) -> tuple[NDArray[np.uint8], NDArray[np.uint8] | None]:
    """8-bit grey levels (H, W) and 8-bit alpha (H, W) or None, in image row order."""
    where = f"{image} (image of {yaml_path})"
    try:
        st = os.stat(image)
    except OSError as exc:
        raise MapFileError(f"{where}: key 'image': expected an existing image file, got {os_reason(exc)}") from None
    if not stat.S_ISREG(st.st_mode):
        got = "a directory" if stat.S_ISDIR(st.st_mode) else "a special file"
        raise MapFileError(f"{where}: key 'image': expected an existing image file, got {got}")
    limit = max_pixels()
    try:
        with open(image, "rb") as fh:
            head = fh.read(512)
            size = image_header_size(head)
            if size is not None and size[0] * size[1] > limit:
                raise MapFileError(
                    f"{where}: key 'image': expected at most {limit} pixels (raise it with --max-pixels or "
                    f"{MAX_PIXELS_ENV}), got a header claiming {size[0]} x {size[1]}"
                )
            data = head + fh.read()
    except OSError as exc:
        raise MapFileError(f"{where}: key 'image': expected a readable file, got {os_reason(exc)}") from None
    if not data:
        raise MapFileError(f"{where}: key 'image': expected a PGM, PNG or BMP image, got 0 bytes")
    if size is not None and size[0] * size[1] > _OPENCV_MAX_PIXELS:
        raise MapFileError(
            f"{where}: key 'image': expected at most {_OPENCV_MAX_PIXELS} pixels (OpenCV's limit), "
            f"got {size[0]} x {size[1]}"
        )
    pixels = _imdecode(data)
    if pixels is None:
        raise MapFileError(
            f"{where}: key 'image': expected a PGM, PNG or BMP image, got bytes OpenCV cannot decode"
        )
    if pixels.size == 0 or pixels.shape[0] == 0 or pixels.shape[1] == 0:
        raise MapFileError(f"{where}: key 'image': expected a non-empty image, got 0 x 0 pixels")
    if pixels.dtype not in (np.uint8, np.uint16):
        raise MapFileError(
            f"{where}: key 'image': expected 8- or 16-bit pixels, got {pixels.dtype} pixels"
        )
    if pixels.ndim == 3 and pixels.shape[2] == 1:
        pixels = pixels[:, :, 0]
    if pixels.ndim == 3 and pixels.shape[2] not in (3, 4):
        raise MapFileError(
            f"{where}: key 'image': expected 1, 3 or 4 channels, got {pixels.shape[2]}"
        )

    maxval = _pnm_maxval(data)
    if maxval is not None and maxval not in (255, 65535):
        # GraphicsMagick stretches a PNM's 0..maxval to its full quantum range (rounded).
        stretched = np.floor(pixels.astype(np.float64) * (65535.0 / maxval) + 0.5)
        pixels = np.clip(stretched, 0, 65535).astype(np.uint16)

    alpha: NDArray[Any] | None = None
    if pixels.ndim == 2:
        grey: NDArray[Any] = pixels
    else:
        b = pixels[:, :, 0].astype(np.uint32)
        g = pixels[:, :, 1].astype(np.uint32)
        r = pixels[:, :, 2].astype(np.uint32)
        grey = (306 * r + 601 * g + 117 * b) >> 10
        if pixels.shape[2] == 4:
            alpha = pixels[:, :, 3]
    if pixels.dtype == np.uint16:
        # 16-bit quantum -> 8-bit export truncates (GraphicsMagick ScaleQuantumToChar).
        grey = grey // 257
        if alpha is not None:
            alpha = alpha // 257
    grey8 = np.ascontiguousarray(grey, dtype=np.uint8)
    alpha8 = None if alpha is None else alpha.astype(np.uint8, copy=False)
    return grey8, alpha8


def max_pixels() -> int:
    """The pixel limit for map images: DEFAULT_MAX_PIXELS, or the integer in VBORDERS_MAX_PIXELS."""
    text = os.environ.get(MAX_PIXELS_ENV)
    if text is None or not text.strip():
        return DEFAULT_MAX_PIXELS
    try:
        value = int(text.strip().replace("_", ""))
    except ValueError:
        value = 0
    if value < 1:
        raise MapFileError(f"environment variable {MAX_PIXELS_ENV}: expected a positive integer, got {show(text)}")
    return value


def image_header_size(head: bytes) -> tuple[int, int] | None:
    """(width, height) claimed by a PGM/PPM/PBM, PNG or BMP header (first bytes of the file), or
    None when the format is not recognised (OpenCV then decides)."""
    m = _PNM_SIZE.match(head)
    if m:
        return int(m.group(1)), int(m.group(2))
    if head[:8] == b"\x89PNG\r\n\x1a\n" and len(head) >= 24 and head[12:16] == b"IHDR":
        w, h = struct.unpack(">II", head[16:24])
        return int(w), int(h)
    if head[:2] == b"BM" and len(head) >= 26:
        dib = struct.unpack("<I", head[14:18])[0]
        if dib == 12:  # BITMAPCOREHEADER: 16-bit sizes
            w, h = struct.unpack("<HH", head[18:22])
        else:
            w, h = struct.unpack("<ii", head[18:26])
        return abs(int(w)), abs(int(h))
    return None


def _imdecode(data: bytes) -> NDArray[Any] | None:
    """cv2.imdecode without OpenCV's own ``[ERROR:0@…]`` log lines (our message says it all), and
    with its exceptions (e.g. a corrupt PNG chunk) turned into None like its other failures."""
    import cv2

    logging = getattr(getattr(cv2, "utils", None), "logging", None)
    previous = None
    if logging is not None:
        previous = logging.getLogLevel()
        logging.setLogLevel(logging.LOG_LEVEL_SILENT)
    try:
        out: NDArray[Any] | None = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_UNCHANGED)
        return out
    except cv2.error:
        return None
    finally:
        if logging is not None and previous is not None:
            logging.setLogLevel(previous)


_PNM_SIZE = re.compile(rb"P[1-6](?:\s|#[^\n]*\n)+(\d{1,20})(?:\s|#[^\n]*\n)+(\d{1,20})")
_PNM_SEP = rb"(?:\s|#[^\n]*\n)+"  # whitespace and comments between header fields
_PNM_HEADER = re.compile(rb"P[2356]" + (_PNM_SEP + rb"(\d+)") * 3)


def _pnm_maxval(data: bytes) -> int | None:
    """The maxval of a PGM/PPM (P2, P3, P5, P6) header, or None for other formats."""
    m = _PNM_HEADER.match(data[:512])
    return int(m.group(3)) if m else None


# --------------------------------------------------------------------------------------------
# Writing


def save_map(
    grid: OccupancyGrid,
    yaml_path: PathLike,
    mode: MapMode | str = MapMode.TRINARY,
    occupied_thresh: float = DEFAULT_OCCUPIED_THRESH,
    free_thresh: float = DEFAULT_FREE_THRESH,
    image_format: str | None = None,
) -> Path:
    """Write ``grid`` as a map_server map (``encode_map`` says how); both files are written
    atomically, image first. Returns the YAML path."""
    (image_file, image_bytes), (yaml_file, text) = encode_map(
        grid, yaml_path, mode, occupied_thresh, free_thresh, image_format
    )
    where = str(yaml_file)
    existed = image_file.exists()
    try:
        atomic_write_bytes(image_file, image_bytes)
    except OSError as exc:
        raise MapFileError(f"{image_file}: expected a writable image path, got {exc}") from None
    try:
        atomic_write_text(yaml_file, text.decode("utf-8"))
    except OSError as exc:
        if not existed:
            # A fresh image without its YAML is debris; an overwritten one cannot be restored.
            with contextlib.suppress(OSError):
                image_file.unlink()
        raise MapFileError(f"{where}: expected a writable YAML path, got {exc}") from None
    return yaml_file


def encode_map(
    grid: OccupancyGrid,
    yaml_path: PathLike,
    mode: MapMode | str = MapMode.TRINARY,
    occupied_thresh: float = DEFAULT_OCCUPIED_THRESH,
    free_thresh: float = DEFAULT_FREE_THRESH,
    image_format: str | None = None,
) -> tuple[tuple[Path, bytes], tuple[Path, bytes]]:
    """Encode ``grid`` as a map_server map: ``<stem>.<image_format>`` beside ``yaml_path``, and the
    YAML naming it relatively.

    ``image_format`` is pgm, png or bmp; None picks map_saver's default (png for scale, pgm
    otherwise). Cell values map to grey levels as map_saver does:

    * trinary: v < 0 or v > 100 -> 205; v <= rint(free*100) -> 254; v >= rint(occupied*100) -> 0;
      else 205. The YAML records 0.65 / 0.196 (see TRINARY_YAML_*), so it reloads as -1/0/100.
    * scale: every value 0..100 gets the grey level that reloads to it under the given
      thresholds (0 -> 255 and 100 -> 0 as map_saver; in between, the level nearest the linear
      inverse); other values are transparent (unknown), which needs png.
    * raw: 0..100 written as that grey level, anything else as 255 (unknown on reload).

    Save-then-load gives the same cells for every value the mode represents (trinary -1/0/100,
    scale and raw -1..100), and the same resolution and origin (floats are written exactly, not
    map_saver's 3 significant digits). Returns ((image path, bytes), (YAML path, bytes)) without
    writing anything, so a caller can write a whole bundle as one transaction.
    """
    yaml_file = Path(yaml_path).expanduser()
    where = str(yaml_file)
    if yaml_file.suffix.lower() not in (".yaml", ".yml"):
        raise MapFileError(
            f"{where}: argument 'yaml_path': expected a file name ending in .yaml or .yml, got "
            f"{yaml_file.suffix or 'no suffix'!r}"
        )
    if yaml_file.is_dir():
        raise MapFileError(f"{where}: argument 'yaml_path': expected a file path, got a directory")
    map_mode = MapMode.parse(mode, where=f"{where}: argument 'mode'")
    for key, value in (("occupied_thresh", occupied_thresh), ("free_thresh", free_thresh)):
        if not _is_number(value):
            raise MapFileError(f"{where}: argument '{key}': expected a number, got {show(value)}")
    occupied = float(occupied_thresh)
    free = float(free_thresh)
    _check_thresholds(where, occupied, free, kind="argument")

    fmt = image_format
    if fmt is None:
        fmt = "png" if map_mode is MapMode.SCALE else "pgm"
    if not isinstance(fmt, str) or fmt.lower().lstrip(".") not in IMAGE_FORMATS:
        raise MapFileError(f"{where}: argument 'image_format': expected one of pgm, png, bmp, got {fmt!r}")
    fmt = fmt.lower().lstrip(".")
    image_file = yaml_file.with_suffix("." + fmt)

    data = grid.data
    unknown = (data < 0) | (data > 100)
    if map_mode is MapMode.SCALE and fmt != "png" and bool(unknown.any()):
        raise MapFileError(
            f"{where}: argument 'image_format': expected png for a scale map with unknown cells (only png "
            f"carries the alpha that marks them), got {fmt!r}"
        )

    if map_mode is MapMode.TRINARY:
        pixels: NDArray[np.uint8] = _trinary_encode_lut(occupied, free)[data[::-1].view(np.uint8)]
        yaml_occ, yaml_free = TRINARY_YAML_OCCUPIED_THRESH, TRINARY_YAML_FREE_THRESH
    elif map_mode is MapMode.RAW:
        pixels = _raw_encode_lut()[data[::-1].view(np.uint8)]
        yaml_occ, yaml_free = occupied, free
    else:
        grey = _scale_encode_lut(occupied, free, where)[data[::-1].view(np.uint8)]
        if fmt == "png":
            alpha = np.where(unknown[::-1], np.uint8(0), np.uint8(255))
            pixels = np.dstack((grey, grey, grey, alpha))
        else:
            pixels = grey
        yaml_occ, yaml_free = occupied, free

    import cv2

    ok, encoded = cv2.imencode("." + fmt, np.ascontiguousarray(pixels))
    if not ok:
        raise MapFileError(f"{image_file}: expected OpenCV to encode a {fmt} image, got a failure")
    text = _map_yaml_text(image_file.name, map_mode, grid, yaml_occ, yaml_free)
    return (image_file, encoded.tobytes()), (yaml_file, text.encode("utf-8"))


def _cell_values_by_byte() -> NDArray[np.int64]:
    """The int8 value (-128..127) of each byte 0..255: encode tables are indexed by the cell's
    byte (``data.view(uint8)``), so one fancy-index pass encodes a whole grid."""
    return np.arange(256, dtype=np.int64).astype(np.uint8).view(np.int8).astype(np.int64)


def _trinary_encode_lut(occupied: float, free: float) -> NDArray[np.uint8]:
    v = _cell_values_by_byte()
    free_int = int(np.rint(free * 100.0))
    occ_int = int(np.rint(occupied * 100.0))
    out = np.full(256, _PIXEL_UNKNOWN, dtype=np.int64)
    valid = (v >= 0) & (v <= 100)
    out[valid & (v >= occ_int)] = _PIXEL_OCCUPIED
    out[valid & (v <= free_int)] = _PIXEL_FREE  # map_saver tests free first: free wins
    return out.astype(np.uint8)


def _raw_encode_lut() -> NDArray[np.uint8]:
    v = _cell_values_by_byte()
    return np.where((v >= 0) & (v <= 100), v, 255).astype(np.uint8)


def _scale_encode_lut(occupied: float, free: float, where: str) -> NDArray[np.uint8]:
    """Grey level per cell byte so that nav2's scale decoding gives the value back; unknown and
    out-of-range cells get mid grey (map_saver's 0.5; transparency marks them)."""
    decode = decode_lut(MapMetadata(Path(), 1.0, Pose2D(), False, occupied, free, MapMode.SCALE))
    levels = np.arange(256)
    grey_of_value = np.empty(101, dtype=np.int64)
    grey_of_value[0] = 255
    grey_of_value[100] = 0
    for value in range(1, 100):
        candidates = levels[decode == value]
        if len(candidates) == 0:
            raise MapFileError(
                f"{where}: arguments 'occupied_thresh'/'free_thresh': expected a band wide enough for scale mode "
                f"to give every value 0..100 a grey level (about 0.4 or more), got "
                f"{occupied!r} - {free!r}, with no level for {value}"
            )
        target = 255.0 * (1.0 - (free + value / 100.0 * (occupied - free)))
        grey_of_value[value] = candidates[np.argmin(np.abs(candidates - target))]
    v = _cell_values_by_byte()
    valid = (v >= 0) & (v <= 100)
    out = np.full(256, 127, dtype=np.int64)
    out[valid] = grey_of_value[v[valid]]
    return out.astype(np.uint8)


_PLAIN_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]*")


def _map_yaml_text(
    image_name: str, mode: MapMode, grid: OccupancyGrid, occupied: float, free: float
) -> str:
    """map_saver's key order and layout, with exact floats."""
    o = grid.origin
    image = image_name if _PLAIN_NAME.fullmatch(image_name) else _yaml_quoted(image_name)
    return (
        f"image: {image}\n"
        f"mode: {mode.value}\n"
        f"resolution: {_yaml_float(grid.resolution)}\n"
        f"origin: [{_yaml_float(o.x)}, {_yaml_float(o.y)}, {_yaml_float(o.theta)}]\n"
        f"negate: 0\n"
        f"occupied_thresh: {_yaml_float(occupied)}\n"
        f"free_thresh: {_yaml_float(free)}\n"
    )


def _yaml_float(x: float) -> str:
    """The shortest exact repr, spelled so that YAML 1.1 (PyYAML) and yaml-cpp both read a float:
    1.1 wants a '.' in the mantissa and a signed exponent, so 1e-05 becomes 1.0e-05."""
    r = repr(float(x))
    if "e" in r:
        mantissa, exponent = r.split("e")
        if "." not in mantissa:
            mantissa += ".0"
        if exponent[0] not in "+-":
            exponent = "+" + exponent
        r = f"{mantissa}e{exponent}"
    return r


def _yaml_quoted(s: str) -> str:
    # A JSON string is a valid YAML double-quoted scalar, escapes included.
    return json.dumps(s)
