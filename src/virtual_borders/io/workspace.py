"""The taught-map workspace: the one owner of a taught map on disk.

A bundle is the prior (never written, unless it came over a topic and has no file yet), the
posterior, its registry, the Nav2 keepout mask and the mask's filter parameters. One naming
scheme, beside the posterior ``<stem>.yaml``::

    <stem>.yaml / .pgm|.png           the posterior: prior + every enabled border
    <stem>.borders.json               the registry: the source of truth
    <stem>_keepout.yaml / .pgm        the Nav2 keepout mask (override: ``keepout=``, recorded)
    <stem>_keepout_params.yaml        the filter servers' parameters for that mask
    <stem>_speed.yaml / .png          the Nav2 speed filter mask, only while an enabled speed zone
                                      exists (override: ``speed=``, recorded)
    <stem>_speed_params.yaml          the speed filter servers' parameters for that mask

When the last enabled speed zone goes (removed, disabled, undone), the speed mask and its
parameters leave the registry's outputs and the files the previous save wrote are deleted in the
same transaction: a stale mask left on disk would keep slowing the robot down.

Every save is one transaction, serialised by an exclusive lock on ``a hidden ``.<stem>.borders.json.lock````:

1. under the lock, the registry on disk is re-read; an in-memory writer whose base revision is
   no longer the file's replays its pending edits onto the file's registry (or refuses, one line);
2. every output is encoded in memory and written to a temporary sibling (fsynced) — an error
   here (full disk, a folder in the way) leaves every file as it was;
3. a journal naming the renames is written, the renames run with the registry last, the folder
   is fsynced, the journal removed. A kill during step 3 leaves the journal: the next open rolls
   the renames forward, so readers through the workspace see the old bundle or the new one.

On open, leftover temporary files are removed and outputs that do not match the registry's
checksums are reported (``problems``); ``rebuild`` rewrites them from prior + registry.
"""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import fcntl
import hashlib
import json
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..core.fusion import occupancy_borders
from ..core.grid import OCCUPIED_THRESHOLD, OccupancyGrid
from ..core.kinds import TaughtBorder
from ..core.kinds.zone import Zone, speed_zones
from ..errors import ConfigError, OutputError, RegistryError, VirtualBordersError
from .mapfile import MapMode, encode_map, load_map, read_map_yaml
from .nav2 import keepout_filter_params, keepout_mask
from .outputs import check_outputs
from .registry import (
    Registry,
    identity_difference,
    load_registry,
    prior_identity,
    registry_path_for,
    registry_to_json,
    same_file,
)
from .speedmask import speed_filter_params, speed_mask

# A second writer waits this long for the lock, then fails naming the holder (s).
LOCK_TIMEOUT_S = 10.0
_TMP_TAG = ".vbtmp"
_JOURNAL_SUFFIX = ".txn"

Edit = Callable[[Registry], Registry]


@dataclass(frozen=True)
class BundlePaths:
    """Where a bundle's files go. Built from the posterior's YAML path by the naming scheme;
    ``keepout`` and ``speed`` may be overridden (the registry records the overrides)."""

    posterior: Path
    registry: Path
    keepout: Path
    keepout_params: Path
    speed: Path
    speed_params: Path

    @classmethod
    def for_posterior(cls, posterior: Path, keepout: Path | None = None, speed: Path | None = None) -> BundlePaths:
        posterior = Path(posterior).expanduser()
        default = posterior.with_name(posterior.stem + "_keepout.yaml")
        mask = Path(keepout).expanduser() if keepout is not None else default
        smask = Path(speed).expanduser() if speed is not None else posterior.with_name(posterior.stem + "_speed.yaml")
        return cls(
            posterior=posterior,
            registry=registry_path_for(posterior),
            keepout=mask,
            keepout_params=mask.with_name(mask.stem + "_params.yaml"),
            speed=smask,
            speed_params=smask.with_name(smask.stem + "_params.yaml"),
        )

    @property
    def lock(self) -> Path:
        # Hidden: it stays after the writer is done (removing a lock file races with a waiter).
        return self.registry.with_name("." + self.registry.name + ".lock")

    @property
    def journal(self) -> Path:
        return self.registry.with_name("." + self.registry.name + _JOURNAL_SUFFIX)

    def outputs(self, speed: bool = False) -> dict[str, Path]:
        """The output roles the registry records (relative to the registry's folder on disk);
        ``speed``: the speed mask's too (written only while an enabled speed zone exists)."""
        roles = {"posterior": self.posterior, "keepout_mask": self.keepout, "keepout_params": self.keepout_params}
        if speed:
            roles.update({"speed_mask": self.speed, "speed_params": self.speed_params})
        return roles

    def checked(self, arg: str, keepout_arg: str = "", speed_arg: str = "") -> dict[str, Path | None]:
        """Every output with the argument that names it, for ``check_outputs``."""
        mask_arg = keepout_arg or f"{arg} (its keepout mask)"
        speed_arg = speed_arg or f"{arg} (its speed mask)"
        return {arg: self.posterior, mask_arg: self.keepout, f"{mask_arg} (its filter parameters)": self.keepout_params,
                speed_arg: self.speed, f"{speed_arg} (its filter parameters)": self.speed_params}


