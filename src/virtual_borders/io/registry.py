"""The border registry: a JSON file beside a posterior map holding every taught border.

The posterior map and its Nav2 masks are always rebuilt from the prior map file the registry
names plus these borders, so any border can be undone, disabled or removed later, and a lost or
stale posterior image costs nothing. The workspace (io/workspace.py) is the only writer.

File layout, format version 2 (``<posterior stem>.borders.json``, metres in the map frame)::

    {"format": "virtual-borders/registry", "version": 2, "frame_id": "map",
     "prior": "../maps/lab.yaml",            # relative to this file
     "prior_identity": {"width": 244, "height": 140, "resolution": 0.025,
                        "origin": [0, 0, 0], "sha256": "…"},   # the prior the borders were taught on
     "revision": 7,                           # +1 on every save; in-memory writers compare it
     "outputs": {"keepout_mask": "post_keepout.yaml", …},      # the files this registry feeds
     "next_id": 3,
     "borders": [{"id": "b1", "kind": "polygon", "enabled": true, "label": "",
                  "value": 100, "side": "inside", "seed": [x, y], "polygon": [[x, y], ...],
                  "created": 1765522800.0, "created_utc": "2025-12-12T07:00:00Z",
                  "source": "markers", "meta": {}}]}

Version policy: every change of the format bumps ``VERSION``; files of an older version are
migrated on read (``Registry.notes`` says what was done) and written in the new version on the
next save. Version 1 (no ``kind``/``enabled``/``label``/``revision``/``prior_identity``/``outputs``)
reads as polygons, all enabled, revision 0.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from ..checks import os_reason, resolve_path, show
from ..core.fusion import apply_borders
from ..core.grid import OccupancyGrid
from ..core.kinds import TaughtBorder, spec, spec_of
from ..errors import BorderError, RegistryError
from .atomic import atomic_write_text

FORMAT = "virtual-borders/registry"
_NUM = r"(-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?)"
_PAIR = re.compile(r"\[\s*" + _NUM + r",\s*" + _NUM + r"\s*\]")
VERSION = 2
_READABLE_VERSIONS = (1, 2)


def registry_path_for(map_yaml: str | os.PathLike[str]) -> Path:
    """The registry file that belongs to a posterior map YAML."""
    p = Path(map_yaml)
    return p.with_name(p.stem + ".borders.json")


def prior_identity(grid: OccupancyGrid) -> dict[str, Any]:
    """What identifies the prior the borders were taught on: geometry and a hash of the cells.

    Borders are map-frame coordinates; on another map (re-mapped, shifted origin) they would
    keep off the wrong places, so a registry refuses a prior whose identity changed."""
    o = grid.origin
    return {
        "width": grid.width,
        "height": grid.height,
        "resolution": float(grid.resolution),
        "origin": [float(o.x), float(o.y), float(o.theta)],
        "sha256": hashlib.sha256(np.ascontiguousarray(grid.data).tobytes()).hexdigest(),
    }


def identity_difference(expected: dict[str, Any], grid: OccupancyGrid) -> str:
    """'' when ``grid`` has the identity ``expected``; else what differs, for a message."""
    got = prior_identity(grid)
    for key in ("width", "height", "resolution", "origin"):
        if key in expected and expected[key] != got[key]:
            return f"{key} {got[key]} instead of {expected[key]}"
    if expected.get("sha256") not in (None, got["sha256"]):
        return "its cells differ (content hash)"
    return ""


@dataclass(frozen=True)
class Registry:
    """The taught borders of one posterior map, oldest first. Immutable: edits return a new one.

    ``revision`` counts saves (in-memory writers compare it to notice edits made elsewhere);
    ``outputs`` maps an output role to the file it was written to (so undo rewrites them all);
    ``notes`` says what was migrated on read (never written)."""

    prior: Path
    borders: tuple[TaughtBorder, ...] = ()
    next_id: int = 1
    frame_id: str = "map"
    extra: dict[str, Any] = field(default_factory=dict)
    prior_identity: dict[str, Any] | None = None
    revision: int = 0
    outputs: dict[str, str] = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    def ids(self) -> list[str]:
        return [b.id for b in self.borders]

    def get(self, border_id: str) -> TaughtBorder:
        for b in self.borders:
            if b.id == border_id:
                return b
        known = ", ".join(self.ids()) or "none"
        raise RegistryError(f"no border with id {border_id!r} (known: {known})")

    def add(self, border: TaughtBorder) -> Registry:
        """Append a border, giving it the next free id ``b<N>`` unless it has an unused one."""
        if border.id and border.id in self.ids():
            raise RegistryError(f"border id {border.id!r} is already in the registry")
        taken = set(self.ids())
        n = self.next_id
        while not border.id and f"b{n}" in taken:
            n += 1
        new_id = border.id or f"b{n}"
        return replace(self, borders=(*self.borders, border.replace(id=new_id)), next_id=n + 1)

    def remove(self, border_id: str) -> Registry:
        self.get(border_id)
        return replace(self, borders=tuple(b for b in self.borders if b.id != border_id))

    def undo(self) -> Registry:
        """Remove the most recently taught border."""
        if not self.borders:
            raise RegistryError("the registry holds no border to undo")
        return self.remove(self.borders[-1].id)

    def updated(self, border_id: str, **changes: Any) -> Registry:
        """The registry with one border's fields changed (e.g. ``enabled``, ``label``)."""
        self.get(border_id)
        try:
            borders = tuple(b.replace(**changes) if b.id == border_id else b for b in self.borders)
        except (BorderError, TypeError, ValueError) as exc:
            raise RegistryError(f"border {border_id}: {exc}") from None
        return replace(self, borders=borders)

    def posterior(self, prior: OccupancyGrid) -> OccupancyGrid:
        return apply_borders(prior, self.borders)


