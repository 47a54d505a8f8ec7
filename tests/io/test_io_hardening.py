"""Input limits and clear refusals of the readers: YAML size and alias limits, map images checked
from their header before decoding, symlink loops named, OpenCV's own log lines kept quiet,
CameraInfo dumps without K, registry entries with a bad ``meta`` or ``value``."""

from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

from virtual_borders.errors import CalibrationError, ConfigError, MapFileError, RegistryError
from virtual_borders.io import yamlio
from virtual_borders.io.calibration import load_camera_info
from virtual_borders.io.mapfile import (
    DEFAULT_MAX_PIXELS,
    MAX_PIXELS_ENV,
    image_header_size,
    load_map,
    read_map_yaml,
)
from virtual_borders.io.registry import load_registry, same_file
from virtual_borders.io.yamlio import load_yaml_bytes, load_yaml_file

MAP_YAML = (
    "image: {image}\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
)


def alias_bomb(levels: int = 9, width: int = 9) -> str:
    lines = ['l0: &l0 ["lol"' + ', "lol"' * (width - 1) + "]"]
    for i in range(1, levels):
        lines.append(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * width) + "]")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------ YAML


def test_alias_bomb_is_refused_with_a_short_message(tmp_path: Path) -> None:
    p = tmp_path / "bomb.yaml"
    p.write_text(alias_bomb())
    with pytest.raises(ConfigError) as info:
        load_yaml_file(p)
    msg = str(info.value)
    assert str(p) in msg and "alias" in msg
    assert len(msg) < 300 and "\n" not in msg


def test_wide_alias_fan_out_within_the_depth_is_refused_by_size() -> None:
    # Two levels of aliases only, but 1000 x 1000 x 2 values once expanded.
    text = "a: &a [" + ", ".join(["1"] * 1000) + "]\nb: &b [" + ", ".join(["*a"] * 1000) + "]\nc: [*b, *b]\n"
    with pytest.raises(ConfigError, match="at most 1000000 values"):
        load_yaml_bytes(text, "fan.yaml")


def test_ordinary_anchors_and_merge_keys_still_load() -> None:
    text = "defaults: &d {speed: 0.3, rate: 10}\nrobot: {<<: *d, speed: 0.5}\nother: *d\n"
    assert load_yaml_bytes(text, "x.yaml") == {
        "defaults": {"speed": 0.3, "rate": 10},
        "robot": {"speed": 0.5, "rate": 10},
        "other": {"speed": 0.3, "rate": 10},
    }


def test_recursive_alias_is_refused() -> None:
    with pytest.raises(ConfigError, match="recursive aliases"):
        load_yaml_bytes("&a [1, *a]\n", "rec.yaml")


