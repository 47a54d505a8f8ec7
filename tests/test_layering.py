"""The layer order, checked with ``ast`` over every module of src/: an inner layer never imports an
outer one, not even under TYPE_CHECKING or inside a function."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "virtual_borders"

# Inner to outer; a module may import its own layer and any layer before it. Front ends share a
# rank: none of them may import another. Top-level modules (errors, checks) are importable by all.
LAYERS: dict[str, int] = {
    "core": 0,
    "teaching": 1,
    "interfaces": 2,
    "io": 3,
    "sim": 4,
    "evaluation": 5,
    "app": 6,
    "ros": 7,
    "ros2": 7,
    "web": 7,
    "cli": 8,
}
SHARED = {"errors", "checks"}
# The package's own __init__ is the public facade: it may re-export from every layer.
FACADE = {"__init__", "__main__"}


def _layer_of(module: str) -> str | None:
    parts = module.split(".")
    if parts[0] != "virtual_borders" or len(parts) < 2:
        return None
    return parts[1]


def _imports(path: Path) -> list[tuple[int, str]]:
    rel = path.relative_to(SRC.parent).with_suffix("")
    package = list(rel.parts[:-1])
    found: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                name = ".".join([*base, node.module] if node.module else base)
            else:
                name = node.module or ""
            found.append((node.lineno, name))
            # `from .. import sim` names a layer in the alias, not in the module.
            if node.module is None or _layer_of(name) is None:
                found += [(node.lineno, f"{name}.{a.name}") for a in node.names]
    return found


def _violations() -> list[str]:
    bad = []
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC)
        own = rel.parts[0] if len(rel.parts) > 1 else rel.stem
        if own in FACADE and len(rel.parts) == 1:
            continue
        if own in SHARED and len(rel.parts) == 1:
            rank = -1  # top-level helpers may import only other shared modules
        else:
            assert own in LAYERS, f"{rel}: a package that is not in the layer order {list(LAYERS)}"
            rank = LAYERS[own]
        for line, name in _imports(path):
            layer = _layer_of(name)
            if layer is None or layer in SHARED or layer == own:
                continue
            if layer not in LAYERS:
                continue
            if LAYERS[layer] > rank or (LAYERS[layer] == rank and layer != own):
                bad.append(f"{rel}:{line} ({own}) imports {name} ({layer})")
    return bad


def test_no_import_runs_outwards() -> None:
    assert _violations() == []


def test_the_checker_sees_a_violation(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # A core module importing the simulator, hidden under TYPE_CHECKING, must be caught.
    fake = tmp_path / "virtual_borders"
    (fake / "core").mkdir(parents=True)
    (fake / "core" / "bad.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from ..sim.world import World\n"
    )
    (fake / "web").mkdir()
    (fake / "web" / "x.py").write_text("def f():\n    from virtual_borders.ros import node\n")
    monkeypatch.setattr(__import__(__name__), "SRC", fake)
    assert _violations() == [
        "core/bad.py:3 (core) imports virtual_borders.sim.world (sim)",
        "web/x.py:2 (web) imports virtual_borders.ros (ros)",
    ]
