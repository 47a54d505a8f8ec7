"""The marker cube's configuration, free of OpenCV so that scenarios, the ROS node and the CLI can
build and check it without importing cv2 (the detector in ``markers.py`` does)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from ..errors import ConfigError

_COLOURS = ("green", "blue", "red")

# Number of markers in each of OpenCV's predefined ArUco dictionaries (cv2.aruco.DICT_*), so that
# ids are checked without OpenCV; tests compare this table with cv2's.
DICTIONARY_SIZES: dict[str, int] = {
    **{f"DICT_{b}X{b}_{n}": n for b in (4, 5, 6, 7) for n in (50, 100, 250, 1000)},
    "DICT_ARUCO_ORIGINAL": 1024,
    "DICT_APRILTAG_16h5": 30,
    "DICT_APRILTAG_25h9": 35,
    "DICT_APRILTAG_36h10": 2320,
    "DICT_APRILTAG_36h11": 587,
    "DICT_ARUCO_MIP_36h12": 250,
}


def dictionary_size(name: str) -> int:
    """Markers in the predefined dictionary ``name`` (OpenCV's spelling, the AprilTag families
    also upper-case as OpenCV allows); ConfigError if unknown."""
    if isinstance(name, str):
        for known, size in DICTIONARY_SIZES.items():
            if name == known or name == known.upper():
                return size
    raise ConfigError(f"marker dictionary: expected an OpenCV name such as DICT_4X4_50, got {name!r}")


class CornerRefinement(Enum):
    """ArUco corner refinement. SUBPIX (the default) costs almost nothing; APRILTAG fits the edges
    and is about 4x more accurate in position on blurred frames but costs ~10 ms per frame."""

    NONE = "none"
    SUBPIX = "subpix"
    CONTOUR = "contour"
    APRILTAG = "apriltag"

    @property
    def cv_code(self) -> int:
        import cv2  # only the detector needs it; the config stays importable without OpenCV

        return int(getattr(cv2.aruco, f"CORNER_REFINE_{self.name}"))


@dataclass(frozen=True)
class MarkerConfig:
    """The cube. Sizes in metres: the printed black square of each marker is ``marker_length_m``
    wide, centred on a white face ``cube_size_m`` wide; the white margin (1 cm by default) is the
    quiet zone ArUco needs to find the square. ``debounce_frames``: consecutive frames a new id
    must be the chosen face before it counts. ``roi_tracking``: search the next frame only around
    the cube's last position (full frame whenever that finds nothing), 2-10x faster on textured
    scenes."""

    dictionary: str = "DICT_4X4_50"
    green_id: int = 0
    blue_id: int = 1
    red_id: int = 2
    marker_length_m: float = 0.08
    debounce_frames: int = 3
    cube_size_m: float = 0.10
    corner_refinement: CornerRefinement = CornerRefinement.SUBPIX
    roi_tracking: bool = True
    # A face counts as shown only when its normal lies within this angle of the camera's line of
    # sight to it. 50° keeps a side face turned by a careless hand and rejects the top face of a
    # cube on the floor seen from the robot's camera (about 60-70° at 0.5-1.5 m) or carried.
    max_face_angle_deg: float = 50.0
    # ... and only when that normal lies within this angle of level (in base_link): a person shows
    # a face by turning it towards the robot. The top face of a cube carried close below the
    # camera is seen as squarely as its front (both about 50° from the line of sight): without
    # this rule its red top counted in 3 frames and ended a recording half way round.
    max_face_tilt_deg: float = 45.0

    def __post_init__(self) -> None:
        if not isinstance(self.corner_refinement, CornerRefinement):
            raise ConfigError(
                f"marker corner_refinement: expected a CornerRefinement, got {self.corner_refinement!r}"
            )
        size = dictionary_size(self.dictionary)
        ids = (self.green_id, self.blue_id, self.red_id)
        for colour, i in zip(_COLOURS, ids):
            if isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < size:
                raise ConfigError(
                    f"marker {colour}_id: expected an id in 0..{size - 1} of {self.dictionary}, got {i!r}"
                )
        if len(set(ids)) != 3:
            raise ConfigError(f"marker ids: expected three different ids, got green/blue/red = {ids}")
        if not (math.isfinite(self.cube_size_m) and self.cube_size_m > 0):
            raise ConfigError(f"marker cube_size_m: expected a length > 0, got {self.cube_size_m!r}")
        if not (math.isfinite(self.marker_length_m) and 0 < self.marker_length_m < self.cube_size_m):
            raise ConfigError(
                f"marker marker_length_m: expected 0 < length < cube_size_m = {self.cube_size_m}, "
                f"got {self.marker_length_m!r}"
            )
        n = self.debounce_frames
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ConfigError(f"marker debounce_frames: expected an integer >= 1, got {self.debounce_frames!r}")
        a = self.max_face_angle_deg
        if isinstance(a, bool) or not isinstance(a, (int, float)) or not 0 < a < 90:
            raise ConfigError(f"marker max_face_angle_deg: expected a number in (0, 90), got {a!r}")
        a = self.max_face_tilt_deg
        if isinstance(a, bool) or not isinstance(a, (int, float)) or not 0 < a < 90:
            raise ConfigError(f"marker max_face_tilt_deg: expected a number in (0, 90), got {a!r}")

    @property
    def ids(self) -> tuple[int, int, int]:
        return (self.green_id, self.blue_id, self.red_id)

    def colour_of(self, marker_id: int) -> str | None:
        return dict(zip(self.ids, _COLOURS)).get(marker_id)
