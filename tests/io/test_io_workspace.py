"""The taught-map workspace: one bundle, one transaction, one lock, registry last."""

from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from virtual_borders.core.border import Border, KeepOffSide
from virtual_borders.core.fusion import apply_borders
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.errors import OutputError, RegistryError
from virtual_borders.io import workspace as wsmod
from virtual_borders.io.mapfile import load_map, save_map
from virtual_borders.io.registry import load_registry
from virtual_borders.io.workspace import BundlePaths, Workspace, exclusive_lock

SQUARE = np.array([[0.2, 0.2], [0.8, 0.2], [0.8, 0.6], [0.2, 0.6]])
OTHER = np.array([[1.2, 0.2], [1.6, 0.2], [1.6, 0.6], [1.2, 0.6]])


def make_prior() -> OccupancyGrid:
    data = np.zeros((20, 40), dtype=np.int8)
    data[0, :] = 100
    data[:, 39] = -1
    return OccupancyGrid(data, 0.05)


@pytest.fixture
def prior_yaml(tmp_path: Path) -> Path:
    return save_map(make_prior(), tmp_path / "maps" / "lab.yaml")


def border(poly: np.ndarray = SQUARE, value: int = 100) -> Border:
    return Border.with_side(poly, KeepOffSide.INSIDE, value=value, source="test")


