"""Atomic writes: the target is either the old file or the complete new one, never a mix or debris."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from virtual_borders.io import atomic
from virtual_borders.io.atomic import atomic_open, atomic_write_bytes, atomic_write_text


def listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_write_creates_the_file_and_its_folders(tmp_path: Path) -> None:
    target = tmp_path / "a" / "b" / "map.yaml"
    atomic_write_text(target, "image: map.pgm\nnaïve: ü\n")
    assert target.read_text(encoding="utf-8") == "image: map.pgm\nnaïve: ü\n"
    assert listing(target.parent) == ["map.yaml"]


def test_write_replaces_existing_content(tmp_path: Path) -> None:
    target = tmp_path / "x.bin"
    target.write_bytes(b"old content that is longer")
    atomic_write_bytes(target, b"new")
    assert target.read_bytes() == b"new"
    assert listing(tmp_path) == ["x.bin"]


def test_text_mode_open(tmp_path: Path) -> None:
    target = tmp_path / "t.txt"
    with atomic_open(target, "w") as fh:
        fh.write("line\n")
    assert target.read_text() == "line\n"


def test_nothing_is_visible_until_the_block_ends(tmp_path: Path) -> None:
    target = tmp_path / "x.txt"
    target.write_text("old")
    with atomic_open(target, "wb") as fh:
        fh.write(b"new")
        fh.flush()
        assert target.read_text() == "old"
    assert target.read_text() == "new"


def test_exception_while_writing_keeps_the_old_file_and_leaves_no_temp(tmp_path: Path) -> None:
    target = tmp_path / "x.txt"
    target.write_text("old")

    class BoomError(Exception):
        pass

    with pytest.raises(BoomError), atomic_open(target, "wb") as fh:
        fh.write(b"half")
        raise BoomError
    assert target.read_text() == "old"
    assert listing(tmp_path) == ["x.txt"]


def test_exception_for_a_new_file_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "new.txt"
    with pytest.raises(RuntimeError), atomic_open(target) as fh:
        fh.write(b"x")
        raise RuntimeError("stop")
    assert listing(tmp_path) == []


def test_failing_rename_keeps_the_old_file_and_leaves_no_temp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "x.txt"
    target.write_text("old")

    def failing_replace(src: str, dst: str) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "replace", failing_replace)
    with pytest.raises(OSError, match="No space"):
        atomic_write_text(target, "new")
    assert target.read_text() == "old"
    assert listing(tmp_path) == ["x.txt"]


def test_keyboard_interrupt_also_cleans_up(tmp_path: Path) -> None:
    target = tmp_path / "x.txt"
    with pytest.raises(KeyboardInterrupt), atomic_open(target) as fh:
        fh.write(b"x")
        raise KeyboardInterrupt
    assert listing(tmp_path) == []


def test_symlinked_target_is_replaced_not_followed(tmp_path: Path) -> None:
    # rename() replaces the link itself; the file it pointed to keeps its content.
    real = tmp_path / "real.txt"
    real.write_text("prior")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    atomic_write_text(link, "new")
    assert real.read_text() == "prior"
    assert link.read_text() == "new"
    assert not link.is_symlink()


def test_written_files_get_the_usual_permissions(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        target = tmp_path / "map.yaml"
        atomic_write_text(target, "x")
        plain = tmp_path / "plain.yaml"
        plain.write_text("x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(target.stat().st_mode) == stat.S_IMODE(plain.stat().st_mode) == 0o644
