"""Bad input to ``vborders`` as a new user would give it: every case ends with exactly one line
``error: …`` naming the file, key or argument, exit code 2, and the files as they were. Ctrl-C
at any moment of start-up prints ``error: interrupted``, never a traceback."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from virtual_borders.cli import main
from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.io.mapfile import save_map

SQUARE = "0,0 0.6,0 0.6,0.4 0,0.4"


@pytest.fixture(autouse=True)
def _pixel_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    # main() puts --max-pixels into the environment (for worker processes); undo it per test.
    monkeypatch.setenv("VBORDERS_MAX_PIXELS", "100000000")


@pytest.fixture
def prior(tmp_path: Path) -> Path:
    data = np.zeros((30, 40), dtype=np.int8)
    data[0, :] = data[-1, :] = 100
    return save_map(OccupancyGrid(data, 0.05, Pose2D(-0.5, -0.25, 0.0)), tmp_path / "maps" / "lab.yaml")


def snapshot(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def one_line_error(argv: list[str], capsys: pytest.CaptureFixture[str], *names: str) -> str:
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse's own refusals exit from parse_args (one line, 2)
        rc = exc.code  # type: ignore[assignment]
    _, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert rc == 2, (rc, err)
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    for name in names:
        assert name in lines[0], (name, lines[0])
    assert len(lines[0]) < 400
    return lines[0]


def apply(prior: Path, out: Path, polygon: str, *extra: str) -> list[str]:
    return ["apply", str(prior), "--polygon", polygon, "-o", str(out), *(extra or ("--keep-off", "inside"))]


def write_map(folder: Path, image_name: str, image: bytes) -> Path:
    (folder / image_name).write_bytes(image)
    y = folder / "bad.yaml"
    y.write_text(
        f"image: {image_name}\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    return y


@pytest.mark.parametrize("command", ["info", "apply"])
def test_pgm_header_claiming_10_gigapixels(tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str) -> None:
    y = write_map(tmp_path, "huge.pgm", b"P5\n100000 100000\n255\n")
    before = snapshot(tmp_path)
    argv = ["info", str(y)] if command == "info" else apply(y, tmp_path / "out.yaml", SQUARE)
    one_line_error(argv, capsys, "huge.pgm", "100000 x 100000", "--max-pixels")
    assert snapshot(tmp_path) == before


def test_max_pixels_flag_before_or_after_the_command(prior: Path, capsys: pytest.CaptureFixture[str]) -> None:
    one_line_error(["--max-pixels", "100", "info", str(prior)], capsys, "at most 100 pixels")
    one_line_error(["info", "--max-pixels", "100", str(prior)], capsys, "at most 100 pixels")
    one_line_error(["borders", "list", "--max-pixels", "0", "--map", str(prior)], capsys, "--max-pixels")
    os.environ["VBORDERS_MAX_PIXELS"] = "100000000"
    assert main(["info", str(prior)]) == 0


def test_map_yaml_alias_bomb(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Six levels: 9⁶ values once expanded. Unchecked, the 'origin' message alone is megabytes
    # long (a bigger bomb hangs); here it is refused from the node graph before construction.
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 6)]
    y = tmp_path / "bomb.yaml"
    y.write_text(
        "\n".join(lines) + "\nimage: m.pgm\nresolution: 0.05\norigin: *a5\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    one_line_error(["info", str(y)], capsys, "bomb.yaml", "alias")


def test_symlink_loops_are_named(tmp_path: Path, prior: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.symlink_to(b)
    b.symlink_to(a)
    before = snapshot(tmp_path)
    for argv in (["info", str(a)], apply(a, tmp_path / "out.yaml", SQUARE), apply(prior, a, SQUARE)):
        line = one_line_error(argv, capsys, "symlink loop")
        assert "no such file" not in line
    reg = tmp_path / "post.borders.json"
    reg.symlink_to(reg)
    one_line_error(["borders", "list", "--map", str(tmp_path / "post.yaml")], capsys, "symlink loop")
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize(
    "polygon",
    ["1e308,0 1,1 1,0", "-1e308,0 1,1 1,0", "1e300,0 1,1 -1e300,0", "0,0 1e300,1e300 0,1"],
)
@pytest.mark.parametrize("side", [("--keep-off", "inside"), ("--keep-off", "outside"), ("--seed", "0.5,0.5")])
def test_huge_coordinates(
    tmp_path: Path, prior: Path, capsys: pytest.CaptureFixture[str], polygon: str, side: tuple[str, str]
) -> None:
    before = snapshot(tmp_path)
    with np.errstate(all="raise"):  # a numpy overflow warning would become an exception here
        one_line_error(apply(prior, tmp_path / "out.yaml", polygon, *side), capsys, "--polygon", "1e+06 m")
    assert snapshot(tmp_path) == before


def test_asymmetric_bow_tie_is_refused_naming_the_crossing(
    tmp_path: Path, prior: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    before = snapshot(tmp_path)
    line = one_line_error(apply(prior, tmp_path / "out.yaml", "0,0 1,1 1,0 0,1.5"), capsys, "--polygon")
    assert "self-intersecting" in line and "segments 0 and 2" in line and "(0.6, 0.6)" in line
    assert "m²" not in line
    assert snapshot(tmp_path) == before


def test_a_self_crossing_speed_zone_is_refused_naming_the_crossing(
    tmp_path: Path, prior: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A speed zone is an area like a keep-off polygon: a bow tie has no inside to slow in."""
    before = snapshot(tmp_path)
    argv = apply(prior, tmp_path / "out.yaml", "0,0 1,1 1,0 0,1.5", "--speed-limit", "50%")
    line = one_line_error(argv, capsys, "--polygon", "zone polygon")
    assert "self-intersecting" in line and "segments 0 and 2" in line
    assert snapshot(tmp_path) == before