def _utc(created: float) -> str:
    return datetime.fromtimestamp(created, tz=timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def _border_to_json(b: TaughtBorder) -> dict[str, Any]:
    kind = spec_of(b)
    return {
        "id": b.id,
        "kind": b.kind,
        "enabled": b.enabled,
        "label": b.label,
        "value": b.value,
        **kind.to_json(b),
        "created": float(b.created),
        "created_utc": _utc(b.created),
        "source": b.source,
        "meta": b.meta,
    }


def registry_to_json(registry: Registry, path: Path) -> str:
    prior = Path(os.path.relpath(registry.prior.resolve(), path.resolve().parent))
    doc: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "frame_id": registry.frame_id,
        "prior": prior.as_posix(),
    }
    if registry.prior_identity is not None:
        doc["prior_identity"] = registry.prior_identity
    doc.update(
        {
            "revision": registry.revision,
            "outputs": registry.outputs,
            "next_id": registry.next_id,
            **registry.extra,
            "borders": [_border_to_json(b) for b in registry.borders],
        }
    )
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


_KNOWN_KEYS = frozenset(
    {"format", "version", "frame_id", "prior", "prior_identity", "revision", "outputs", "next_id", "borders"}
)


def load_registry(path: str | os.PathLike[str]) -> Registry:
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RegistryError(f"{p}: no such registry file") from None
    except OSError as exc:
        raise RegistryError(f"{p}: expected a readable JSON registry, got {os_reason(exc)}") from None
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise RegistryError(f"{p}: not a readable JSON registry ({exc})") from None
    if not isinstance(doc, dict):
        raise RegistryError(f"{p}: expected a JSON object, got {type(doc).__name__}")
    if doc.get("format") != FORMAT:
        raise RegistryError(f"{p} key 'format': expected {FORMAT!r}, got {doc.get('format')!r}")
    version = doc.get("version")
    if isinstance(version, bool) or version not in _READABLE_VERSIONS:
        raise RegistryError(
            f"{p} key 'version': expected one of {', '.join(map(str, _READABLE_VERSIONS))}, got {version!r}"
        )
    notes: list[str] = []
    if version < VERSION:
        notes.append(
            f"{p}: registry format {version} read and migrated to {VERSION}; "
            f"it is written as {VERSION} on the next save"
        )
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
    if isinstance(next_id, bool) or not isinstance(next_id, int) or next_id < 1:
        raise RegistryError(f"{p} key 'next_id': expected a positive integer, got {next_id!r}")
    revision = doc.get("revision", 0)
    if isinstance(revision, bool) or not isinstance(revision, int) or revision < 0:
        raise RegistryError(f"{p} key 'revision': expected an integer >= 0, got {revision!r}")
    identity = doc.get("prior_identity")
    if identity is not None and not (
        isinstance(identity, dict) and {"width", "height", "resolution", "origin", "sha256"} <= identity.keys()
    ):
        raise RegistryError(
            f"{p} key 'prior_identity': expected width, height, resolution, origin and sha256, got {identity!r}"
        )
    if identity is None:
        notes.append(f"{p}: no prior identity recorded; it is recorded on the next save")
    outputs = doc.get("outputs", {})
    if not (isinstance(outputs, dict) and all(isinstance(k, str) and isinstance(v, str) for k, v in outputs.items())):
        raise RegistryError(f"{p} key 'outputs': expected an object of file names, got {outputs!r}")
    extra = {k: v for k, v in doc.items() if k not in _KNOWN_KEYS}
    return Registry(
        prior=(p.parent / prior).resolve(),
        borders=borders,
        next_id=next_id,
        frame_id=str(doc.get("frame_id", "map")),
        extra=extra,
        prior_identity=identity,
        revision=revision,
        outputs=dict(outputs),
        notes=tuple(notes),
    )