def posterior_mode(prior_mode: MapMode, borders: tuple[TaughtBorder, ...]) -> MapMode:
    """The prior's map mode, unless a border value would not survive it: a trinary image only has
    occupied (>= the occupied threshold) and free, so lower values are saved in scale mode
    (only borders that change the posterior count: a speed zone's value is never written)."""
    if prior_mode is MapMode.TRINARY and any(b.value < OCCUPIED_THRESHOLD for b in occupancy_borders(borders)):
        return MapMode.SCALE
    return prior_mode


# ------------------------------------------------------------------------------------ locking


@contextlib.contextmanager
def exclusive_lock(path: Path, timeout_s: float = LOCK_TIMEOUT_S) -> Iterator[None]:
    """Hold an exclusive flock on ``path`` (created once, never written: a failed edit must leave
    the folder byte for byte as it was). A writer that gives up after ``timeout_s`` names the
    holder, found in /proc/locks by the lock file's inode."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_CREAT, 0o666 & ~_umask())
    except OSError as exc:
        raise OutputError(f"{path}: cannot create the lock file ({exc.strerror or exc})") from None
    try:
        deadline = time.monotonic() + timeout_s
        delay = 0.005
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except OSError as exc:
                if exc.errno not in (errno.EAGAIN, errno.EACCES):
                    raise OutputError(f"{path}: cannot lock ({exc.strerror or exc})") from None
            if time.monotonic() >= deadline:
                raise OutputError(
                    f"{path}: another writer ({lock_holder(fd)}) has held the lock for more than {timeout_s:g} s; "
                    "try again when it has finished"
                )
            time.sleep(delay)
            delay = min(delay * 2, 0.1)
        yield
    finally:
        os.close(fd)  # closing releases the lock


def lock_holder(fd: int) -> str:
    """``pid N (command)`` of the process holding a flock on the file open as ``fd``."""
    st = os.fstat(fd)
    dev = f"{os.major(st.st_dev):02x}:{os.minor(st.st_dev):02x}:{st.st_ino}"
    try:
        lines = Path("/proc/locks").read_text().splitlines()
    except OSError:
        return "unknown process"
    for line in lines:
        parts = line.split()
        # "1: FLOCK  ADVISORY  WRITE 1234 08:01:5678 0 EOF"; waiters are marked "->".
        if "->" in parts or len(parts) < 6 or parts[1] != "FLOCK":
            continue
        if parts[5] == dev:
            pid = parts[4]
            try:
                name = Path(f"/proc/{pid}/comm").read_text().strip()
            except OSError:
                name = ""
            return f"pid {pid}" + (f" ({name})" if name else "")
    return "unknown process"


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


# ------------------------------------------------------------------------------ transactions


def _tmp_name(final: Path) -> Path:
    return final.with_name(f".{final.name}.{os.getpid()}{_TMP_TAG}")


def _fsync_dir(folder: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _write_synced(path: Path, data: bytes, mode: int) -> None:
    """Write ``data`` to ``path`` (created or truncated) and fsync it; OSError as raised."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, mode)
    try:
        view = memoryview(data)
        while view:  # os.write may write less than asked
            n = os.write(fd, view)
            view = view[n:]
        os.fsync(fd)
    finally:
        os.close(fd)


