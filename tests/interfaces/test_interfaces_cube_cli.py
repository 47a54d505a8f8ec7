"""`vborders markers make`: printable faces at true size, the A4 PDF, the building instructions."""

from __future__ import annotations

import re
import struct
from pathlib import Path

import cv2
import numpy as np
import pytest

from virtual_borders.cli import main
from virtual_borders.cli.markers import face_pages
from virtual_borders.interfaces.cube import cube_face_markers
from virtual_borders.interfaces.markers import MarkerConfig, aruco_dictionary


def _png_dpi(data: bytes) -> float:
    i = data.index(b"pHYs")
    ppm_x, ppm_y, unit = struct.unpack(">IIB", data[i + 4 : i + 13])
    assert unit == 1 and ppm_x == ppm_y
    return ppm_x * 0.0254


def _detect(img: np.ndarray, dictionary: str) -> list[int]:
    det = cv2.aruco.ArucoDetector(aruco_dictionary(dictionary), cv2.aruco.DetectorParameters())
    _, ids, _ = det.detectMarkers(img)
    return [] if ids is None else sorted(ids.ravel().tolist())


def test_make_writes_true_size_faces_pdf_and_instructions(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["markers", "make", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "How to build the marker cube (10 cm, DICT_4X4_50" in out
    assert "OPPOSITE" in out and "8 cm wide" in out
    assert (tmp_path / "BUILD.txt").read_text() in out
    for colour, marker_id in (("green", 0), ("blue", 1), ("red", 2)):
        data = (tmp_path / f"face_{colour}_id{marker_id}.png").read_bytes()
        assert _png_dpi(data) == pytest.approx(300, abs=0.01)
        img = np.asarray(cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_GRAYSCALE), dtype=np.uint8)
        assert _detect(img, "DICT_4X4_50") == [marker_id]
        # The black square is 8 cm = 944.9 px at 300 dpi.
        dark_cols = np.where((img < 60).sum(axis=0) > 100)[0]
        assert dark_cols.max() + 1 - dark_cols.min() == pytest.approx(8 / 2.54 * 300, abs=1.5)
    pdf = (tmp_path / "cube_faces.pdf").read_bytes()
    assert pdf.startswith(b"%PDF") and len(re.findall(rb"/Type\s*/Page\b", pdf)) == 3


def test_pages_put_all_six_faces_at_true_size() -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    layout = cube_face_markers(MarkerConfig(cube_size_m=0.06, marker_length_m=0.048))
    pages = face_pages(layout)
    assert len(pages) == 1  # 6 cm faces: all six on one A4 page
    canvas = FigureCanvasAgg(pages[0])
    pages[0].set_dpi(100)
    canvas.draw()
    img = cv2.cvtColor(np.asarray(canvas.buffer_rgba()), cv2.COLOR_RGBA2GRAY)
    assert abs(img.shape[0] - 29.7 / 2.54 * 100) < 1 and abs(img.shape[1] - 21 / 2.54 * 100) < 1
    det = cv2.aruco.ArucoDetector(aruco_dictionary("DICT_4X4_50"), cv2.aruco.DetectorParameters())
    corners, ids, _ = det.detectMarkers(img)
    assert ids is not None and sorted(ids.ravel().tolist()) == [0, 0, 1, 1, 2, 2]
    for c in corners:
        side = np.linalg.norm(np.diff(c.reshape(4, 2)[:2], axis=0))
        assert side == pytest.approx(4.8 / 2.54 * 100, abs=1.5)  # 4.8 cm black square


def test_options_and_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["markers", "make", "--out", str(tmp_path), "--dictionary", "DICT_5X5_100", "--ids", "7,8,9"]
    assert main([*args, "--size-cm", "25", "--dpi", "100"]) == 0
    out = capsys.readouterr().out
    assert "no PDF" in out and "green_id=7" in out and "marker_length_m=0.2" in out
    img = np.asarray(cv2.imread(str(tmp_path / "face_red_id9.png"), cv2.IMREAD_GRAYSCALE), dtype=np.uint8)
    assert _detect(img, "DICT_5X5_100") == [9]
    assert main(["markers", "make", "--out", str(tmp_path), "--ids", "1,2"]) == 2
    assert "error: argument --ids: expected three integers G,B,R, got '1,2'" in capsys.readouterr().err
    assert main(["markers", "make", "--out", str(tmp_path), "--ids", "1,1,2"]) == 2
    assert "three different ids" in capsys.readouterr().err
    assert main(["markers", "make", "--out", str(tmp_path), "--size-cm", "0"]) == 2
    assert "--size-cm" in capsys.readouterr().err
    assert main(["markers", "make", "--out", str(tmp_path), "--dictionary", "DICT_NOPE"]) == 2
    assert "DICT_NOPE" in capsys.readouterr().err