def _border_from_json(item: Any, path: Path, index: int) -> TaughtBorder:
    where = f"{path} key 'borders[{index}]'"
    if not isinstance(item, dict):
        raise RegistryError(f"{where}: expected an object, got {type(item).__name__}")
    if "id" not in item:
        raise RegistryError(f"{where}: missing key 'id'")
    created = item.get("created", 0.0)
    if isinstance(created, bool) or not isinstance(created, (int, float)) or not math.isfinite(created):
        raise RegistryError(f"{where}.created: expected seconds since the epoch, got {created!r}")
    meta = _meta(item.get("meta"), where)
    value = item.get("value", 100)
    if isinstance(value, bool) or not isinstance(value, int):
        raise RegistryError(f"{where}.value: expected an integer in 1..100, got {value!r}")
    enabled = item.get("enabled", True)
    if not isinstance(enabled, bool):
        raise RegistryError(f"{where}.enabled: expected true or false, got {enabled!r}")
    label = item.get("label", "")
    if not isinstance(label, str):
        raise RegistryError(f"{where}.label: expected a string, got {label!r}")
    try:
        kind = spec(item.get("kind", "polygon"))
    except BorderError as exc:
        raise RegistryError(f"{where}.kind: {exc}") from None
    common = {
        "id": str(item["id"]),
        "value": value,
        "created": float(created),
        "source": str(item.get("source", "")),
        "meta": dict(meta),
        "enabled": enabled,
        "label": label,
    }
    try:
        border: TaughtBorder = kind.from_json(item, common)
        return border
    except (BorderError, TypeError, ValueError) as exc:
        # A kind names the key it refuses as "key: …": append it to the entry's path.
        sep = "." if _KEYED.match(str(exc)) else ": "
        raise RegistryError(f"{where}{sep}{exc}") from None


_KEYED = re.compile(r"[a-z_]+: ")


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
    except (OSError, RuntimeError):
        return pa.absolute() == pb.absolute()


def borders_summary(borders: Sequence[TaughtBorder]) -> list[dict[str, Any]]:
    """One row per border for listings: id, kind, side, value, vertices, length (m), area (m²),
    enabled, label, source, created."""
    rows = []
    for b in borders:
        rows.append(
            {
                "id": b.id,
                "kind": b.kind,
                **spec_of(b).summary(b),
                "value": b.value,
                "enabled": b.enabled,
                "label": b.label,
                "source": b.source,
                "created_utc": _utc(b.created),
            }
        )
    return rows