def write_transaction(files: list[tuple[Path, bytes]], journal: Path, remove: tuple[Path, ...] = ()) -> None:
    """Write ``files`` (in order; the last one is the commit point, the registry) so that either
    all of them or none are replaced, then delete the files ``remove`` names (outputs the new
    registry no longer records; the journal names them, so a kill cannot leave them behind).
    Raises OutputError before any rename if anything cannot be written."""
    written: list[tuple[Path, Path]] = []
    mode = 0o666 & ~_umask()
    try:
        for final, data in files:
            if final.is_dir():
                raise OutputError(f"{final}: expected a file path, got a directory")
            if final.exists() and not os.access(final, os.W_OK):
                raise OutputError(f"{final}: not writable (permission or immutable flag); nothing written")
            tmp = _tmp_name(final)
            try:
                _write_synced(tmp, data, mode)
            except OSError as exc:
                with contextlib.suppress(OSError):
                    tmp.unlink()
                raise OutputError(f"{final}: cannot write ({exc.strerror or exc}); nothing written") from None
            written.append((tmp, final))
        doc = {"renames": [[str(t), str(f)] for t, f in written], "removes": [str(f) for f in remove]}
        try:
            _write_synced(journal, json.dumps(doc).encode(), mode)
        except OSError as exc:
            with contextlib.suppress(OSError):
                journal.unlink()
            raise OutputError(f"{journal}: cannot write the journal ({exc.strerror or exc}); nothing written") from None
    except BaseException:
        for tmp, _ in written:
            with contextlib.suppress(OSError):
                tmp.unlink()
        raise
    for folder in {f.parent for _, f in written} | {journal.parent}:
        _fsync_dir(folder)
    _roll_forward(journal)


def _roll_forward(journal: Path) -> bool:
    """Complete the renames a journal names (those whose temporary file still exists), then
    remove it. Returns True when there was a journal."""
    try:
        doc = json.loads(journal.read_text(encoding="utf-8"))
        renames = [(Path(t), Path(f)) for t, f in doc["renames"]]
        removes = [Path(f) for f in doc.get("removes", ())]
    except FileNotFoundError:
        return False
    except (OSError, ValueError, KeyError, TypeError):
        # A journal that was not completely written: its renames never started.
        renames, removes = [], []
        for t in journal.parent.glob(f".*{_TMP_TAG}"):
            with contextlib.suppress(OSError):
                t.unlink()
    for tmp, final in renames:
        if tmp.exists():
            try:
                os.replace(tmp, final)
            except OSError as exc:
                raise OutputError(f"{final}: cannot rename into place ({exc.strerror or exc})") from None
    for gone in removes:
        with contextlib.suppress(FileNotFoundError):
            gone.unlink()
    for folder in {f.parent for _, f in renames} | {f.parent for f in removes}:
        _fsync_dir(folder)
    journal.unlink()
    _fsync_dir(journal.parent)
    return True


def _read_registry(paths: BundlePaths, lock_timeout_s: float) -> Registry:
    """Read a bundle's registry; a transaction a kill interrupted is first completed (under the
    lock) and leftover temporary files removed. Reading alone needs no lock: the registry is
    replaced by rename, so it is always a whole file."""
    if paths.journal.exists() or _leftovers(paths):
        with exclusive_lock(paths.lock, lock_timeout_s):
            _roll_forward(paths.journal)
            _remove_leftovers(paths)
    return load_registry(paths.registry)


def _leftovers(paths: BundlePaths) -> list[Path]:
    found: list[Path] = []
    for final in (*_all_files(paths), paths.registry):
        found += final.parent.glob(f".{final.name}.*{_TMP_TAG}")
    return found


def _remove_leftovers(paths: BundlePaths) -> list[Path]:
    removed = []
    for final in (*_all_files(paths), paths.registry):
        for tmp in final.parent.glob(f".{final.name}.*{_TMP_TAG}"):
            with contextlib.suppress(OSError):
                tmp.unlink()
                removed.append(tmp)
    return removed


def _all_files(paths: BundlePaths) -> list[Path]:
    """Every output file the bundle may have (both image formats)."""
    out = []
    for yaml_path in (paths.posterior, paths.keepout, paths.speed):
        out += [yaml_path, *(yaml_path.with_suffix(s) for s in (".pgm", ".png", ".bmp"))]
    out += [paths.keepout_params, paths.speed_params]
    return out


# ---------------------------------------------------------------------------------- workspace