def snapshot(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def assert_consistent(posterior_yaml: Path) -> None:
    """posterior and mask on disk are exactly prior + registry."""
    reg = load_registry(posterior_yaml.with_name(posterior_yaml.stem + ".borders.json"))
    prior = load_map(reg.prior)
    assert load_map(posterior_yaml) == apply_borders(prior, reg.borders)
    mask = load_map(posterior_yaml.with_name(posterior_yaml.stem + "_keepout.yaml"))
    assert mask == wsmod.keepout_mask(prior, reg.borders)


def test_add_writes_the_whole_bundle_registry_last(prior_yaml: Path, tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "out" / "post.yaml"
    ws = Workspace.open(prior_yaml, out)
    order: list[str] = []
    real = os.replace
    monkeypatch.setattr(wsmod.os, "replace", lambda a, b: (order.append(Path(b).name), real(a, b))[1])
    added = ws.add(border())
    assert added.id == "b1"
    assert order[-1] == "post.borders.json"
    assert set(order) == {"post.pgm", "post.yaml", "post_keepout.pgm", "post_keepout.yaml",
                          "post_keepout_params.yaml", "post.borders.json"}
    assert_consistent(out)
    reg = load_registry(out.with_name("post.borders.json"))
    assert reg.revision == 1
    assert reg.prior_identity is not None and reg.prior_identity["width"] == 40
    assert reg.outputs == {"posterior": "post.yaml", "keepout_mask": "post_keepout.yaml",
                           "keepout_params": "post_keepout_params.yaml"}
    assert not any(p.name.endswith(".vbtmp") or p.name.endswith(".txn") for p in out.parent.iterdir())


def test_low_values_survive_a_trinary_prior(prior_yaml: Path, tmp_path: Path) -> None:
    # A value of 50 saved in the prior's trinary mode would reload as unknown.
    out = tmp_path / "post.yaml"
    Workspace.open(prior_yaml, out).add(border(value=50))
    post = load_map(out)
    assert set(np.unique(post.data).tolist()) >= {50}
    assert_consistent(out)


def test_a_kill_between_renames_rolls_forward_on_open(prior_yaml: Path, tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "post.yaml"
    ws = Workspace.open(prior_yaml, out)
    ws.add(border())
    real = os.replace
    calls = {"n": 0}

    def dies_after_two(a: str, b: str) -> None:
        calls["n"] += 1
        if calls["n"] > 2:
            raise KeyboardInterrupt  # stands for SIGKILL: nothing after this point runs
        real(a, b)

    monkeypatch.setattr(wsmod.os, "replace", dies_after_two)
    with pytest.raises(KeyboardInterrupt):
        ws.add(border(OTHER))
    monkeypatch.setattr(wsmod.os, "replace", real)
    # Mixed on disk: the new posterior image, the old registry; the journal says how to finish.
    assert (tmp_path / ".post.borders.json.txn").exists()
    again = Workspace.open(out, None)
    assert [b.id for b in again.borders] == ["b1", "b2"]
    assert again.problems == ()
    assert not (tmp_path / ".post.borders.json.txn").exists()
    assert_consistent(out)


def test_a_kill_before_the_journal_leaves_the_old_bundle(prior_yaml: Path, tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "post.yaml"
    ws = Workspace.open(prior_yaml, out)
    ws.add(border())
    before = snapshot(tmp_path)
    real_open = os.open

    def dies_at_journal(path: str, *args: object) -> int:
        if str(path).endswith(".txn"):
            raise KeyboardInterrupt
        return real_open(path, *args)  # type: ignore[arg-type]

    monkeypatch.setattr(wsmod.os, "open", dies_at_journal)
    with pytest.raises(KeyboardInterrupt):
        ws.add(border(OTHER))
    monkeypatch.setattr(wsmod.os, "open", real_open)
    assert snapshot(tmp_path) == before  # temporary files were removed, nothing renamed
    assert [b.id for b in Workspace.open(out, None).borders] == ["b1"]


def test_a_full_disk_changes_nothing(prior_yaml: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "post.yaml"
    ws = Workspace.open(prior_yaml, out)
    ws.add(border())
    before = snapshot(tmp_path)
    real_write = os.write
    calls = {"n": 0}

    def fills_up(fd: int, data: bytes) -> int:
        calls["n"] += 1
        if calls["n"] == 4:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_write(fd, data)

    monkeypatch.setattr(wsmod.os, "write", fills_up)
    with pytest.raises(OutputError, match="No space left"):
        ws.add(border(OTHER))
    assert snapshot(tmp_path) == before
    assert [b.id for b in ws.borders] == ["b1"]  # the failed edit is not kept either


def test_a_folder_in_the_way_changes_nothing(prior_yaml: Path, tmp_path: Path) -> None:
    out = tmp_path / "post.yaml"
    Workspace.open(prior_yaml, out).add(border())
    (tmp_path / "post_keepout.pgm").unlink()
    (tmp_path / "post_keepout.pgm").mkdir()
    before = snapshot(tmp_path)
    with pytest.raises(OutputError, match="directory"):
        Workspace.open(out, None).add(border(OTHER))
    assert snapshot(tmp_path) == before


def test_a_changed_prior_is_refused_and_reanchor_moves_the_borders(prior_yaml: Path, tmp_path: Path) -> None:
    out = tmp_path / "post.yaml"
    Workspace.open(prior_yaml, out).add(border())
    changed = make_prior().data.copy()
    changed[5, 5] = 100
    save_map(OccupancyGrid(changed, 0.05), prior_yaml)
    with pytest.raises(RegistryError, match=r"changed since the borders were taught.*reanchor"):
        Workspace.open(out, None)
    new_prior = save_map(OccupancyGrid(changed, 0.05), tmp_path / "maps" / "lab2.yaml")
    # Re-anchoring is the person's choice: it needs the registry without the identity check.
    reg_path = tmp_path / "post.borders.json"
    doc = json.loads(reg_path.read_text())
    doc.pop("prior_identity")
    reg_path.write_text(json.dumps(doc))
    ws = Workspace.open(out, None)
    ws.reanchor(new_prior)
    reg = load_registry(reg_path)
    assert reg.prior == new_prior.resolve()
    assert Workspace.open(out, None).borders[0].id == "b1"
    assert_consistent(out)


def test_an_in_memory_writer_replays_its_edit_onto_a_newer_registry(prior_yaml: Path, tmp_path: Path) -> None:
    out = tmp_path / "post.yaml"
    Workspace.open(prior_yaml, out).add(border())
    node = Workspace.in_memory(load_map(prior_yaml), out, prior_path=prior_yaml, resume=True)
    node.add(border(OTHER))  # kept in memory (no autosave)
    cli = Workspace.open(out, None)
    cli.remove("b1")  # meanwhile, another writer removes b1 and saves
    node.save()
    reg = load_registry(tmp_path / "post.borders.json")
    assert [b.id for b in reg.borders] == ["b2"]  # the CLI's removal is not overwritten
    assert_consistent(out)


def test_an_edit_that_no_longer_applies_is_refused_with_one_line(prior_yaml: Path, tmp_path: Path) -> None:
    out = tmp_path / "post.yaml"
    Workspace.open(prior_yaml, out).add(border())
    node = Workspace.in_memory(load_map(prior_yaml), out, prior_path=prior_yaml, resume=True)
    node.remove("b1")
    Workspace.open(out, None).remove("b1")
    with pytest.raises(RegistryError, match="changed by another writer") as info:
        node.save()
    assert "\n" not in str(info.value)
    assert node.borders == ()


def test_a_second_writer_waits_then_names_the_holder(prior_yaml: Path, tmp_path: Path) -> None:
    out = tmp_path / "post.yaml"
    Workspace.open(prior_yaml, out).add(border())
    paths = BundlePaths.for_posterior(out)
    code = (
        "import sys; from pathlib import Path; from virtual_borders.io.workspace import Workspace\n"
        "from virtual_borders.errors import OutputError\n"
        "ws = Workspace.open(Path(sys.argv[1]), None, lock_timeout_s=0.3)\n"
        "try:\n    ws.undo()\nexcept OutputError as e:\n    print(e); sys.exit(3)\n"
    )
    with exclusive_lock(paths.lock):
        proc = subprocess.run([sys.executable, "-c", code, str(out)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 3, proc.stderr
    assert f"pid {os.getpid()}" in proc.stdout
    assert [b.id for b in Workspace.open(out, None).borders] == ["b1"]


def test_concurrent_cli_writers_lose_nothing(prior_yaml: Path, tmp_path: Path) -> None:
    out = tmp_path / "post.yaml"
    polys = [f"{0.1 + 0.2 * i},0.2 {0.25 + 0.2 * i},0.2 {0.25 + 0.2 * i},0.5 {0.1 + 0.2 * i},0.5" for i in range(6)]
    procs = [
        subprocess.Popen(
            [sys.executable, "-m", "virtual_borders.cli", "apply", str(prior_yaml), "--polygon", p,
             "--keep-off", "inside", "-o", str(out)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        )
        for p in polys
    ]
    for p in procs:
        assert p.wait(timeout=120) == 0, p.stderr.read() if p.stderr else ""
    reg = load_registry(tmp_path / "post.borders.json")
    assert len(reg.borders) == 6
    assert len(set(reg.ids())) == 6
    assert_consistent(out)


def test_a_format_1_registry_still_loads_and_is_migrated(tmp_path: Path, prior_yaml: Path) -> None:
    # Written by the first release (format 1: no kind, enabled, revision or prior identity).
    out = tmp_path / "post.yaml"
    save_map(apply_borders(make_prior(), [border()]), out)
    v1 = {
        "format": "virtual-borders/registry", "version": 1, "frame_id": "map",
        "prior": os.path.relpath(prior_yaml, tmp_path), "next_id": 2,
        "borders": [{"id": "b1", "side": "inside", "value": 100, "seed": [0.5, 0.4],
                     "polygon": SQUARE.tolist(), "created": 1765522800.0,
                     "created_utc": "2025-12-12T07:00:00Z", "source": "cli", "meta": {}}],
    }
    (tmp_path / "post.borders.json").write_text(json.dumps(v1))
    ws = Workspace.open(out, None)
    assert any("format 1 read and migrated to 2" in n for n in ws.notes)
    assert ws.borders[0].kind == "polygon" and ws.borders[0].enabled
    ws.set_enabled("b1", False)
    doc = json.loads((tmp_path / "post.borders.json").read_text())
    assert doc["version"] == 2 and doc["borders"][0]["enabled"] is False and "prior_identity" in doc
    assert load_map(out) == make_prior()  # a disabled border keeps nothing off
    assert_consistent(out)


def test_leftover_temporary_files_are_removed_on_open(prior_yaml: Path, tmp_path: Path) -> None:
    out = tmp_path / "post.yaml"
    Workspace.open(prior_yaml, out).add(border())
    debris = tmp_path / ".post.pgm.12345.vbtmp"
    debris.write_bytes(b"half")
    Workspace.open(out, None)
    assert not debris.exists()


def test_a_hand_edited_output_is_reported_and_rebuilt(prior_yaml: Path, tmp_path: Path) -> None:
    out = tmp_path / "post.yaml"
    Workspace.open(prior_yaml, out).add(border())
    save_map(make_prior(), tmp_path / "post_keepout.yaml")  # someone overwrote the mask
    ws = Workspace.open(out, None)
    assert any("post_keepout" in p for p in ws.problems)
    ws.rebuild()
    assert Workspace.open(out, None).problems == ()
    assert_consistent(out)
