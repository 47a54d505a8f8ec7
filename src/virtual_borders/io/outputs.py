"""Checks on output paths before anything is written: never the prior map, never each other."""

from __future__ import annotations

from pathlib import Path

from ..errors import ConfigError
from .mapfile import read_map_yaml
from .registry import same_file

_IMAGE_SUFFIXES = (".pgm", ".png", ".bmp")


def map_files(yaml_path: Path) -> list[Path]:
    """The files a map YAML path may stand for: itself and the images save_map may write beside it."""
    return [yaml_path, *(yaml_path.with_suffix(s) for s in _IMAGE_SUFFIXES)]


def check_outputs(prior_yaml: Path, outputs: dict[str, Path | None]) -> None:
    """Refuse outputs that would overwrite the prior (its YAML or image) or each other, or that
    cannot be created, before anything is written."""
    protected = [prior_yaml, read_map_yaml(prior_yaml).image]
    claimed: dict[Path, str] = {}
    for arg, path in outputs.items():
        if path is None:
            continue
        for f in map_files(path):
            if any(same_file(f, q) for q in protected):
                raise ConfigError(f"{arg}: {path} would overwrite the prior map ({f}); choose another name")
            key = f.resolve()
            if key in claimed and claimed[key] != arg:
                raise ConfigError(f"{arg}: {path} would overwrite the output of {claimed[key]} ({f})")
            claimed[key] = arg
        parent = path.resolve().parent
        while not parent.exists():
            parent = parent.parent
        if not parent.is_dir():
            raise ConfigError(f"{arg}: cannot create {path}: {parent} is not a folder")