class Workspace:
    """A taught map: prior, registry, posterior and masks, edited and saved as one.

    ``autosave``: every edit is saved at once (the CLI, the web page). Without it (the ROS node
    without ``auto_save``) edits stay in memory until ``save``; then, if the registry on disk
    changed meanwhile (another writer), the pending edits are replayed onto it.
    ``paths`` None: an in-memory workspace with nowhere to save (the node without an output).
    """

    def __init__(
        self,
        prior: OccupancyGrid,
        prior_path: Path | None,
        paths: BundlePaths | None,
        registry: Registry,
        *,
        autosave: bool = True,
        prior_mode: MapMode = MapMode.TRINARY,
        frame_id: str = "map",
        lock_timeout_s: float = LOCK_TIMEOUT_S,
    ) -> None:
        self.prior = prior
        self.prior_path = prior_path
        self.paths = paths
        self.autosave = autosave
        self.prior_mode = prior_mode
        self.frame_id = frame_id
        self.lock_timeout_s = lock_timeout_s
        self._base = registry
        self._pending: list[Edit] = []
        self._registry = registry
        self._posterior: OccupancyGrid | None = None
        self.notes: tuple[str, ...] = registry.notes
        self.problems: tuple[str, ...] = ()

    # ------------------------------------------------------------------ opening

    @classmethod
    def open(
        cls,
        map_yaml: Path,
        out: Path | None = None,
        *,
        keepout: Path | None = None,
        speed: Path | None = None,
        autosave: bool = True,
        lock_timeout_s: float = LOCK_TIMEOUT_S,
        arg: str = "argument --out",
        keepout_arg: str = "",
        speed_arg: str = "",
    ) -> Workspace:
        """Open a taught map.

        ``out`` None: ``map_yaml`` is a posterior with its registry, opened in place. Otherwise
        ``map_yaml`` is the prior and ``out`` the posterior to write: if ``out`` already has a
        registry of the same prior, its borders are continued. ``arg`` names the output in
        messages (an argument or a ROS parameter)."""
        map_yaml = Path(map_yaml).expanduser()
        if out is None:
            reg_path = registry_path_for(map_yaml)
            # A dangling or looping link goes on to load_registry, which names it.
            if not (reg_path.exists() or reg_path.is_symlink()):
                raise RegistryError(f"{reg_path}: no registry beside {map_yaml} (was it written by vborders?)")
            paths = BundlePaths.for_posterior(map_yaml, keepout, speed)
            registry = _read_registry(paths, lock_timeout_s)
            prior_path = registry.prior
            paths = cls._recorded_paths(paths, registry, keepout, speed)
        else:
            out = Path(out).expanduser()
            if same_file(out, map_yaml):
                raise RegistryError(f"{arg}: {out} is the prior map; the prior is never overwritten")
            paths = BundlePaths.for_posterior(out, keepout, speed)
            prior_path = map_yaml
            if paths.registry.exists() or paths.registry.is_symlink():
                registry = _read_registry(paths, lock_timeout_s)
                if not same_file(registry.prior, map_yaml):
                    raise RegistryError(
                        f"{paths.registry}: belongs to prior {registry.prior}, not {map_yaml}; "
                        f"choose another {arg.split()[-1]}"
                    )
                paths = cls._recorded_paths(paths, registry, keepout, speed)
            else:
                registry = Registry(prior=map_yaml.resolve())
        check_outputs(prior_path, paths.checked(arg, keepout_arg, speed_arg))
        prior = load_map(prior_path)
        ws = cls(prior, prior_path, paths, registry, autosave=autosave,
                 prior_mode=read_map_yaml(prior_path).mode, frame_id=registry.frame_id,
                 lock_timeout_s=lock_timeout_s)
        ws._check_identity()
        ws.problems = tuple(ws._check_outputs())
        return ws

    @classmethod
    def in_memory(
        cls,
        prior: OccupancyGrid,
        out: Path | None = None,
        *,
        prior_path: Path | None = None,
        frame_id: str = "map",
        autosave: bool = False,
        resume: bool = False,
        prior_copy: Path | None = None,
        arg: str = "parameter ~output_yaml",
    ) -> Workspace:
        """A workspace on a prior that is already loaded (e.g. from a map topic). ``out``: where
        ``save`` writes the bundle (None: nowhere); a prior without a file is then saved beside
        it as ``prior_copy`` (default ``<stem>_prior.yaml``) so the registry can always be
        rebuilt. ``resume``: continue the borders of ``out``'s registry."""
        paths = BundlePaths.for_posterior(Path(out)) if out is not None else None
        if prior_path is not None:
            reg_prior = prior_path
        elif prior_copy is not None:
            reg_prior = Path(prior_copy)
        elif paths is not None:
            reg_prior = paths.posterior.with_name(paths.posterior.stem + "_prior.yaml")
        else:
            reg_prior = Path("prior.yaml")
        registry = Registry(prior=Path(reg_prior).resolve(), frame_id=frame_id)
        if resume and paths is not None and paths.registry.exists():
            loaded = _read_registry(paths, LOCK_TIMEOUT_S)
            registry = dataclasses.replace(
                registry, borders=loaded.borders, next_id=loaded.next_id, revision=loaded.revision,
                outputs=loaded.outputs, notes=loaded.notes,
            )
        if prior_path is not None and paths is not None:
            check_outputs(prior_path, paths.checked(arg))
        mode = read_map_yaml(prior_path).mode if prior_path is not None else MapMode.TRINARY
        return cls(prior, prior_path, paths, registry, autosave=autosave, prior_mode=mode, frame_id=frame_id)

    @staticmethod
    def _recorded_paths(
        paths: BundlePaths, registry: Registry, keepout: Path | None, speed: Path | None = None
    ) -> BundlePaths:
        """Explicit mask overrides recorded in the registry are used again when not given."""
        recorded = registry.outputs.get("keepout_mask")
        recorded_speed = registry.outputs.get("speed_mask")
        if keepout is None and recorded:
            keepout = paths.registry.parent / recorded
        if speed is None and recorded_speed:
            speed = paths.registry.parent / recorded_speed
        return BundlePaths.for_posterior(paths.posterior, keepout, speed)

    def _check_identity(self) -> None:
        expected = self._base.prior_identity
        if expected is None:
            return
        diff = identity_difference(expected, self.prior)
        if diff:
            where = self.paths.registry if self.paths else "registry"
            raise RegistryError(
                f"{where}: the prior {self.prior_path} changed since the borders were taught ({diff}); "
                "if it is a new map of the same place, re-anchor with `vborders borders reanchor`"
            )

    # ------------------------------------------------------------------ state

    @property
    def registry(self) -> Registry:
        return self._registry

    @property
    def borders(self) -> tuple[TaughtBorder, ...]:
        return self._registry.borders

    @property
    def revision(self) -> int:
        return self._base.revision

    @property
    def dirty(self) -> bool:
        """Edits not saved yet."""
        return bool(self._pending)

    @property
    def posterior(self) -> OccupancyGrid:
        if self._posterior is None:
            self._posterior = self._registry.posterior(self.prior)
        return self._posterior

    def keepout(self) -> OccupancyGrid:
        return keepout_mask(self.prior, self._registry.borders)

    # ------------------------------------------------------------------ edits

    def _edit(self, edit: Edit) -> Registry:
        new = edit(self._registry)  # raises before anything changes
        self._pending.append(edit)
        self._registry = new
        self._posterior = None
        if self.autosave and self.paths is not None:
            try:
                self.save()
            except BaseException:
                self._pending.pop()
                self._registry = self._replay(self._base)
                self._posterior = None
                raise
        return self._registry

    def add(self, border: TaughtBorder) -> TaughtBorder:
        """Add a border; returns it with its registry id."""
        before = set(self._registry.ids())
        reg = self._edit(lambda r: r.add(border))
        return next(b for b in reversed(reg.borders) if b.id not in before)

    def remove(self, border_id: str) -> TaughtBorder:
        gone = self._registry.get(border_id)
        self._edit(lambda r: r.remove(border_id))
        return gone

    def undo(self) -> TaughtBorder:
        if not self._registry.borders:
            raise RegistryError("the registry holds no border to undo")
        last = self._registry.borders[-1]
        self._edit(lambda r: r.remove(last.id))
        return last

    def set_enabled(self, border_id: str, enabled: bool) -> TaughtBorder:
        self._edit(lambda r: r.updated(border_id, enabled=bool(enabled)))
        return self._registry.get(border_id)

    def relabel(self, border_id: str, label: str) -> TaughtBorder:
        self._edit(lambda r: r.updated(border_id, label=str(label)))
        return self._registry.get(border_id)

    def update(self, border_id: str, **changes: Any) -> TaughtBorder:
        """Change fields of one border in place, keeping its id and place in the list (e.g. a
        wall's ``width``, a zone's ``limit``); the kind's own checks apply, and a change the
        bundle cannot encode (a zone's unit mixed with the others') is refused at the save."""
        self._edit(lambda r: r.updated(border_id, **changes))
        return self._registry.get(border_id)

    def reanchor(self, new_prior: Path) -> None:
        """Keep the borders, but on a new prior of the same place (after re-mapping)."""
        new_prior = Path(new_prior).expanduser()
        grid = load_map(new_prior)
        if self.paths is not None:
            check_outputs(new_prior, {"argument --prior": self.paths.posterior})
        self.prior, self.prior_path = grid, new_prior
        self.prior_mode = read_map_yaml(new_prior).mode
        self._edit(lambda r: dataclasses.replace(r, prior=new_prior.resolve(), prior_identity=None))

    def annotate(self, **extra: Any) -> None:
        """Free keys recorded at the top of the registry (e.g. who taught it); saved with the next save."""
        self._edit(lambda r: dataclasses.replace(r, extra={**r.extra, **extra}))

    def set_prior(self, grid: OccupancyGrid) -> None:
        """A new prior grid for an in-memory workspace (e.g. a new map on the topic)."""
        self.prior = grid
        self._posterior = None

    def refresh(self) -> bool:
        """Reload the registry when another writer saved it (True); pending edits are replayed."""
        if self.paths is None or not self.paths.registry.exists():
            return False
        try:
            disk = load_registry(self.paths.registry)
        except VirtualBordersError:
            return False  # a half-seen file during another writer's rename: next time
        if disk.revision == self._base.revision:
            return False
        self._base = disk
        self._registry = self._replay(disk)
        self._posterior = None
        return True

    def _replay(self, base: Registry) -> Registry:
        reg = base
        for edit in self._pending:
            reg = edit(reg)
        return reg

    # ------------------------------------------------------------------ saving

    def save(self) -> tuple[Path, ...]:
        """Write the whole bundle as one transaction (see the module docstring). Returns the files."""
        paths = self.paths
        if paths is None:
            raise OutputError("save: this workspace has no output path (set one to save)")
        folders = {paths.posterior.parent, paths.keepout.parent}
        if any(isinstance(b, Zone) and b.enabled for b in self._registry.borders):
            folders.add(paths.speed.parent)
        for folder in folders:
            try:
                folder.mkdir(parents=True, exist_ok=True)  # only now: validation has passed
            except OSError as exc:
                raise OutputError(f"{folder}: cannot create the output folder ({exc.strerror or exc})") from None
        with exclusive_lock(paths.lock, self.lock_timeout_s):
            _roll_forward(paths.journal)
            if paths.registry.exists():
                disk = load_registry(paths.registry)
                if disk.revision != self._base.revision:
                    try:
                        merged = self._replay(disk)
                    except VirtualBordersError as exc:
                        self._base, self._pending = disk, []
                        self._registry, self._posterior = disk, None
                        raise RegistryError(
                            f"{paths.registry}: changed by another writer since it was read (revision "
                            f"{disk.revision}); reloaded it, and this change no longer applies: {exc}"
                        ) from None
                    self._base, self._registry, self._posterior = disk, merged, None
            files = self._encode(paths)
            write_transaction(files, paths.journal, self._stale_outputs(paths, files))
        self._base = self._registry = self._saved
        self._pending = []
        return tuple(f for f, _ in files)

    def rebuild(self) -> tuple[Path, ...]:
        """Rewrite every output from prior + registry (repairs what ``problems`` reported)."""
        self._posterior = None
        files = self.save()
        self.problems = ()
        return files

    def _encode(self, paths: BundlePaths) -> list[tuple[Path, bytes]]:
        files: list[tuple[Path, bytes]] = []
        prior_path = self.prior_path
        if prior_path is None:
            # The prior came over a topic: keep a copy, so the registry can always be rebuilt.
            prior_path = Path(self._registry.prior)
            if not prior_path.exists():
                files += list(encode_map(self.prior, prior_path))
        reg = self._registry
        posterior = reg.posterior(self.prior)
        files += self.encode_output("posterior", paths, posterior)
        files += self.encode_output("keepout", paths)
        has_zones = any(isinstance(b, Zone) and b.enabled for b in reg.borders)
        if has_zones:
            # Refused here (mixed % and m/s, a limit below the mask's step) before anything is written.
            files += self.encode_output("speed", paths)
        folder = paths.registry.resolve().parent
        outputs = {role: os.path.relpath(p.resolve(), folder) for role, p in paths.outputs(has_zones).items()}
        checksums = {os.path.relpath(Path(f).resolve(), folder): hashlib.sha256(d).hexdigest() for f, d in files}
        saved = dataclasses.replace(
            reg,
            prior=Path(prior_path).resolve(),
            prior_identity=prior_identity(self.prior),
            revision=self._base.revision + 1,
            outputs=outputs,
            extra={**reg.extra, "checksums": checksums},
            notes=(),
        )
        files.append((paths.registry, registry_to_json(saved, paths.registry).encode("utf-8")))
        self._saved = saved
        self._posterior = posterior
        return files

    def encode_output(
        self, role: str, paths: BundlePaths, posterior: OccupancyGrid | None = None
    ) -> list[tuple[Path, bytes]]:
        """The files of one output of the current registry, encoded but not written: ``posterior``
        (YAML + image, in the mode its values need), ``keepout`` (mask YAML + image + filter
        parameters) or ``speed`` (the speed filter mask + its parameters; ConfigError when no
        enabled zone exists). The save writes them; the web page offers them as downloads."""
        borders = self._registry.borders
        if role == "posterior":
            grid = posterior if posterior is not None else self.posterior
            return list(encode_map(grid, paths.posterior, mode=posterior_mode(self.prior_mode, borders)))
        if role == "keepout":
            files = list(encode_map(keepout_mask(self.prior, borders), paths.keepout, mode=MapMode.TRINARY))
            params = keepout_filter_params(paths.keepout.resolve(), frame_id=self.frame_id)
            files.append((paths.keepout_params, params.encode("utf-8")))
            return files
        if role == "speed":
            zones = speed_zones(self.prior, borders)
            if not zones:
                raise ConfigError("output role speed: no enabled speed zone, so there is no speed mask")
            mask, encoding = speed_mask(self.prior, zones)
            files = list(encode_map(mask, paths.speed, mode=MapMode.SCALE))
            sparams = speed_filter_params(paths.speed.resolve(), encoding, frame_id=self.frame_id)
            files.append((paths.speed_params, sparams.encode("utf-8")))
            return files
        raise ConfigError(f"output role: expected posterior, keepout or speed, got {role!r}")

    def _stale_outputs(self, paths: BundlePaths, files: list[tuple[Path, bytes]]) -> tuple[Path, ...]:
        """Speed mask files the previous save wrote that this one does not (no zone is left)."""
        sums = self._base.extra.get("checksums")
        if not isinstance(sums, dict):
            return ()
        folder = paths.registry.resolve().parent
        written = {Path(f).resolve() for f, _ in files}
        speed_files = {p.resolve() for p in (paths.speed, paths.speed_params)}
        speed_files |= {paths.speed.with_suffix(s).resolve() for s in (".pgm", ".png", ".bmp")}
        old = {(folder / rel).resolve() for rel in sums}
        return tuple(sorted((old & speed_files) - written))

    def _check_outputs(self) -> list[str]:
        """Outputs whose content is not what the registry last wrote (a kill, a hand edit)."""
        if self.paths is None:
            return []
        sums = self._base.extra.get("checksums")
        if not isinstance(sums, dict):
            return []
        folder = self.paths.registry.resolve().parent
        bad = []
        for rel, digest in sums.items():
            f = folder / rel
            try:
                ok = hashlib.sha256(f.read_bytes()).hexdigest() == digest
            except OSError:
                ok = False
            if not ok:
                bad.append(f"{f}: does not match the registry (missing or changed); "
                           "`vborders borders rebuild` repairs it")
        return bad


__all__ = [
    "LOCK_TIMEOUT_S",
    "BundlePaths",
    "Workspace",
    "exclusive_lock",
    "keepout_mask",
    "posterior_mode",
    "write_transaction",
]

