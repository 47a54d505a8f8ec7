"""The validation module: check_* return the clean value or raise naming the key; the builder
turns a mapping into a config dataclass; MarkerConfig is built and checked without OpenCV."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
import pytest

from virtual_borders import checks
from virtual_borders.checks import (
    build_dataclass,
    check_bool,
    check_enum,
    check_int,
    check_mapping,
    check_number,
    check_one_of,
    check_points,
    check_positive,
    show,
)
from virtual_borders.errors import ConfigError, MapFileError


def test_numbers() -> None:
    assert check_number(3, "f.yaml", "a") == 3.0 and isinstance(check_number(3, "f.yaml", "a"), float)
    assert check_positive(0.5, "f.yaml", "a") == 0.5
    for bad in (True, "1", None, float("nan"), float("inf"), 10**400, [1]):
        with pytest.raises(ConfigError, match=r"^f\.yaml: key 'a': expected a finite number"):
            check_number(bad, "f.yaml", "a")
    with pytest.raises(ConfigError, match="> 0, got 0"):
        check_positive(0, "f.yaml", "a")
    with pytest.raises(ConfigError, match=r">= 0 and <= 1, got 1\.5"):
        check_number(1.5, "f.yaml", "a", minimum=0, maximum=1)
    with pytest.raises(MapFileError):
        check_number("x", "f.yaml", "a", error=MapFileError)


def test_integers_refuse_bools_and_floats() -> None:
    assert check_int(np.int64(4), "f", "n") == 4
    for bad in (True, False, 1.0, "1", np.bool_(True)):
        with pytest.raises(ConfigError, match="key 'n': expected an integer"):
            check_int(bad, "f", "n")
    with pytest.raises(ConfigError, match=r"an integer in 1\.\.100, got 0"):
        check_int(0, "f", "n", minimum=1, maximum=100)
    assert check_bool(True, "f", "b") is True
    with pytest.raises(ConfigError, match="true or false, got 1"):
        check_bool(1, "f", "b")


class Colour(Enum):
    RED = "red"
    BLUE = "blue"


def test_enums_and_choices() -> None:
    assert check_enum(Colour, "RED", "f", "c") is Colour.RED
    assert check_enum(Colour, "blue", "f", "c") is Colour.BLUE
    with pytest.raises(ConfigError, match="expected one of red, blue, got 'green'"):
        check_enum(Colour, "green", "f", "c")
    assert check_one_of("Scale", ("trinary", "scale"), "f", "mode") == "scale"
    with pytest.raises(ConfigError, match="one of trinary, scale"):
        check_one_of(3, ("trinary", "scale"), "f", "mode")


def test_points_are_finite_and_in_range() -> None:
    assert check_points([[0, 1], [2, 3]], "f", "p").tolist() == [[0.0, 1.0], [2.0, 3.0]]
    with pytest.raises(ConfigError, match=r"key 'p\[1\]\[0\]': expected a finite number >= -1e\+06"):
        check_points([[0, 1], [1e300, 3]], "f", "p")
    with pytest.raises(ConfigError, match="at least 3"):
        check_points([[0, 1]], "f", "p", min_points=3)


def test_mapping_lists_known_keys_and_hints() -> None:
    with pytest.raises(ConfigError) as info:
        check_mapping({"sped": 1}, "f.yaml", "robot", known=("speed", "rate"))
    assert (
        str(info.value)
        == "f.yaml: unknown key 'robot.sped' (did you mean 'robot.speed'?); expected one of: speed, rate"
    )
    with pytest.raises(ConfigError, match=r"key 'robot\.rate': expected a value, got no such key"):
        check_mapping({}, "f.yaml", "robot", known=("speed", "rate"), required=("rate",))
    with pytest.raises(ConfigError, match="expected a mapping, got 5"):
        check_mapping(5, "f.yaml", "robot")


def test_show_bounds_message_length() -> None:
    assert len(show("x" * 10**6)) <= 100
    nested: list[object] = ["lol"] * 9
    for _ in range(8):
        nested = [nested] * 9
    assert len(show(nested)) <= 100


@dataclass(frozen=True)
class Inner:
    gain: float = 1.0


@dataclass(frozen=True)
class Config:
    rate: int
    name: str = "x"
    enabled: bool = True
    colour: Colour = Colour.RED
    limits: tuple[float, ...] = (1.0,)
    inner: Inner = field(default_factory=Inner)
    limit: float | None = None

    def __post_init__(self) -> None:
        if self.rate < 1:
            raise ConfigError(f"rate: expected >= 1, got {self.rate}")


def test_builder_converts_checks_and_prefixes() -> None:
    c = build_dataclass(Config, {"rate": 5, "colour": "blue", "limits": [1, 2], "inner": {"gain": 2}}, "s.yaml", "cfg")
    assert c == Config(rate=5, colour=Colour.BLUE, limits=(1.0, 2.0), inner=Inner(2.0))
    assert build_dataclass(Config, {"rate": 1, "limit": None}, "s.yaml", "cfg").limit is None
    cases = [
        ({}, "key 'cfg.rate': expected a value, got no such key"),
        ({"rate": True}, "key 'cfg.rate': expected an integer, got True"),
        ({"rate": 1, "enabled": "yes"}, "key 'cfg.enabled': expected true or false"),
        ({"rate": 1, "inner": {"gain": "hi"}}, "key 'cfg.inner.gain': expected a finite number"),
        ({"rate": 1, "limits": [1, "a"]}, r"key 'cfg.limits\[1\]'"),
        ({"rate": 1, "rat": 2}, "unknown key 'cfg.rat'.*expected one of: rate, name, enabled"),
        ({"rate": 0}, "s.yaml: key 'cfg': rate: expected >= 1, got 0"),
    ]
    for doc, pattern in cases:
        with pytest.raises(ConfigError, match=pattern):
            build_dataclass(Config, doc, "s.yaml", "cfg")


def test_marker_config_needs_no_opencv() -> None:
    code = (
        "import sys\n"
        "from virtual_borders.checks import build_dataclass\n"
        "from virtual_borders.interfaces.markerconfig import MarkerConfig\n"
        "c = build_dataclass(MarkerConfig, {'dictionary': 'DICT_5X5_100', 'green_id': 99}, 's.yaml', 'markers')\n"
        "assert c.green_id == 99\n"
        "try:\n    MarkerConfig(green_id=50)\nexcept Exception as e:\n    print(type(e).__name__, e)\n"
        "print('cv2' in sys.modules)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    lines = r.stdout.splitlines()
    assert lines[0].startswith("ConfigError marker green_id: expected an id in 0..49")
    assert lines[-1] == "False"


def test_marker_config_is_still_exported_by_the_detector_module() -> None:
    from virtual_borders.interfaces import markerconfig, markers

    assert markers.MarkerConfig is markerconfig.MarkerConfig
    assert markers.CornerRefinement is markerconfig.CornerRefinement


def test_dictionary_table_matches_opencv() -> None:
    import cv2

    from virtual_borders.interfaces.markerconfig import DICTIONARY_SIZES, dictionary_size

    for name, size in DICTIONARY_SIZES.items():
        d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))
        assert d.bytesList.shape[0] == size, name
    for name in (n for n in dir(cv2.aruco) if n.startswith("DICT_") and isinstance(getattr(cv2.aruco, n), int)):
        assert dictionary_size(name) > 0, name


def test_checks_imports_only_errors_numpy_and_the_standard_library() -> None:
    import ast
    from pathlib import Path

    tree = ast.parse(Path(checks.__file__).read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level > 0:
            assert node.module == "errors", node.module
        if isinstance(node, ast.ImportFrom) and node.level == 0:
            assert node.module and node.module.split(".")[0] in sys.stdlib_module_names | {"numpy"}, node.module
        if isinstance(node, ast.Import):
            for alias in node.names:
                assert alias.name.split(".")[0] in sys.stdlib_module_names | {"numpy"}, alias.name
