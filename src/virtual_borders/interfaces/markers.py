"""The paper's marker interface: an ArUco cube whose faces mean guide, record and finish.

Per camera frame: ``cv2.aruco.ArucoDetector`` with sub-pixel corner refinement finds the markers;
``cv2.solvePnP(..., SOLVEPNP_IPPE_SQUARE)`` gives each one's pose. Of the cube's faces in view
the largest that is deliberately shown counts: its normal within ``max_face_angle_deg`` of the
line of sight and about level (an oblique side face, or the top face of a carried cube however
squarely it is seen, never counts). Its id becomes an
event only after ``debounce_frames`` consecutive frames (turning the cube shows other faces for a
moment). The cube's centre, from its largest face whether it counts or not, through the camera
mount becomes the target on the floor.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import NDArray

from ..core.camera import CameraIntrinsics, CameraMount
from ..core.geometry import FloatArray
from ..errors import CalibrationError, ConfigError, TeachingError
from ..teaching.events import Event, EventKind
from .base import InterfaceOutput, Target
from .markerconfig import DICTIONARY_SIZES, CornerRefinement, MarkerConfig

__all__ = [
    "DICTIONARY_SIZES",
    "CornerRefinement",
    "MarkerConfig",
    "MarkerDetection",
    "MarkerInterface",
    "aruco_dictionary",
    "square_corners",
]

_EVENTS = (EventKind.GUIDE, EventKind.RECORD, EventKind.FINISH)
_NEXT = np.array([1, 2, 3, 0])


def aruco_dictionary(name: str) -> cv2.aruco.Dictionary:
    """The predefined dictionary called ``name`` (e.g. "DICT_4X4_50"); ConfigError if unknown."""
    code = getattr(cv2.aruco, name, None) if name.startswith("DICT_") else None
    if not isinstance(code, int):
        raise ConfigError(f"marker dictionary: expected an OpenCV name such as DICT_4X4_50, got {name!r}")
    return cv2.aruco.getPredefinedDictionary(code)


@dataclass(frozen=True, eq=False)
class _SquareModel:
    """What reprojecting a marker needs: its corners (4, 3) in its own frame, the camera matrix
    and the distortion coefficients."""

    object_points: FloatArray
    camera_matrix: FloatArray
    dist_coeffs: FloatArray


@dataclass(frozen=True, eq=False)
class MarkerDetection:
    """One detected marker: ``corners`` (4, 2) px in ArUco's order (top-left, top-right,
    bottom-right, bottom-left of the marker); ``rvec``, ``tvec`` (3,) its pose in the camera optical
    frame (tvec: the marker centre, metres); ``area_px`` the image area of the quadrilateral, px²;
    ``normal`` (3,) the marker's outward normal in the optical frame (its z axis, read-only);
    ``model`` the marker's square and the camera, for ``reprojection_error``."""

    marker_id: int
    corners: FloatArray
    rvec: FloatArray
    tvec: FloatArray
    area_px: float
    normal: FloatArray
    model: _SquareModel = field(repr=False)

    @functools.cached_property
    def reprojection_error(self) -> float:
        """RMS distance (px) between the detected corners and the corners reprojected from the
        pose. Computed when first asked for: the face choice needs it only when areas tie."""
        m = self.model
        proj, _ = cv2.projectPoints(m.object_points, self.rvec, self.tvec, m.camera_matrix, m.dist_coeffs)
        return float(np.sqrt(np.mean(np.sum((proj.reshape(4, 2) - self.corners) ** 2, axis=1))))

    @property
    def distance(self) -> float:
        """Camera-to-marker-centre distance |CP| in metres."""
        return float(np.linalg.norm(self.tvec))

    @property
    def view_angle(self) -> float:
        """Angle (rad) between the face's normal and the line of sight from the face to the
        camera: 0 frontal, pi/2 edge-on. IPPE's two-fold ambiguity of a single square mirrors the
        tilt about the line of sight, so this angle is the same for either solution."""
        ray = -self.tvec / max(float(np.linalg.norm(self.tvec)), 1e-12)
        return float(math.acos(max(-1.0, min(1.0, float(np.dot(self.normal, ray))))))


def _bounds(detections: list[MarkerDetection]) -> tuple[tuple[float, float], tuple[float, float]]:
    """The bounding box ((u0, v0), (u1, v1)) px of the detections' corners (Python floats: a
    handful of numbers, each frame)."""
    us = [u for d in detections for u in d.corners[:, 0].tolist()]
    vs = [v for d in detections for v in d.corners[:, 1].tolist()]
    return (min(us), min(vs)), (max(us), max(vs))


def _largest(detections: list[MarkerDetection]) -> MarkerDetection:
    """The detection of the largest area, the smaller reprojection error breaking a tie, the
    first of equals (what ``max`` by ``(area_px, -reprojection_error)`` gives, without computing
    an error unless areas tie)."""
    best = max(d.area_px for d in detections)
    tied = [d for d in detections if d.area_px == best]
    return tied[0] if len(tied) == 1 else max(tied, key=lambda d: -d.reprojection_error)


