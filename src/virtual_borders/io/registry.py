"""The border registry: a JSON file beside a posterior map holding every taught border.

The posterior map is always rebuilt from the prior map file it names plus these borders, so any
border can be undone or removed later, and a lost or stale posterior image costs nothing.

File layout (``<posterior stem>.borders.json``, coordinates in metres in the map frame)::

    {"format": "virtual-borders/registry", "version": 1, "frame_id": "map",
     "prior": "../maps/lab.yaml",            # relative to this file
     "next_id": 3,
     "borders": [{"id": "b1", "side": "inside", "value": 100, "seed": [x, y],
                  "polygon": [[x, y], ...], "created": 1765522800.0,
                  "created_utc": "2025-12-12T07:00:00Z", "source": "markers", "meta": {}}]}

``side`` is informative (it follows from the seed) and is checked on load.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from ..checks import os_reason, resolve_path, show
from ..core.border import Border
from ..core.fusion import apply_borders
from ..core.grid import OccupancyGrid
from ..errors import BorderError, RegistryError
from .atomic import atomic_write_text

FORMAT = "virtual-borders/registry"
_NUM = r"(-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?)"
_PAIR = re.compile(r"\[\s*" + _NUM + r",\s*" + _NUM + r"\s*\]")
VERSION = 1


def registry_path_for(map_yaml: str | os.PathLike[str]) -> Path:
    """The registry file that belongs to a posterior map YAML."""
    p = Path(map_yaml)
    return p.with_name(p.stem + ".borders.json")


@dataclass(frozen=True)
class Registry:
    """The taught borders of one posterior map, oldest first. Immutable: edits return a new one."""

    prior: Path
    borders: tuple[Border, ...] = ()
    next_id: int = 1
    frame_id: str = "map"
    extra: dict[str, Any] = field(default_factory=dict)

    def ids(self) -> list[str]:
        return [b.id for b in self.borders]

    def add(self, border: Border) -> Registry:
        """Append a border, giving it the next free id ``b<N>`` unless it has an unused one."""
        if border.id and border.id in self.ids():
            raise RegistryError(f"border id {border.id!r} is already in the registry")
        taken = set(self.ids())
        n = self.next_id
        while not border.id and f"b{n}" in taken:
            n += 1
        new_id = border.id or f"b{n}"
        return Registry(
            self.prior,
            (*self.borders, border.replace(id=new_id)),
            n + 1,
            self.frame_id,
            self.extra,
        )

    def remove(self, border_id: str) -> Registry:
        if border_id not in self.ids():
            known = ", ".join(self.ids()) or "none"
            raise RegistryError(f"no border with id {border_id!r} (known: {known})")
        kept = tuple(b for b in self.borders if b.id != border_id)
        return Registry(self.prior, kept, self.next_id, self.frame_id, self.extra)

    def undo(self) -> Registry:
        """Remove the most recently taught border."""
        if not self.borders:
            raise RegistryError("the registry holds no border to undo")
        return self.remove(self.borders[-1].id)

    def posterior(self, prior: OccupancyGrid) -> OccupancyGrid:
        return apply_borders(prior, self.borders)


def _border_to_json(b: Border) -> dict[str, Any]:
    stamp = datetime.fromtimestamp(b.created, tz=timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    return {
        "id": b.id,
        "side": b.side.value,
        "value": b.value,
        "seed": [float(v) for v in b.seed],
        "polygon": [[float(x), float(y)] for x, y in b.polygon],
        "created": float(b.created),
        "created_utc": stamp,
        "source": b.source,
        "meta": b.meta,
    }


def registry_to_json(registry: Registry, path: Path) -> str:
    prior = Path(os.path.relpath(registry.prior.resolve(), path.resolve().parent))
    doc = {
        "format": FORMAT,
        "version": VERSION,
        "frame_id": registry.frame_id,
        "prior": prior.as_posix(),
        "next_id": registry.next_id,
        **registry.extra,
        "borders": [_border_to_json(b) for b in registry.borders],
    }
    text = json.dumps(doc, indent=1)
    # One [x, y] pair per line keeps a 2000-vertex border readable and diffable.
    return _PAIR.sub(r"[\1, \2]", text) + "\n"


def save_registry(registry: Registry, path: str | os.PathLike[str]) -> Path:
    p = Path(path)
    try:
        atomic_write_text(p, registry_to_json(registry, p))
    except OSError as exc:
        raise RegistryError(f"{p}: cannot write the registry ({exc.strerror or exc})") from None
    return p


def load_registry(path: str | os.PathLike[str]) -> Registry:
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RegistryError(f"{p}: no such registry file") from None
    except OSError as exc:
        raise RegistryError(f"{p}: expected a readable JSON registry, got {os_reason(exc)}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RegistryError(f"{p}: not a readable JSON registry ({exc})") from None
    if not isinstance(doc, dict):
        raise RegistryError(f"{p}: expected a JSON object, got {type(doc).__name__}")
    if doc.get("format") != FORMAT:
        raise RegistryError(f"{p} key 'format': expected {FORMAT!r}, got {doc.get('format')!r}")
    if doc.get("version") != VERSION:
        raise RegistryError(f"{p} key 'version': expected {VERSION}, got {doc.get('version')!r}")
    prior = doc.get("prior")
    if not isinstance(prior, str) or not prior:
        raise RegistryError(f"{p} key 'prior': expected the prior map's path, got {prior!r}")
    raw = doc.get("borders")
    if not isinstance(raw, list):
        raise RegistryError(f"{p} key 'borders': expected a list, got {type(raw).__name__}")
    borders = tuple(_border_from_json(item, p, i) for i, item in enumerate(raw))
    ids = [b.id for b in borders]
    if len(set(ids)) != len(ids):
        raise RegistryError(f"{p} key 'borders': border ids must be unique, got {ids}")
    next_id = doc.get("next_id", len(borders) + 1)
    if not isinstance(next_id, int) or next_id < 1:
        raise RegistryError(f"{p} key 'next_id': expected a positive integer, got {next_id!r}")
    known = {"format", "version", "frame_id", "prior", "next_id", "borders"}
    extra = {k: v for k, v in doc.items() if k not in known}
    return Registry(
        prior=(p.parent / prior).resolve(),
        borders=borders,
        next_id=next_id,
        frame_id=str(doc.get("frame_id", "map")),
        extra=extra,
    )


def _border_from_json(item: Any, path: Path, index: int) -> Border:
    where = f"{path} key 'borders[{index}]'"
    if not isinstance(item, dict):
        raise RegistryError(f"{where}: expected an object, got {type(item).__name__}")
    for key in ("id", "polygon", "seed"):
        if key not in item:
            raise RegistryError(f"{where}: missing key {key!r}")
    created = item.get("created", 0.0)
    if not isinstance(created, (int, float)) or not math.isfinite(created):
        raise RegistryError(f"{where}.created: expected seconds since the epoch, got {created!r}")
    try:
        border = Border(
            polygon=np.asarray(item["polygon"], dtype=np.float64),
            seed=np.asarray(item["seed"], dtype=np.float64),
            value=item.get("value", 100),
            id=str(item["id"]),
            created=float(created),
            source=str(item.get("source", "")),
            meta=_meta(item.get("meta"), where),
        )
    except (BorderError, TypeError, ValueError) as exc:
        raise RegistryError(f"{where}: {exc}") from None
    side = item.get("side")
    if side is not None and side != border.side.value:
        raise RegistryError(
            f"{where}.side: expected {border.side.value!r} (from the seed), got {side!r}"
        )
    return border


def _meta(value: Any, where: str) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise RegistryError(f"{where}.meta: expected an object {{...}}, got {show(value)}")
    return dict(value)


def same_file(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> bool:
    """True when both paths name the same file (also when neither exists yet)."""
    pa, pb = resolve_path(a), resolve_path(b)  # a symlink loop is one ConfigError line
    try:
        if pa.exists() and pb.exists():
            return os.path.samefile(pa, pb)
        return pa.resolve() == pb.resolve()
    except OSError:
        return pa.resolve() == pb.resolve()


def borders_summary(borders: Sequence[Border]) -> list[dict[str, Any]]:
    """One row per border for listings: id, side, value, vertices, length (m), area (m²), source."""
    return [
        {
            "id": b.id,
            "side": b.side.value,
            "value": b.value,
            "vertices": len(b.polygon),
            "length_m": round(b.length, 3),
            "area_m2": round(b.area, 3),
            "source": b.source,
            "created_utc": _border_to_json(b)["created_utc"],
        }
        for b in borders
    ]
