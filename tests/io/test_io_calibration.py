"""Camera calibration files: both ROS layouts, round trip, and errors that name the key."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from virtual_borders.core.camera import CameraIntrinsics
from virtual_borders.errors import CalibrationError, ConfigError
from virtual_borders.io.calibration import load_camera_info, save_camera_info

DATA = Path(__file__).resolve().parents[1] / "data" / "calibration"
CALIB = DATA / "head_camera_640x480.yaml"
MESSAGE = DATA / "camera_info_message.yaml"
EXPECTED = CameraIntrinsics(640, 480, 532.4, 531.7, 318.1, 243.9, (0.0842, -0.1721, 0.0012, -0.0008, 0.0))


def test_reads_camera_calibration_file() -> None:
    assert load_camera_info(CALIB) == EXPECTED


def test_reads_camera_info_message_dump() -> None:
    assert load_camera_info(MESSAGE) == EXPECTED


def test_ros2_lower_case_message(tmp_path: Path) -> None:
    doc = yaml.safe_load(MESSAGE.read_text())
    for key in ("D", "K", "R", "P"):
        doc[key.lower()] = doc.pop(key)
    p = tmp_path / "ros2.yaml"
    p.write_text(yaml.safe_dump(doc))
    assert load_camera_info(p) == EXPECTED


def test_rectified_uses_projection_matrix() -> None:
    for path in (CALIB, MESSAGE):
        got = load_camera_info(path, rectified=True)
        assert (got.fx, got.fy, got.cx, got.cy) == (538.9, 540.3, 317.2, 244.6)
        assert got.distortion == (0.0, 0.0, 0.0, 0.0, 0.0)


def test_round_trip(tmp_path: Path) -> None:
    for intr in (EXPECTED, CameraIntrinsics(), CameraIntrinsics(1280, 720, 900, 901, 640, 360, (0.1,) * 8)):
        p = tmp_path / "cam.yaml"
        save_camera_info(intr, p, camera_name="front")
        assert load_camera_info(p) == intr
    assert yaml.safe_load(p.read_text())["distortion_model"] == "rational_polynomial"


def _variant(tmp_path: Path, source: Path, edit: dict[str, object], drop: tuple[str, ...] = ()) -> Path:
    doc = yaml.safe_load(source.read_text())
    for key in drop:
        parent = doc
        *path, last = key.split(".")
        for k in path:
            parent = parent[k]
        del parent[last]
    doc.update(edit)
    p = tmp_path / "variant.yaml"
    p.write_text(yaml.safe_dump(doc))
    return p


@pytest.mark.parametrize(
    "key",
    ["image_width", "image_height", "camera_matrix", "distortion_coefficients", "camera_matrix.data"],
)
def test_missing_key_is_named(tmp_path: Path, key: str) -> None:
    p = _variant(tmp_path, CALIB, {}, drop=(key,))
    with pytest.raises(CalibrationError, match=rf"variant\.yaml: missing key '{key}'"):
        load_camera_info(p)


@pytest.mark.parametrize("key", ["width", "height", "D"])
def test_missing_message_key_is_named(tmp_path: Path, key: str) -> None:
    p = _variant(tmp_path, MESSAGE, {}, drop=(key,))
    with pytest.raises(CalibrationError, match=f"missing key '{key}'"):
        load_camera_info(p)


def test_missing_projection_only_matters_when_rectified(tmp_path: Path) -> None:
    p = _variant(tmp_path, CALIB, {}, drop=("projection_matrix",))
    assert load_camera_info(p) == EXPECTED
    with pytest.raises(CalibrationError, match="missing key 'projection_matrix'"):
        load_camera_info(p, rectified=True)


def test_distortion_model_defaults_to_plumb_bob(tmp_path: Path) -> None:
    assert load_camera_info(_variant(tmp_path, CALIB, {}, drop=("distortion_model",))) == EXPECTED


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        ({"image_width": "640"}, "'image_width': expected an integer >= 1, got '640'"),
        ({"image_height": 0}, "'image_height': expected an integer >= 1"),
        ({"camera_matrix": {"rows": 3, "cols": 3, "data": [1, 2, 3]}}, "expected 9 numbers, got 3"),
        ({"camera_matrix": {"rows": 2, "cols": 3, "data": [1] * 6}}, "expected 3x3, got 2x3"),
        ({"camera_matrix": [1, 0, 0]}, "expected a mapping with rows, cols, data"),
        ({"camera_matrix": {"rows": 3, "cols": 3, "data": [500, 0, 320, 0, 500, 240, 0, 0, "x"]}},
         r"data\[8\]': expected a finite number"),
        ({"camera_matrix": {"rows": 3, "cols": 3, "data": [500, 1, 320, 0, 500, 240, 0, 0, 1]}}, "zero skew"),
        ({"camera_matrix": {"rows": 3, "cols": 3, "data": [-5, 0, 320, 0, 500, 240, 0, 0, 1]}}, "fx > 0"),
        ({"camera_matrix": {"rows": 3, "cols": 3, "data": [5, 0, 320, 0, 500, 240, 0, 1, 1]}}, "pinhole matrix"),
        ({"distortion_model": "equidistant"}, "expected one of plumb_bob, rational_polynomial, got 'equidistant'"),
        ({"distortion_coefficients": {"rows": 1, "cols": 3, "data": [0.1, 0.2, 0.3]}}, "got 3"),
    ],
)
def test_bad_values_are_named(tmp_path: Path, edit: dict[str, object], match: str) -> None:
    with pytest.raises(CalibrationError, match=match):
        load_camera_info(_variant(tmp_path, CALIB, edit))


def test_unreadable_and_malformed_files(tmp_path: Path) -> None:
    with pytest.raises(CalibrationError, match=r"nope\.yaml: expected a camera calibration YAML file, got no such"):
        load_camera_info(tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("image_width: [640\n")
    with pytest.raises(CalibrationError, match="expected valid YAML"):
        load_camera_info(bad)
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(CalibrationError, match="expected a YAML mapping, got list"):
        load_camera_info(bad)
    assert issubclass(CalibrationError, ConfigError)


def test_all_zero_distortion_of_any_length(tmp_path: Path) -> None:
    p = _variant(tmp_path, CALIB, {"distortion_coefficients": {"rows": 1, "cols": 0, "data": []}})
    assert load_camera_info(p).distortion == (0.0, 0.0, 0.0, 0.0, 0.0)