def test_symmetric_bow_tie_is_not_called_zero_area(
    tmp_path: Path, prior: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    line = one_line_error(apply(prior, tmp_path / "out.yaml", "0,0 1,1 1,0 0,1"), capsys, "self-intersecting")
    assert "area" not in line


@pytest.mark.parametrize("seed", ["0.3,0", "0.3,0.01", "0,0", "0.6,0.2"])
def test_seed_on_the_border_line(tmp_path: Path, prior: Path, capsys: pytest.CaptureFixture[str], seed: str) -> None:
    before = snapshot(tmp_path)
    one_line_error(apply(prior, tmp_path / "out.yaml", SQUARE, "--seed", seed), capsys, "--seed", "half a cell")
    assert snapshot(tmp_path) == before
    # Half a cell (0.025 m) away is clear enough.
    assert main(apply(prior, tmp_path / "out.yaml", SQUARE, "--seed", "0.3,0.03")) == 0


@pytest.mark.parametrize("value", ["true", "1.5", "0", "101"])
def test_value_must_be_an_integer_in_range(
    tmp_path: Path, prior: Path, capsys: pytest.CaptureFixture[str], value: str
) -> None:
    one_line_error(
        apply(prior, tmp_path / "out.yaml", SQUARE, "--keep-off", "inside", "--value", value), capsys, "--value"
    )


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [({"meta": 5}, "meta: expected an object"), ({"value": True}, "value: expected an integer")],
)
def test_registry_entry_with_bad_meta_or_value(
    tmp_path: Path, prior: Path, capsys: pytest.CaptureFixture[str], edit: dict[str, object], fragment: str
) -> None:
    out = tmp_path / "post.yaml"
    assert main(apply(prior, out, SQUARE)) == 0
    reg = tmp_path / "post.borders.json"
    doc = json.loads(reg.read_text())
    doc["borders"][0].update(edit)
    reg.write_text(json.dumps(doc))
    before = snapshot(tmp_path)
    capsys.readouterr()
    for argv in (["borders", "list", "--map", str(out)], ["borders", "rebuild", "--map", str(out)]):
        line = one_line_error(argv, capsys, "borders[0]", fragment)
        assert "not iterable" not in line
    assert snapshot(tmp_path) == before


# ------------------------------------------------------------------------ real processes


def vborders() -> list[str]:
    script = Path(sys.executable).with_name("vborders")
    return [str(script)] if script.exists() else [sys.executable, "-m", "virtual_borders.cli"]


def test_corrupt_image_gives_only_our_line(tmp_path: Path, prior: Path) -> None:
    data = (prior.parent / "lab.pgm").read_bytes()
    y = write_map(tmp_path, "cut.pgm", data[: len(data) // 3])
    env = {k: v for k, v in os.environ.items() if k != "OPENCV_LOG_LEVEL"}
    r = subprocess.run([*vborders(), "info", str(y)], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("error: ") and "cut.pgm" in r.stderr, r.stderr


def before_our_code(err: str) -> bool:
    """A report of an interrupt that landed before the first line of this package ran: CPython's
    own initialisation ("Fatal Python error: init_…"), or the console script's import statement
    while the interpreter is still finding and compiling the package (no frame of ours)."""
    if err.startswith("Fatal Python error: init_"):
        return True
    frames = [ln for ln in err.splitlines() if ln.strip().startswith('File "')]
    return "Traceback" in err and not any("/virtual_borders/" in ln for ln in frames)


def test_ctrl_c_at_random_moments_of_start_up(tmp_path: Path, prior: Path) -> None:
    """20 runs, SIGINT at a random moment of the first ~0.6 s (imports, map loading, writing).
    Each run ends either before the signal (exit 0), or with the one line ``error: interrupted``
    and 130, or killed by SIGINT itself; none prints a traceback from our code. A signal that
    lands while the interpreter itself is still initialising (before it runs a line of ours)
    gets CPython's own report, which no program can prevent (``before_our_code``); those runs
    are let through."""
    rng = random.Random(11)
    outcomes = []
    for k in range(20):
        p = subprocess.Popen(
            [
                *vborders(),
                "apply",
                str(prior),
                "--polygon",
                SQUARE,
                "--keep-off",
                "inside",
                "-o",
                str(tmp_path / f"o{k}.yaml"),
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            # As from a terminal: a background job of a non-interactive shell ignores SIGINT.
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        )
        time.sleep(rng.uniform(0.02, 0.6))
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=120)
        outcomes.append(p.returncode)
        if before_our_code(err):
            continue
        assert "Traceback" not in err, err
        if p.returncode == 130:
            assert err == "error: interrupted\n", err
        else:
            assert p.returncode in (0, -signal.SIGINT), (p.returncode, err)
    assert any(rc != 0 for rc in outcomes)  # the signals did arrive
