"""Helpers of the ROS 2 tests (imported by name: pytest puts this folder on sys.path)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any


def vborders_argv() -> list[str]:
    """How to run the CLI with this interpreter."""
    return [sys.executable, "-m", "virtual_borders.cli"]


def scenario_file(tmp: Path, doc: dict[str, Any]) -> Path:
    import yaml

    path = tmp / f"{doc['name']}.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return path
