"""virtual-borders: teach a mobile robot where it must not go.

The foundation's public API is importable from here; names are resolved lazily, so importing
``virtual_borders.core`` never drags in the map-file readers (and their OpenCV import), and the
outer layers (teaching, interfaces, sim, ros) are imported from their own subpackages.
"""

from __future__ import annotations

import sys as _sys

if _sys.argv and _sys.argv[0].endswith("vborders"):
    # The console script imports this package before cli.main can catch Ctrl-C: until then an
    # interrupt ends with the same one line (and the shell's status 130), not a traceback.
    def _hook(kind: type[BaseException], exc: BaseException, tb: object, _default: object = _sys.excepthook) -> None:
        if issubclass(kind, KeyboardInterrupt):
            _sys.stderr.write("error: interrupted\n")
        else:
            _default(kind, exc, tb)  # type: ignore[operator]

    _sys.excepthook = _hook

import importlib

# Not imported from typing: the command line imports this package before it can catch Ctrl-C,
# and typing (with collections, re) is three quarters of that window.
TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import Any

__version__ = "0.1.0"

_EXPORTS = {
    "Border": "core.border",
    "KeepOffSide": "core.border",
    "Wall": "core.kinds.wall",
    "make_wall": "core.kinds.wall",
    "Split": "core.kinds.split",
    "make_split": "core.kinds.split",
    "Zone": "core.kinds.zone",
    "SpeedLimit": "core.kinds.zone",
    "TaughtBorder": "core.kinds",
    "kind_names": "core.kinds",
    "spec_of": "core.kinds",
    "apply_border": "core.fusion",
    "apply_borders": "core.fusion",
    "virtual_mask": "core.fusion",
    "Pose2D": "core.geometry",
    "point_in_polygon": "core.geometry",
    "points_in_polygon": "core.geometry",
    "FREE": "core.grid",
    "OCCUPIED": "core.grid",
    "UNKNOWN": "core.grid",
    "OccupancyGrid": "core.grid",
    "border_deviation": "core.metrics",
    "iou": "core.metrics",
    "jaccard": "core.metrics",
    "rasterize": "core.raster",
    "BorderError": "errors",
    "ConfigError": "errors",
    "MapFileError": "errors",
    "RegistryError": "errors",
    "TeachingError": "errors",
    "VirtualBordersError": "errors",
    "load_map": "io.mapfile",
    "save_map": "io.mapfile",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'virtual_borders' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


if TYPE_CHECKING:
    from .core.border import Border, KeepOffSide
    from .core.fusion import apply_border, apply_borders, virtual_mask
    from .core.geometry import Pose2D, point_in_polygon, points_in_polygon
    from .core.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
    from .core.kinds import TaughtBorder, kind_names, spec_of
    from .core.kinds.split import Split, make_split
    from .core.kinds.wall import Wall, make_wall
    from .core.kinds.zone import SpeedLimit, Zone
    from .core.metrics import border_deviation, iou, jaccard
    from .core.raster import rasterize
    from .errors import (
        BorderError,
        ConfigError,
        MapFileError,
        RegistryError,
        TeachingError,
        VirtualBordersError,
    )
    from .io.mapfile import load_map, save_map
