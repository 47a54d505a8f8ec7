"""Every command that writes a folder refuses an --out that cannot be one, before doing any work."""

from __future__ import annotations

from pathlib import Path

import pytest

from virtual_borders.cli import main
from virtual_borders.errors import RegistryError
from virtual_borders.io.registry import Registry, save_registry
from virtual_borders.sim.scenario import demo_scenario_path


@pytest.mark.parametrize(
    "argv",
    [
        ["markers", "make", "--out", "{file}"],
        ["demo", "--out", "{file}"],
        ["simulate", "{scenario}", "--out", "{file}"],
        ["evaluate", "--quick", "--out", "{file}"],
        ["dataset", "{file}"],
    ],
    ids=["markers", "demo", "simulate", "evaluate", "dataset"],
)
def test_out_that_is_a_file_is_a_one_line_error(
    argv: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    args = [a.format(file=blocker, scenario=demo_scenario_path()) for a in argv]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and str(blocker) in err[0]
    assert blocker.read_text() == "x"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_registry_that_cannot_be_written_is_a_registry_error(tmp_path: Path) -> None:
    target = tmp_path / "out.borders.json"
    target.mkdir()
    with pytest.raises(RegistryError, match="cannot write"):
        save_registry(Registry(prior=tmp_path / "prior.yaml"), target)
