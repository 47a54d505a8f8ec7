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

import math
import os
from pathlib import Path
from typing import Any

import yaml

from ..core.camera import CameraIntrinsics
from ..errors import CalibrationError
from .atomic import atomic_write_text

# Both ROS models are OpenCV's standard model, which takes 4, 5, 8, 12 or 14 coefficients (drivers
# write plumb_bob with 8 as well); equidistant (fisheye) is a different model.
_MODELS = ("plumb_bob", "rational_polynomial")
_COUNTS = (4, 5, 8, 12, 14)


def load_camera_info(path: str | os.PathLike[str], rectified: bool = False) -> CameraIntrinsics:
    """The intrinsics in ``path``. ``rectified``: for rectified images (image_rect), take the focal
    lengths and principal point from the projection matrix and no distortion."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise CalibrationError(f"camera calibration {p}: cannot read it ({exc.strerror or exc})") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise CalibrationError(f"camera calibration {p}: not valid YAML ({_first_line(exc)})") from None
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
        # A CameraInfo message dump has K (or k) and no camera_matrix.
        self.message = "camera_matrix" not in doc and any(k in doc for k in ("K", "k"))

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
        if not isinstance(model, str):
            raise CalibrationError(f"{self._where('distortion_model')}: expected a string, got {model!r}")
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

    def _where(self, key: str) -> str:
        return f"camera calibration {self.path} key {key!r}"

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
        v = self._get(key)
        if isinstance(v, bool) or not isinstance(v, int) or v <= 0:
            raise CalibrationError(f"{self._where(key)}: expected a positive integer, got {v!r}")
        return v

    def _numbers(self, key: str, value: Any) -> list[float]:
        if not isinstance(value, list) or not all(
            isinstance(x, (int, float)) and not isinstance(x, bool) for x in value
        ):
            raise CalibrationError(f"{self._where(key)}: expected a list of numbers, got {value!r}")
        out = [float(x) for x in value]
        if not all(math.isfinite(x) for x in out):
            raise CalibrationError(f"{self._where(key)}: expected finite numbers, got {value!r}")
        return out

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
                    f"{self._where(real)}: expected {rows}x{cols}, got {value['rows']}x{value['cols']}"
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
        if model not in _MODELS:
            raise CalibrationError(
                f"{self._where('distortion_model')}: expected one of {', '.join(_MODELS)}, got {model!r}"
            )
        if len(data) == 0 or all(v == 0.0 for v in data):
            return (0.0, 0.0, 0.0, 0.0, 0.0)
        if len(data) not in _COUNTS:
            raise CalibrationError(
                f"{self._where(key)}: expected {', '.join(map(str, _COUNTS))} coefficients, got {len(data)}"
            )
        return tuple(data)


def _first_line(exc: Exception) -> str:
    return str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
