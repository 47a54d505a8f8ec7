"""The marker cube's geometry, shared by the marker interface, the printable cube and the
simulator's renderer.

Layout (deliberately simple): the cube frame has its origin at the cube's centre. Each colour sits
on two opposite faces, so from any viewpoint at most one face of each colour is in view:

    +x, -x: green (guide / cancel)    +y, -y: blue (record)    +z, -z: red (finish, keep-off side)

Every face carries its marker centred, black square ``marker_length_m`` wide on a white face
``face_size_m`` wide (the white margin is the quiet zone ArUco needs). A face's frame is the
marker frame of OpenCV's pose estimation: origin at the face centre, x to the marker's right,
y to its top, z out of the cube. On the four side faces the marker's top points to +z; on the
two red faces it points to +x.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import cv2
import numpy as np
from numpy.typing import NDArray

from ..core.geometry import FloatArray
from ..teaching.events import EventKind
from .markers import MarkerConfig, aruco_dictionary, square_corners


class FaceColour(Enum):
    """The three marker meanings of the paper, by the colour the paper gives them."""

    GREEN = "green"
    BLUE = "blue"
    RED = "red"

    @property
    def event(self) -> EventKind:
        return {FaceColour.GREEN: EventKind.GUIDE, FaceColour.BLUE: EventKind.RECORD, FaceColour.RED: EventKind.FINISH}[
            self
        ]

    @property
    def meaning(self) -> str:
        return {
            FaceColour.GREEN: "guide to the start / cancel",
            FaceColour.BLUE: "record the border",
            FaceColour.RED: "finish, then show the keep-off side",
        }[self]

    @property
    def bgr(self) -> tuple[int, int, int]:
        return {FaceColour.GREEN: (40, 160, 40), FaceColour.BLUE: (200, 90, 20), FaceColour.RED: (30, 30, 210)}[self]


# (face name, outward normal, marker "up" direction) in the cube frame.
_FACES: tuple[tuple[str, tuple[float, float, float], tuple[float, float, float], FaceColour], ...] = (
    ("+x", (1, 0, 0), (0, 0, 1), FaceColour.GREEN),
    ("-x", (-1, 0, 0), (0, 0, 1), FaceColour.GREEN),
    ("+y", (0, 1, 0), (0, 0, 1), FaceColour.BLUE),
    ("-y", (0, -1, 0), (0, 0, 1), FaceColour.BLUE),
    ("+z", (0, 0, 1), (1, 0, 0), FaceColour.RED),
    ("-z", (0, 0, -1), (1, 0, 0), FaceColour.RED),
)


@dataclass(frozen=True, eq=False)
class CubeFace:
    """One face: its name, marker id and colour, and ``cube_from_face`` (4x4), the face frame's
    pose in the cube frame (see the module docstring)."""

    name: str
    marker_id: int
    colour: FaceColour
    cube_from_face: FloatArray

    @property
    def normal(self) -> FloatArray:
        """Outward unit normal (3,) in the cube frame."""
        return self.cube_from_face[:3, 2].copy()

    def corners_in_cube(self, side: float) -> FloatArray:
        """Corners (4, 3) in the cube frame of a centred square ``side`` metres wide on this face,
        in the order of an image's (0, 0), (w, 0), (w, h), (0, h) corners."""
        local = square_corners(side)
        out: FloatArray = local @ self.cube_from_face[:3, :3].T + self.cube_from_face[:3, 3]
        return out


@dataclass(frozen=True, eq=False)
class CubeLayout:
    """The whole cube: six faces, sizes in metres and the ArUco dictionary name."""

    faces: tuple[CubeFace, ...]
    face_size_m: float
    marker_length_m: float
    dictionary: str

    def faces_with(self, colour: FaceColour) -> tuple[CubeFace, ...]:
        return tuple(f for f in self.faces if f.colour is colour)

    def face_image(self, face: CubeFace, side_px: int) -> NDArray[np.uint8]:
        """The face as printed: a white square ``side_px`` wide with the marker centred (uint8
        gray, rows top to bottom as seen from outside the cube, marker top at row 0)."""
        return face_image(self.dictionary, face.marker_id, side_px, self.marker_length_m / self.face_size_m)


def face_image(dictionary: str, marker_id: int, side_px: int, marker_fraction: float) -> NDArray[np.uint8]:
    """A white square face ``side_px`` wide with the ArUco marker ``marker_id`` centred, the black
    square covering ``marker_fraction`` of the side."""
    marker_px = max(6, round(side_px * marker_fraction))
    marker = cv2.aruco.generateImageMarker(aruco_dictionary(dictionary), marker_id, marker_px, borderBits=1)
    img = np.full((side_px, side_px), 255, dtype=np.uint8)
    off = (side_px - marker_px) // 2
    img[off : off + marker_px, off : off + marker_px] = marker
    return img


def cube_face_markers(config: MarkerConfig | None = None) -> CubeLayout:
    """The cube for ``config``: which id is on which face, and the face and marker sizes."""
    cfg = config or MarkerConfig()
    ids = {FaceColour.GREEN: cfg.green_id, FaceColour.BLUE: cfg.blue_id, FaceColour.RED: cfg.red_id}
    faces = []
    half = cfg.cube_size_m / 2.0
    for name, normal, up, colour in _FACES:
        z = np.asarray(normal, dtype=np.float64)
        y = np.asarray(up, dtype=np.float64)
        x = np.cross(y, z)
        t = np.eye(4)
        t[:3, 0], t[:3, 1], t[:3, 2] = x, y, z
        t[:3, 3] = z * half
        faces.append(CubeFace(name, ids[colour], colour, t))
    return CubeLayout(tuple(faces), cfg.cube_size_m, cfg.marker_length_m, cfg.dictionary)
