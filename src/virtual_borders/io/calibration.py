"""Camera intrinsics from ROS calibration files.

Two layouts are read:

* the file ``camera_calibration`` (cameracalibrator.py) and ``camera_info_manager`` write::

      image_width: 640
      image_height: 480
      camera_name: head_camera
      camera_matrix: {rows: 3, cols: 3, data: [fx, 0, cx, 0, fy, cy, 0, 0, 1]}
      distortion_model: plumb_bob
      distortion_coefficients: {rows: 1, cols: 5, data: [k1, k2, p1, p2, k3]}
      rectification_matrix: {rows: 3, cols: 3, data: [...]}
      projection_matrix: {rows: 3, cols: 4, data: [...]}

* a dumped ``sensor_msgs/CameraInfo`` message (``rostopic echo -n 1 camera_info``): ``width``,
  ``height``, ``distortion_model``, ``D``, ``K``, ``R``, ``P`` (lower-case in ROS 2).

``distortion_model`` may be omitted (plumb_bob is assumed); ``equidistant`` (fisheye) is refused
because the marker pose uses OpenCV's standard distortion model.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import yaml

from ..checks import check_int, check_number, check_one_of, check_str, fail, show
from ..core.camera import CameraIntrinsics
from ..errors import CalibrationError
from .atomic import atomic_write_text
from .yamlio import load_yaml_file

# Both ROS models are OpenCV's standard model, which takes 4, 5, 8, 12 or 14 coefficients (drivers
# write plumb_bob with 8 as well); equidistant (fisheye) is a different model.
_MODELS = ("plumb_bob", "rational_polynomial")
_COUNTS = (4, 5, 8, 12, 14)
_CALIB_KEYS = ("image_width", "image_height", "camera_matrix", "distortion_coefficients", "projection_matrix")
_MESSAGE_KEYS = ("width", "height", "K", "D", "P", "R")


def load_camera_info(path: str | os.PathLike[str], rectified: bool = False) -> CameraIntrinsics:
    """The intrinsics in ``path``. ``rectified``: for rectified images (image_rect), take the focal
    lengths and principal point from the projection matrix and no distortion."""
    p = Path(path)
    doc = load_yaml_file(p, "a camera calibration YAML file", CalibrationError)
    if not isinstance(doc, dict):
        raise CalibrationError(f"camera calibration {p}: expected a YAML mapping, got {type(doc).__name__}")
    return _Reader(p, doc).intrinsics(rectified)


def save_camera_info(intrinsics: CameraIntrinsics, path: str | os.PathLike[str], camera_name: str = "camera") -> None:
    """Write ``intrinsics`` in the camera_calibration layout (atomically)."""
    i = intrinsics
    dist = [float(v) for v in i.distortion]
    model = "plumb_bob" if len(dist) <= 5 else "rational_polynomial"
    doc = {
        "image_width": int(i.width),
        "image_height": int(i.height),
        "camera_name": camera_name,
        "camera_matrix": {"rows": 3, "cols": 3, "data": [i.fx, 0.0, i.cx, 0.0, i.fy, i.cy, 0.0, 0.0, 1.0]},
        "distortion_model": model,
        "distortion_coefficients": {"rows": 1, "cols": len(dist), "data": dist},
        "rectification_matrix": {"rows": 3, "cols": 3, "data": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]},
        "projection_matrix": {
            "rows": 3,
            "cols": 4,
            "data": [i.fx, 0.0, i.cx, 0.0, 0.0, i.fy, i.cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        },
    }
    atomic_write_text(path, yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))


class _Reader:
    def __init__(self, path: Path, doc: dict[str, Any]) -> None:
        self.path = path
        self.doc = doc
        # A CameraInfo message dump has width/height/K/D/P (lower-case in ROS 2) and none of the
        # calibration file's keys; decided on every key, so a dump without K is told it lacks K.
        calib = any(k in doc for k in _CALIB_KEYS)
        self.message = not calib and any(k in doc or k.lower() in doc for k in _MESSAGE_KEYS)

    def intrinsics(self, rectified: bool) -> CameraIntrinsics:
        width = self._int("width" if self.message else "image_width")
        height = self._int("height" if self.message else "image_height")
        k = self._matrix("K" if self.message else "camera_matrix", 3, 3)
        if k[1] != 0.0:
            raise CalibrationError(f"{self._where(self._key_k)}: expected zero skew (data[1]), got {k[1]}")
        if (k[3], k[6], k[7], k[8]) != (0.0, 0.0, 0.0, 1.0):
            raise CalibrationError(f"{self._where(self._key_k)}: expected a pinhole matrix [fx 0 cx; 0 fy cy; 0 0 1]")
        fx, cx, fy, cy = k[0], k[2], k[4], k[5]
        model = self.doc.get("distortion_model", "plumb_bob")
        model = check_str(model, self._file, "distortion_model", error=CalibrationError)
        if rectified:
            proj = self._matrix("P" if self.message else "projection_matrix", 3, 4)
            fx, cx, fy, cy = proj[0], proj[2], proj[5], proj[6]
            dist: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)
        else:
            dist = self._distortion(model)
        for name, v in (("fx", fx), ("fy", fy)):
            if v <= 0:
                raise CalibrationError(f"{self._where(self._key_k)}: expected {name} > 0, got {v}")
        return CameraIntrinsics(width, height, fx, fy, cx, cy, dist)

    @property
    def _key_k(self) -> str:
        return self._real_key("K") if self.message else "camera_matrix"

    @property
    def _file(self) -> str:
        return f"camera calibration {self.path}"

    def _where(self, key: str) -> str:
        return f"camera calibration {self.path}: key {key!r}"

    def _real_key(self, key: str) -> str:
        if self.message and key not in self.doc and key.lower() in self.doc:
            return key.lower()
        return key

    def _get(self, key: str) -> Any:
        real = self._real_key(key)
        if real not in self.doc:
            raise CalibrationError(f"camera calibration {self.path}: missing key {key!r}")
        return self.doc[real]

    def _int(self, key: str) -> int:
        return check_int(self._get(key), self._file, self._real_key(key), minimum=1, error=CalibrationError)

    def _numbers(self, key: str, value: Any) -> list[float]:
        if not isinstance(value, list):
            fail(self._file, key, "a list of numbers", value, CalibrationError)
        return [check_number(x, self._file, f"{key}[{i}]", error=CalibrationError) for i, x in enumerate(value)]

    def _matrix(self, key: str, rows: int, cols: int) -> list[float]:
        value = self._get(key)
        real = self._real_key(key)
        if self.message:
            data = self._numbers(real, value)
        else:
            if not isinstance(value, dict):
                raise CalibrationError(f"{self._where(real)}: expected a mapping with rows, cols, data")
            for sub in ("rows", "cols", "data"):
                if sub not in value:
                    raise CalibrationError(f"camera calibration {self.path}: missing key '{real}.{sub}'")
            if (value["rows"], value["cols"]) != (rows, cols):
                raise CalibrationError(
                    f"{self._where(real)}: expected {rows}x{cols}, got {show(value['rows'])}x{show(value['cols'])}"
                )
            data = self._numbers(f"{real}.data", value["data"])
        if len(data) != rows * cols:
            raise CalibrationError(f"{self._where(real)}: expected {rows * cols} numbers, got {len(data)}")
        return data

    def _distortion(self, model: str) -> tuple[float, ...]:
        key = self._real_key("D") if self.message else "distortion_coefficients"
        value = self._get("D" if self.message else "distortion_coefficients")
        if self.message:
            data = self._numbers(key, value)
        elif isinstance(value, dict):
            if "data" not in value:
                raise CalibrationError(f"camera calibration {self.path}: missing key '{key}.data'")
            data = self._numbers(f"{key}.data", value["data"])
        else:
            raise CalibrationError(f"{self._where(key)}: expected a mapping with rows, cols, data")
        model = check_one_of(model, _MODELS, self._file, "distortion_model", CalibrationError)
        if len(data) == 0 or all(v == 0.0 for v in data):
            return (0.0, 0.0, 0.0, 0.0, 0.0)
        if len(data) not in _COUNTS:
            raise CalibrationError(
                f"{self._where(key)}: expected {', '.join(map(str, _COUNTS))} coefficients, got {len(data)}"
            )
        return tuple(data)