def test_yaml_size_limit(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(yamlio, "MAX_YAML_BYTES", 100)
    p = tmp_path / "big.yaml"
    p.write_text("a: " + "x" * 200 + "\n")
    with pytest.raises(ConfigError, match="at most 100 bytes"):
        load_yaml_file(p)


def test_a_huge_bad_value_is_shown_shortened(tmp_path: Path) -> None:
    # Message length is bounded whatever the value: no 226 MB error line.
    (tmp_path / "m.pgm").write_bytes(b"P5\n1 1\n255\n\x00")
    y = tmp_path / "m.yaml"
    y.write_text(MAP_YAML.format(image="m.pgm").replace("resolution: 0.05", "resolution: '" + "9" * 100_000 + "'"))
    with pytest.raises(MapFileError) as info:
        read_map_yaml(y)
    assert "'resolution'" in str(info.value) and len(str(info.value)) < 400


def test_map_yaml_alias_bomb_is_a_map_file_error(tmp_path: Path) -> None:
    y = tmp_path / "m.yaml"
    y.write_text(MAP_YAML.format(image="m.pgm") + alias_bomb())
    with pytest.raises(MapFileError, match="alias"):
        read_map_yaml(y)


# ------------------------------------------------------------------------------ map images


def png_header(width: int, height: int) -> bytes:
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    chunk = struct.pack(">I", 13) + b"IHDR" + ihdr + struct.pack(">I", zlib.crc32(b"IHDR" + ihdr))
    return b"\x89PNG\r\n\x1a\n" + chunk


def bmp_header(width: int, height: int) -> bytes:
    return b"BM" + b"\x00" * 12 + struct.pack("<Iii", 40, width, height) + b"\x00" * 28


@pytest.mark.parametrize(
    ("name", "data"),
    [
        ("huge.pgm", b"P5\n100000 100000\n255\n"),
        ("huge-comment.pgm", b"P5\n# a comment\n100000\n100000\n255\n"),
        ("huge.png", png_header(100_000, 100_000)),
        ("huge.bmp", bmp_header(100_000, -100_000)),
    ],
)
def test_image_claiming_too_many_pixels_is_refused_before_decoding(tmp_path: Path, name: str, data: bytes) -> None:
    (tmp_path / name).write_bytes(data)
    y = tmp_path / "m.yaml"
    y.write_text(MAP_YAML.format(image=name))
    with pytest.raises(MapFileError) as info:
        load_map(y)
    msg = str(info.value)
    assert "100000 x 100000" in msg and f"at most {DEFAULT_MAX_PIXELS} pixels" in msg and "--max-pixels" in msg


def test_header_sizes_of_real_images(tmp_path: Path) -> None:
    import cv2

    img = np.zeros((7, 11), dtype=np.uint8)
    for ext in (".pgm", ".png", ".bmp"):
        ok, buf = cv2.imencode(ext, img)
        assert ok
        assert image_header_size(buf.tobytes()[:512]) == (11, 7), ext
    assert image_header_size(b"GIF89a") is None


def test_pixel_limit_can_be_raised_and_lowered(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "m.pgm").write_bytes(b"P5\n4 3\n255\n" + bytes(12))
    y = tmp_path / "m.yaml"
    y.write_text(MAP_YAML.format(image="m.pgm"))
    monkeypatch.setenv(MAX_PIXELS_ENV, "11")
    with pytest.raises(MapFileError, match="at most 11 pixels"):
        load_map(y)
    monkeypatch.setenv(MAX_PIXELS_ENV, "12")
    assert load_map(y).shape == (3, 4)
    monkeypatch.setenv(MAX_PIXELS_ENV, "lots")
    with pytest.raises(MapFileError, match=MAX_PIXELS_ENV):
        load_map(y)


def test_corrupt_image_prints_no_opencv_log_line(tmp_path: Path) -> None:
    # OpenCV logs "[ERROR:0@…] … imdecode_" to the process's stderr (C level, so run a child).
    import cv2

    _, buf = cv2.imencode(".pgm", np.zeros((40, 40), dtype=np.uint8))
    (tmp_path / "m.pgm").write_bytes(buf.tobytes()[:60])
    y = tmp_path / "m.yaml"
    y.write_text(MAP_YAML.format(image="m.pgm"))
    code = (
        "import sys\nfrom virtual_borders.io.mapfile import load_map\n"
        "try:\n    load_map(sys.argv[1])\nexcept Exception as e:\n    print(type(e).__name__)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "OPENCV_LOG_LEVEL"}
    r = subprocess.run([sys.executable, "-c", code, str(y)], capture_output=True, text=True, env=env, timeout=120)
    assert r.stdout.strip() == "MapFileError"
    assert "[ERROR" not in r.stderr and "imdecode" not in r.stderr, r.stderr


# ---------------------------------------------------------------------------- symlink loops


@pytest.fixture
def loop(tmp_path: Path) -> Path:
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.symlink_to(b)
    b.symlink_to(a)
    return a


def test_symlink_loop_map_yaml_says_symlink_loop(loop: Path) -> None:
    with pytest.raises(MapFileError, match="symlink loop"):
        read_map_yaml(loop)


def test_symlink_loop_image_says_symlink_loop(tmp_path: Path, loop: Path) -> None:
    y = tmp_path / "m.yaml"
    y.write_text(MAP_YAML.format(image=loop.name))
    with pytest.raises(MapFileError, match="symlink loop") as info:
        load_map(y)
    assert "no such file" not in str(info.value)


def test_symlink_loop_calibration_registry_and_paths(loop: Path) -> None:
    with pytest.raises(CalibrationError, match="symlink loop"):
        load_camera_info(loop)
    with pytest.raises(RegistryError, match="symlink loop"):
        load_registry(loop)
    with pytest.raises(ConfigError, match="symlink loop"):
        same_file(loop, loop.with_name("other.yaml"))


# ------------------------------------------------------------------------------ calibration


def test_camera_info_dump_without_k_names_k(tmp_path: Path) -> None:
    p = tmp_path / "info.yaml"
    p.write_text(
        "width: 640\nheight: 480\ndistortion_model: plumb_bob\nD: [0, 0, 0, 0, 0]\n"
        "P: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]\n"
    )
    with pytest.raises(CalibrationError, match="missing key 'K'") as info:
        load_camera_info(p)
    assert "image_width" not in str(info.value)
    # ROS 2 spells it lower-case: the message still names K.
    p.write_text("width: 640\nheight: 480\nd: [0, 0, 0, 0, 0]\n")
    with pytest.raises(CalibrationError, match="missing key 'K'"):
        load_camera_info(p)


def test_camera_info_value_true_is_not_an_integer(tmp_path: Path) -> None:
    p = tmp_path / "info.yaml"
    p.write_text("width: true\nheight: 480\nK: [500, 0, 320, 0, 500, 240, 0, 0, 1]\nD: []\n")
    with pytest.raises(CalibrationError, match="'width': expected an integer >= 1, got True"):
        load_camera_info(p)


# -------------------------------------------------------------------------------- registry


def registry_doc(**border: object) -> dict[str, object]:
    b = {"id": "b1", "polygon": [[0, 0], [1, 0], [1, 1], [0, 1]], "seed": [0.5, 0.5], "value": 100, "meta": {}}
    b.update(border)
    return {"format": "virtual-borders/registry", "version": 1, "prior": "lab.yaml", "borders": [b]}


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        ({"meta": 5}, "meta: expected an object"),
        ({"meta": [1, 2]}, "meta: expected an object"),
        ({"value": True}, "value: expected an integer in 1..100, got True"),
        ({"value": 50.0}, "value: expected an integer in 1..100"),
        ({"polygon": [[1e308, 0], [1, 1], [1, 0]]}, "within ±1e+06 m"),
        ({"seed": [1e300, 0]}, "seed: expected coordinates within"),
    ],
)
def test_bad_registry_entries_are_one_line(tmp_path: Path, edit: dict[str, object], fragment: str) -> None:
    p = tmp_path / "out.borders.json"
    p.write_text(json.dumps(registry_doc(**edit)))
    with pytest.raises(RegistryError) as info:
        load_registry(p)
    msg = str(info.value)
    assert fragment in msg and "borders[0]" in msg and "\n" not in msg
    assert "not iterable" not in msg
