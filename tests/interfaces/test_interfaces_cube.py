"""The cube layout shared with the simulator: faces, frames, images."""

from __future__ import annotations

import itertools

import cv2
import numpy as np
import pytest

from virtual_borders.interfaces.cube import FaceColour, cube_face_markers, face_image
from virtual_borders.interfaces.markers import MarkerConfig, aruco_dictionary
from virtual_borders.teaching.events import EventKind

LAYOUT = cube_face_markers()


def test_six_faces_each_colour_on_two_opposite_faces() -> None:
    assert len(LAYOUT.faces) == 6
    for colour, marker_id in zip(FaceColour, (0, 1, 2)):
        a, b = LAYOUT.faces_with(colour)
        assert a.marker_id == b.marker_id == marker_id
        assert np.allclose(a.normal, -b.normal)
    normals = np.array([f.normal for f in LAYOUT.faces])
    assert np.allclose(np.abs(normals).sum(axis=0), [2, 2, 2])  # one face per axis direction


def test_face_frames_are_right_handed_and_on_the_surface() -> None:
    for face in LAYOUT.faces:
        r = face.cube_from_face[:3, :3]
        assert np.allclose(r.T @ r, np.eye(3)) and np.linalg.det(r) == pytest.approx(1.0)
        assert np.allclose(face.cube_from_face[:3, 3], 0.05 * face.normal)
        corners = face.corners_in_cube(LAYOUT.marker_length_m)
        # On the face plane, top-left first: -x and +y of the face frame.
        assert np.allclose((corners - face.cube_from_face[:3, 3]) @ face.normal, 0.0)
        local = (corners - face.cube_from_face[:3, 3]) @ r
        assert np.allclose(local[0], [-0.04, 0.04, 0.0])
        assert np.allclose(local[2], [0.04, -0.04, 0.0])


def test_one_face_of_each_colour_visible_from_any_direction() -> None:
    rng = np.random.default_rng(0)
    for view in rng.normal(size=(200, 3)):
        visible = [f.colour for f in LAYOUT.faces if float(f.normal @ view) > 0]
        assert len(visible) == len(set(visible)) == 3


def test_colours_map_to_the_paper_events() -> None:
    assert [c.event for c in FaceColour] == [EventKind.GUIDE, EventKind.RECORD, EventKind.FINISH]


@pytest.mark.parametrize(("face_idx", "px"), itertools.product(range(0, 6, 2), (60, 300)))
def test_face_image_decodes_to_its_id(face_idx: int, px: int) -> None:
    face = LAYOUT.faces[face_idx]
    img = LAYOUT.face_image(face, px)
    assert img.shape == (px, px) and img.dtype == np.uint8
    dark = np.where(img.min(axis=1) < 128)[0]
    assert (dark.max() + 1 - dark.min()) == round(0.8 * px)  # the black square spans 8 of 10 cm
    canvas = np.pad(img, 20, constant_values=128)
    det = cv2.aruco.ArucoDetector(aruco_dictionary(LAYOUT.dictionary), cv2.aruco.DetectorParameters())
    _, ids, _ = det.detectMarkers(canvas)
    assert ids is not None and ids.ravel().tolist() == [face.marker_id]


def test_layout_follows_the_config() -> None:
    cfg = MarkerConfig(
        dictionary="DICT_5X5_100", green_id=7, blue_id=8, red_id=9, marker_length_m=0.15, cube_size_m=0.2
    )
    lay = cube_face_markers(cfg)
    assert [f.marker_id for f in lay.faces] == [7, 7, 8, 8, 9, 9]
    assert lay.face_size_m == 0.2 and lay.marker_length_m == 0.15 and lay.dictionary == "DICT_5X5_100"
    assert np.allclose(lay.faces[0].cube_from_face[:3, 3], [0.1, 0, 0])
    assert face_image("DICT_5X5_100", 9, 70, 0.75).shape == (70, 70)