class MarkerInterface:
    """Implements ``HumanRobotInterface`` on camera frames (uint8 gray (H, W) or BGR (H, W, 3))."""

    def __init__(
        self, intrinsics: CameraIntrinsics, mount: CameraMount, config: MarkerConfig | None = None
    ) -> None:
        self.intrinsics = intrinsics
        self.mount = mount
        self.config = config or MarkerConfig()
        params = cv2.aruco.DetectorParameters()
        # SUBPIX by default: costs nothing measurable and cuts the translation error about 4x.
        params.cornerRefinementMethod = self.config.corner_refinement.cv_code
        # The white face around each marker is itself a square candidate; of two similar
        # candidates ArUco drops the smaller, i.e. the marker. OpenCV 5's default rate (0.125)
        # lost the front face in 1 of 5 near-frontal frames of the 8-on-10 cm cube; 4.x's 0.05 never.
        params.minMarkerDistanceRate = 0.05
        self._detector = cv2.aruco.ArucoDetector(aruco_dictionary(self.config.dictionary), params)
        self._object_points = square_corners(self.config.marker_length_m)
        self._camera_matrix = intrinsics.matrix
        self._dist = intrinsics.dist_coeffs
        self._model = _SquareModel(self._object_points, self._camera_matrix, self._dist)
        self._events = dict(zip(self.config.ids, _EVENTS))
        self._base_from_camera = mount.base_from_camera()
        self.active_id: int | None = None
        self._candidate: int | None = None
        self._streak = 0
        self.last_detections: tuple[MarkerDetection, ...] = ()
        self.last_chosen: MarkerDetection | None = None
        self._roi: tuple[int, int, int, int] | None = None

    @property
    def detector(self) -> cv2.aruco.ArucoDetector:
        """The configured OpenCV detector (e.g. to time the bare detection against)."""
        return self._detector

    def reset(self) -> None:
        """Forget the debounced id (the next face shown becomes an event again) and the ROI."""
        self.active_id, self._candidate, self._streak = None, None, 0
        self._roi = None

    def detect(
        self, image: NDArray[np.uint8], roi: tuple[int, int, int, int] | None = None
    ) -> list[MarkerDetection]:
        """All markers of the dictionary in ``image`` (any id) with their poses; with ``roi``
        (x0, y0, x1, y1) px only inside that window (corners still in full-image pixels)."""
        gray = self._gray(image)
        x0 = y0 = 0
        if roi is not None:
            x0, y0, x1, y1 = roi
            gray = gray[y0:y1, x0:x1]
        corners, ids, _rejected = self._detector.detectMarkers(gray)
        if ids is None or len(ids) == 0:
            return []
        out = []
        for c, i in zip(corners, ids.reshape(-1)):
            img_pts = np.asarray(c, dtype=np.float64).reshape(4, 2) + np.array([x0, y0], dtype=np.float64)
            ok, rvec, tvec = cv2.solvePnP(
                self._object_points, img_pts, self._camera_matrix, self._dist, flags=cv2.SOLVEPNP_IPPE_SQUARE
            )
            if not ok:
                continue
            x, y = img_pts[:, 0], img_pts[:, 1]
            # Shoelace; _NEXT is np.roll(., -1) without its overhead.
            area = 0.5 * abs(float(np.dot(x, y[_NEXT]) - np.dot(x[_NEXT], y)))
            rot, _ = cv2.Rodrigues(rvec)
            normal = rot[:, 2].copy()
            normal.setflags(write=False)  # kept with the detection: nobody may change it
            out.append(
                MarkerDetection(
                    int(i),
                    img_pts,
                    np.asarray(rvec, dtype=np.float64).reshape(3),
                    np.asarray(tvec, dtype=np.float64).reshape(3),
                    area,
                    normal,
                    self._model,
                )
            )
        return out

    def choose(self, detections: list[MarkerDetection]) -> MarkerDetection | None:
        """The cube face that is deliberately shown, or None: the largest of the faces whose
        normal is within ``max_face_angle_deg`` of the line of sight and ``max_face_tilt_deg`` of
        level.

        Faces of one cube lie at about the same distance, so the one that looks largest is the one
        seen most squarely; the angle rule on top keeps a face seen obliquely (the top of a cube
        on the floor, or a carried cube's) from counting when the face meant is hidden.
        """
        limit = math.radians(self.config.max_face_angle_deg)
        # The normal's height in base_link: a face turned towards the robot is about level.
        up = self._base_from_camera[2, :3]
        level = math.sin(math.radians(self.config.max_face_tilt_deg))
        shown = [
            d for d in self.cube_faces(detections)
            if d.view_angle <= limit and abs(float(up @ d.normal)) <= level
        ]
        if not shown:
            return None
        return _largest(shown)

    def cube_faces(self, detections: list[MarkerDetection]) -> list[MarkerDetection]:
        """The detections of the cube's own ids."""
        return [d for d in detections if d.marker_id in self._events]

    def largest_face(self, detections: list[MarkerDetection]) -> MarkerDetection | None:
        """The cube face that looks largest, shown or not: where the cube is."""
        mine = self.cube_faces(detections)
        if not mine:
            return None
        return _largest(mine)

    def target_from(self, detection: MarkerDetection) -> Target:
        """The cube centre: the face centre pushed half the cube size into the cube along the
        face's normal; through the mount into base_link and onto the floor."""
        centre = detection.tvec - 0.5 * self.config.cube_size_m * detection.normal
        t = self._base_from_camera
        base = t[:3, :3] @ centre + t[:3, 3]
        return Target(base[:2].copy(), detection.distance, centre)

    def observe(self, t: float, observation: object) -> InterfaceOutput:
        """Events and target from one frame; ``observation`` None means no new frame."""
        if observation is None:
            return InterfaceOutput((), None)
        if not isinstance(observation, np.ndarray):
            raise TeachingError(
                f"marker interface: expected a uint8 image array, got {type(observation).__name__}"
            )
        dets: list[MarkerDetection] = []
        seen = None
        if self._roi is not None:
            dets = self.detect(observation, self._roi)
            seen = self.largest_face(dets)
            if seen is not None and not self._well_inside(dets, self._roi):
                seen = None  # part of the cube may be cut off by the window: look at everything
        if seen is None:
            dets = self.detect(observation)
            seen = self.largest_face(dets)
        chosen = self.choose(dets)
        self._roi = self._next_roi(dets) if self.config.roi_tracking and seen is not None else None
        self.last_detections = tuple(dets)
        self.last_chosen = chosen
        events = self._debounce(t, None if chosen is None else chosen.marker_id)
        return InterfaceOutput(events, None if seen is None else self.target_from(seen))

    def _next_roi(self, detections: list[MarkerDetection]) -> tuple[int, int, int, int]:
        """The window for the next frame: the cube's markers' bounding box grown by its own size
        (at least 48 px) on every side, so a cube moving ~1 m/s at 1 m stays inside at 15 Hz."""
        lo, hi = _bounds([d for d in detections if d.marker_id in self._events])
        grow = max(48.0, hi[0] - lo[0], hi[1] - lo[1])
        w, h = self.intrinsics.width, self.intrinsics.height
        x0, y0 = (int(max(0.0, v - grow)) for v in lo)
        x1 = int(min(w, hi[0] + grow + 1))
        y1 = int(min(h, hi[1] + grow + 1))
        return (x0, y0, x1, y1)

    def _well_inside(self, detections: list[MarkerDetection], roi: tuple[int, int, int, int]) -> bool:
        """Whether every cube face found lies at least its own size away from the window's edges
        (edges on the image border excepted): then the cube's other faces, which adjoin it, are
        inside the window too, and the face choice is the one the whole frame would give."""
        x0, y0, x1, y1 = roi
        w, h = self.intrinsics.width, self.intrinsics.height
        for d in detections:
            if d.marker_id not in self._events:
                continue
            lo, hi = _bounds([d])
            size = max(hi[0] - lo[0], hi[1] - lo[1])
            if (
                (x0 > 0 and lo[0] - x0 < size)
                or (y0 > 0 and lo[1] - y0 < size)
                or (x1 < w and x1 - hi[0] < size)
                or (y1 < h and y1 - hi[1] < size)
            ):
                return False
        return True

    def _debounce(self, t: float, seen: int | None) -> tuple[Event, ...]:
        # A frame without the cube neither confirms nor breaks a streak: detection drops out
        # for single frames at range, and only a different face is evidence against the change.
        if seen is None:
            return ()
        if seen == self.active_id:
            self._candidate, self._streak = None, 0
            return ()
        if seen == self._candidate:
            self._streak += 1
        else:
            self._candidate, self._streak = seen, 1
        if self._streak < self.config.debounce_frames:
            return ()
        self.active_id, self._candidate, self._streak = seen, None, 0
        return (Event(self._events[seen], t, f"marker {seen} ({self.config.colour_of(seen)})"),)

    def _gray(self, image: NDArray[np.uint8]) -> NDArray[np.uint8]:
        img = np.asarray(image)
        if img.dtype != np.uint8 or not (img.ndim == 2 or (img.ndim == 3 and img.shape[2] in (3, 4))):
            raise TeachingError(
                f"marker interface: expected a uint8 image (H, W) or (H, W, 3), got {img.dtype} {img.shape}"
            )
        h, w = img.shape[:2]
        if (w, h) != (self.intrinsics.width, self.intrinsics.height):
            raise CalibrationError(
                f"marker interface: image is {w}x{h} but the camera calibration is for "
                f"{self.intrinsics.width}x{self.intrinsics.height}"
            )
        if img.ndim == 2:
            return img
        code = cv2.COLOR_BGR2GRAY if img.shape[2] == 3 else cv2.COLOR_BGRA2GRAY
        return np.asarray(cv2.cvtColor(img, code), dtype=np.uint8)


def square_corners(side: float) -> FloatArray:
    """Corners (4, 3) of a centred square in its own frame (x right, y up), in ArUco's order
    (top-left, top-right, bottom-right, bottom-left), which SOLVEPNP_IPPE_SQUARE requires."""
    h = side / 2.0
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])
