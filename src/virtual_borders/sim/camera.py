"""Rendering the robot's camera: a textured floor and the marker cube, as 8-bit mono frames.

Per frame the work is a handful of OpenCV calls on small or reduced images, so that real ArUco
detection on the result dominates the cost:

* the floor: a texture made once per run (1 cm per pixel over the region the run can see) warped
  by the floor-plane homography at half resolution and scaled up (the texture is smooth, so this
  loses nothing a detector would see); rays above the horizon or beyond ``far_m`` see a plain wall;
* the cube: each face that points towards the camera (back-face culling) is warped from a
  pre-made mip level of its marker image into its bounding box only, far faces first (painter's
  order), shaded by its angle to a light from above;
* the camera: a slowly varying gain and offset (lighting), vignetting, and Gaussian pixel noise
  taken from a bank drawn once per run at a random offset each frame (drawing 300 000 normals per
  frame would cost more than detecting the markers).

The cube is unseen when it is behind the camera, out of the field of view, or hidden (None).
Walls and furniture hide it (``Occluder``): the prior's occupied cells are extruded to
``occlusion_height_m`` and a cube face is not drawn when the line of sight to any of its corners
passes through them below that height.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..core.camera import CameraIntrinsics, CameraMount
from ..core.geometry import FloatArray, Pose2D
from ..core.grid import OccupancyGrid
from ..core.metrics import OCCUPIED_THRESHOLD
from ..errors import ConfigError
from .world import PointCells

if TYPE_CHECKING:
    from ..interfaces.cube import CubeLayout

U8 = NDArray[np.uint8]

_DEFAULT_MOUNT = CameraMount()
_DEFAULT_K = CameraIntrinsics()


@dataclass(frozen=True)
class SimCameraConfig:
    """The simulated camera: intrinsics (pixels), mount (metres, degrees), frame rate and image
    formation. ``cx``/``cy`` default to the image centre. Mount defaults are ``CameraMount``'s:
    0.45 m above the base centre, pitched 33 deg down, which with the 525 px focal length sees the
    floor from 0.29 m to 3.0 m ahead. ``occlusion_height_m``: how tall the map's occupied cells
    stand when they hide the cube (0: nothing hides it)."""

    width: int = _DEFAULT_K.width
    height: int = _DEFAULT_K.height
    fx: float = _DEFAULT_K.fx
    fy: float = _DEFAULT_K.fy
    cx: float | None = None
    cy: float | None = None
    rate_hz: float = 15.0
    mount_x_m: float = _DEFAULT_MOUNT.x
    mount_y_m: float = _DEFAULT_MOUNT.y
    mount_z_m: float = _DEFAULT_MOUNT.z
    pitch_deg: float = math.degrees(_DEFAULT_MOUNT.pitch)
    yaw_deg: float = math.degrees(_DEFAULT_MOUNT.yaw)
    roll_deg: float = math.degrees(_DEFAULT_MOUNT.roll)
    pixel_noise_std: float = 1.5
    lighting_gain_std: float = 0.1
    lighting_offset_std: float = 6.0
    lighting_tau_s: float = 4.0
    vignetting: float = 0.2
    floor_gray: float = 140.0
    floor_contrast: float = 5.0
    carpet_gray: float = 95.0
    obstacle_gray: float = 70.0
    wall_gray: float = 170.0
    marker_black: float = 30.0
    marker_white: float = 215.0
    far_m: float = 6.0
    floor_px_m: float = 0.01
    floor_render_scale: float = 0.5
    occlusion_height_m: float = 0.5

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if not (isinstance(v, int) and 16 <= v <= 8192):
                raise ConfigError(f"camera.{name}: expected an integer in 16..8192 px, got {v!r}")
        for name in ("fx", "fy", "rate_hz", "far_m", "floor_px_m", "lighting_tau_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"camera.{name}: expected a finite number > 0, got {v!r}")
        for name in ("pixel_noise_std", "lighting_gain_std", "lighting_offset_std", "vignetting",
                     "occlusion_height_m"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"camera.{name}: expected a finite number >= 0, got {v!r}")
        if not 0.1 <= self.floor_render_scale <= 1.0:
            raise ConfigError(
                f"camera.floor_render_scale: expected a number in 0.1..1, got {self.floor_render_scale!r}"
            )
        if self.vignetting >= 1.0:
            raise ConfigError(f"camera.vignetting: expected a number in [0, 1), got {self.vignetting!r}")

    @property
    def intrinsics(self) -> CameraIntrinsics:
        cx = (self.width - 1) / 2.0 if self.cx is None else float(self.cx)
        cy = (self.height - 1) / 2.0 if self.cy is None else float(self.cy)
        return CameraIntrinsics(self.width, self.height, float(self.fx), float(self.fy), cx, cy)

    @property
    def mount(self) -> CameraMount:
        return CameraMount(
            x=float(self.mount_x_m),
            y=float(self.mount_y_m),
            z=float(self.mount_z_m),
            pitch=math.radians(self.pitch_deg),
            yaw=math.radians(self.yaw_deg),
            roll=math.radians(self.roll_deg),
        )


@dataclass(frozen=True, eq=False)
class CubeFace:
    """One face of the cube in the cube frame (origin at its centre, z up): outward ``normal`` and
    ``up`` (3,), the direction of the face image's top edge; ``image`` (S, S) uint8 the whole face
    (marker and white margin, 0 black, 255 white); ``marker_id`` the ArUco id printed on it."""

    normal: FloatArray
    up: FloatArray
    image: U8
    marker_id: int


@dataclass(frozen=True, eq=False)
class CubeModel:
    """The marker cube: edge length ``size_m`` and its faces."""

    size_m: float
    faces: tuple[CubeFace, ...]

    def face_for(self, marker_id: int) -> list[int]:
        """Indices of the faces that carry ``marker_id``."""
        return [i for i, f in enumerate(self.faces) if f.marker_id == marker_id]


@dataclass(frozen=True, eq=False)
class CubePose:
    """The cube's centre (x, y, z) in the map frame (m) and ``rotation`` (3, 3) map_from_cube
    (None: identity)."""

    x: float
    y: float
    z: float
    rotation: FloatArray | None = None

    @property
    def matrix(self) -> FloatArray:
        return np.eye(3) if self.rotation is None else np.asarray(self.rotation, dtype=np.float64)

    @property
    def xy(self) -> FloatArray:
        return np.array([self.x, self.y])


def face_corners(face: CubeFace, size_m: float) -> FloatArray:
    """The face's corners (4, 3) in the cube frame in image order: top-left, top-right,
    bottom-right, bottom-left as seen from outside."""
    h = 0.5 * size_m
    n = np.asarray(face.normal, dtype=np.float64)
    u = np.asarray(face.up, dtype=np.float64)
    r = np.cross(u, n)
    c = n * h
    return np.array([c - r * h + u * h, c + r * h + u * h, c + r * h - u * h, c - r * h - u * h])


@dataclass(frozen=True, eq=False)
class FloorTexture:
    """A floor image (H, W) uint8 and ``map_from_texture`` (3, 3): texture pixel (col, row, 1),
    pixel centres at integers, to map-frame (x, y, 1) metres."""

    image: U8
    map_from_texture: FloatArray


def build_floor_texture(
    prior: OccupancyGrid,
    carpet: FloatArray | None,
    focus: FloatArray,
    config: SimCameraConfig,
    rng: np.random.Generator,
    max_side_px: int = 2048,
) -> FloorTexture:
    """The floor the camera sees, over the bounding box of ``focus`` (N, 2) points (the border and
    the start) grown by the camera's reach and clipped to the map: smooth mottling of
    ``floor_contrast`` gray levels, the carpet darker, obstacle footprints darker still."""
    import cv2

    extent = prior.extent()
    lo = np.maximum(focus.min(axis=0) - config.far_m, extent.min(axis=0))
    hi = np.minimum(focus.max(axis=0) + config.far_m, extent.max(axis=0))
    hi = np.maximum(hi, lo + 1.0)
    px = max(config.floor_px_m, float(np.max(hi - lo)) / max_side_px)
    w = math.ceil((hi[0] - lo[0]) / px)
    h = math.ceil((hi[1] - lo[1]) / px)
    # Mottling at two scales: large stains (~30 cm) and a finer grain (~3 cm).
    coarse = cv2.GaussianBlur(rng.standard_normal((h, w)).astype(np.float32), (0, 0), 0.3 / px)
    fine = cv2.GaussianBlur(rng.standard_normal((h, w)).astype(np.float32), (0, 0), 0.03 / px)
    tex = config.floor_gray + config.floor_contrast * (
        0.7 * coarse / max(float(coarse.std()), 1e-6) + 0.7 * fine / max(float(fine.std()), 1e-6)
    )
    map_from_tex = np.array([[px, 0.0, lo[0] + 0.5 * px], [0.0, px, lo[1] + 0.5 * px], [0.0, 0.0, 1.0]])
    # Centres of the texture pixels in the map frame, to look up cells and the carpet.
    xs = lo[0] + (np.arange(w) + 0.5) * px
    ys = lo[1] + (np.arange(h) + 0.5) * px
    gx, gy = np.meshgrid(xs, ys)
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    cells = prior.values_at(pts, outside=0).reshape(h, w)
    if carpet is not None:
        tex_from_map = np.linalg.inv(map_from_tex)
        poly = (np.column_stack([carpet, np.ones(len(carpet))]) @ tex_from_map.T)[:, :2]
        mask = np.zeros((h, w), np.uint8)
        cv2.fillPoly(mask, [np.round(poly * 16).astype(np.int32)], 1, lineType=cv2.LINE_AA, shift=4)
        weave = cv2.GaussianBlur(rng.standard_normal((h, w)).astype(np.float32), (0, 0), 0.015 / px)
        carpet_tex = config.carpet_gray + 0.8 * config.floor_contrast * weave / max(float(weave.std()), 1e-6)
        a = mask.astype(np.float32)
        tex = (1 - a) * tex + a * carpet_tex
    tex = np.where(cells >= OCCUPIED_THRESHOLD, config.obstacle_gray, tex)
    image = np.clip(np.round(tex), 0, 255).astype(np.uint8)
    return FloorTexture(image=image, map_from_texture=map_from_tex)


class Occluder:
    """The prior's occupied cells as blocks ``height_m`` tall: ``blocked`` tells which lines of
    sight pass through one of them below its top. Rays are sampled every half cell, all at once
    (a few thousand cell look-ups per frame).

    Most lines of sight cross no occupied cell at all (the cube is shown in the open): a summed
    count of the occupied cells answers "is any occupied cell in this box?" in O(1), so only the
    rays whose bounding box holds one are sampled. The answer is the same as sampling every ray.
    """

    def __init__(self, prior: OccupancyGrid, height_m: float) -> None:
        self.prior = prior
        self.height_m = float(height_m)
        self._occupied = np.asarray(prior.data) >= OCCUPIED_THRESHOLD
        self._step = 0.5 * prior.resolution
        self._cells = PointCells(prior)
        # _count[r, c]: occupied cells in rows < r and columns < c.
        count = np.zeros((prior.height + 1, prior.width + 1), dtype=np.int64)
        count[1:, 1:] = np.cumsum(np.cumsum(self._occupied, axis=0, dtype=np.int64), axis=1)
        self._count = count

    def _may_block(self, uv_lo: tuple[float, float], uv_hi: tuple[float, float]) -> bool:
        """Whether an occupied cell lies in the box [uv_lo, uv_hi] of continuous cell
        coordinates, grown by one cell (which covers the rounding of the sampled points)."""
        h, w = self._occupied.shape
        c0 = min(max(math.floor(uv_lo[0]) - 1, 0), w)
        r0 = min(max(math.floor(uv_lo[1]) - 1, 0), h)
        c1 = min(max(math.floor(uv_hi[0]) + 2, 0), w)
        r1 = min(max(math.floor(uv_hi[1]) + 2, 0), h)
        if c1 <= c0 or r1 <= r0:
            return False
        k = self._count
        return bool(k[r1, c1] - k[r0, c1] - k[r1, c0] + k[r0, c0] > 0)

    def blocked(self, origin: FloatArray, points: FloatArray) -> NDArray[np.bool_]:
        """For each point (N, 3) map frame: whether the segment from ``origin`` (3,) to it crosses
        an occupied block. The last half cell before the point is not sampled (the point's own
        cell, e.g. where the cube stands next to a wall)."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        out = np.zeros(len(pts), dtype=bool)
        if self.height_m <= 0 or len(pts) == 0:
            return out
        o = np.asarray(origin, dtype=np.float64).reshape(3)
        # The samples lie on the segments: between their two ends in cell coordinates and in
        # height. Rays without an occupied cell in that box (or above the blocks) are clear.
        # A dozen points per call: Python floats cost less than numpy's calls here.
        top = self.height_m + 1e-6
        ou, ov = self._cells.uv(float(o[0]), float(o[1]))
        boxes = []
        for x, y, z in pts.tolist():
            u, v = self._cells.uv(x, y)
            boxes.append(((min(ou, u), min(ov, v)), (max(ou, u), max(ov, v)), min(z, float(o[2])) < top))
        if not any(b[2] for b in boxes) or not self._may_block(
            (min(b[0][0] for b in boxes), min(b[0][1] for b in boxes)),
            (max(b[1][0] for b in boxes), max(b[1][1] for b in boxes)),
        ):
            return out  # one box around them all: the common case, in the open
        near = np.array([low and self._may_block(lo, hi) for lo, hi, low in boxes], dtype=bool)
        if not near.any():
            return out
        d = pts - o
        horiz = np.hypot(d[:, 0], d[:, 1])
        # The sample count depends on the longest ray of the call: kept, so that every ray is
        # sampled exactly as when all are sampled together.
        n = max(2, math.ceil(float(horiz.max()) / self._step) + 1)
        sel = np.nonzero(near)[0]
        d = d[sel]
        horiz = horiz[sel]
        frac = np.linspace(0.0, 1.0, n)
        # Stop half a cell short of each point (per point, as a fraction of its own segment).
        stop = np.clip(1.0 - self._step / np.maximum(horiz, 1e-9), 0.0, 1.0)
        f = frac[None, :] * stop[:, None]  # (N, n)
        samples = o[None, None, :] + f[:, :, None] * d[:, None, :]
        low = samples[:, :, 2] < self.height_m
        cells = self.prior.cell_from_world(samples[:, :, :2].reshape(-1, 2))
        inside = self.prior.in_bounds(cells)
        occ = np.zeros(len(cells), dtype=bool)
        c = cells[inside]
        occ[inside] = self._occupied[c[:, 1], c[:, 0]]
        out[sel] = (occ.reshape(low.shape) & low).any(axis=1)
        return out


class CameraRenderer:
    """Renders mono frames of the floor and the cube from the robot's true pose (``occluder``:
    what hides the cube, None for nothing)."""

    def __init__(
        self,
        config: SimCameraConfig,
        floor: FloorTexture,
        cube: CubeModel,
        rng: np.random.Generator,
        occluder: Occluder | None = None,
    ) -> None:
        import cv2

        self.config = config
        self.occluder = occluder
        self.intrinsics = config.intrinsics
        self.mount = config.mount
        self._floor = floor
        self._cube = cube
        self._rng = rng
        self._K = self.intrinsics.matrix
        self._K_inv = np.linalg.inv(self._K)
        self._cam_from_base = self.mount.camera_from_base()
        w, h = config.width, config.height
        self._size = (w, h)
        s = config.floor_render_scale
        self._small = (max(1, round(w * s)), max(1, round(h * s)))
        # Half size on even dimensions scales up with pyrUp (a third of resize's cost); pyrUp puts
        # small pixel i on full pixel 2i, resize puts it at 2i + 0.5 (pixel centres at integers).
        self._pyr_up = s == 0.5 and w % 2 == 0 and h % 2 == 0
        sx, sy = self._small[0] / w, self._small[1] / h
        off_x, off_y = (0.0, 0.0) if self._pyr_up else (0.5 * sx - 0.5, 0.5 * sy - 0.5)
        self._to_small = np.array([[sx, 0.0, off_x], [0.0, sy, off_y], [0.0, 0.0, 1.0]])
        self._corners = np.array([face_corners(f, cube.size_m) for f in cube.faces])  # (F, 4, 3)
        self._normals = np.array([np.asarray(f.normal, dtype=np.float64) for f in cube.faces])
        self._mips = [self._mip_levels(cv2, f.image) for f in cube.faces]
        self._mip_corners = [[self._level_corners(levels[0].shape[0], k) for k in range(len(levels))]
                             for levels in self._mips]
        self._black = config.marker_black
        self._white = config.marker_white
        # Vignetting is applied to the reduced floor (4x fewer pixels) and, per face, at its centre.
        sw, sh = self._small
        yy, xx = np.mgrid[0:sh, 0:sw].astype(np.float32)
        r2 = ((xx - (sw - 1) / 2) ** 2 + (yy - (sh - 1) / 2) ** 2) / ((sw / 2) ** 2 + (sh / 2) ** 2)
        self._vignette = np.clip(np.round(255.0 * (1.0 - config.vignetting * r2)), 0, 255).astype(np.uint8)
        self._noise = self._noise_bank(rng, config.pixel_noise_std, (h, w))
        self._gain = 1.0 + config.lighting_gain_std * float(rng.standard_normal())
        self._offset = config.lighting_offset_std * float(rng.standard_normal())
        self._t_last: float | None = None
        self.frames = 0
        # The last pose's floor view (see _render_floor), keyed by the exact bytes of cam_from_map.
        self._floor_key = b""
        self._floor_view = np.zeros((0, 0), dtype=np.uint8)

    @staticmethod
    def _mip_levels(cv2: object, image: U8) -> list[U8]:
        levels = [np.ascontiguousarray(image, dtype=np.uint8)]
        while levels[-1].shape[0] > 12:
            levels.append(cv2.pyrDown(levels[-1]))  # type: ignore[attr-defined]
        return levels

    @staticmethod
    def _side_px(pix: list[tuple[float, float]], levels: list[U8]) -> float:
        """The longest edge (px) of the face's image quadrilateral ``pix`` (4 corners), as far as
        choosing its mip level needs it: numpy's einsum (which may fuse a multiply and an add)
        is asked only when the plain sum falls within a hair of a level's size, where the last
        bit could decide the level."""
        sq = 0.0
        for k in range(4):
            ex, ey = pix[(k + 1) % 4][0] - pix[k][0], pix[(k + 1) % 4][1] - pix[k][1]
            sq = max(sq, ex * ex + ey * ey)
        side = math.sqrt(sq)
        if all(abs(side - lv.shape[0]) > 1e-9 * lv.shape[0] for lv in levels):
            return side
        p = np.array(pix, dtype=np.float64)
        edges = p[[1, 2, 3, 0]] - p
        return float(np.sqrt(np.max(np.einsum("ij,ij->i", edges, edges))))

    @staticmethod
    def _level_corners(s0: int, k: int) -> NDArray[np.float32]:
        """The outer corners (4, 2) of a face image S = ``s0`` px wide in mip level ``k``'s pixels.
        pyrDown keeps pixel centres at 2x: level k pixel i sits at level 0 pixel i * 2^k, so the
        face's outer edges (-0.5 and S - 0.5 at level 0) scale by 2^-k exactly."""
        a, b = -0.5 / 2**k, (s0 - 0.5) / 2**k
        return np.array([[a, a], [b, a], [b, b], [a, b]], np.float32)

    @staticmethod
    def _noise_bank(rng: np.random.Generator, std: float, shape: tuple[int, int]) -> list[tuple[U8, U8]]:
        if std <= 0:
            return []
        h, w = shape
        bank = []
        for _ in range(3):
            n = np.round(rng.standard_normal((h + 32, w + 32)) * std)
            bank.append((np.clip(n, 0, 255).astype(np.uint8), np.clip(-n, 0, 255).astype(np.uint8)))
        return bank

    def camera_from_map(self, robot: Pose2D) -> FloatArray:
        """4x4 transform from map-frame points to the optical frame for a robot at ``robot``."""
        c, s = math.cos(robot.theta), math.sin(robot.theta)
        # base_from_map, the inverse of the robot's planar pose, written out.
        base_from_map = np.array(
            [
                [c, s, 0.0, -c * robot.x - s * robot.y],
                [-s, c, 0.0, s * robot.x - c * robot.y],
                [0.0, 0.0, 1.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
        out: FloatArray = self._cam_from_base @ base_from_map
        return out

    def cube_in_camera(self, robot: Pose2D, cube: CubePose) -> FloatArray:
        """The cube centre (3,) in the optical frame (m)."""
        t = self.camera_from_map(robot)
        p: FloatArray = t[:3, :3] @ np.array([cube.x, cube.y, cube.z]) + t[:3, 3]
        return p

    def cube_corners_map(self, cube: CubePose) -> FloatArray:
        """The corners (F, 4, 3) of every face in the map frame."""
        out: FloatArray = self._corners @ cube.matrix.T + np.array([cube.x, cube.y, cube.z])
        return out

    def camera_position(self, robot: Pose2D) -> FloatArray:
        """The camera's centre (3,) in the map frame."""
        t = self.camera_from_map(robot)
        out: FloatArray = -t[:3, :3].T @ t[:3, 3]
        return out

    def sees_cube(self, robot: Pose2D, cube: CubePose | None, margin_px: float = 2.0) -> bool:
        """Whether the whole cube is in the image (every corner in front of the camera and
        ``margin_px`` inside the frame) and not hidden by an obstacle: what an ideal detector
        would see. Used where no image is rendered (the ``ideal`` interface)."""
        if cube is None:
            return False
        t = self.camera_from_map(robot)
        corners = self.cube_corners_map(cube).reshape(-1, 3)
        cam = corners @ t[:3, :3].T + t[:3, 3]
        if float(cam[:, 2].min()) < 0.05:
            return False
        pix = self.intrinsics.project(cam)
        w, h = self._size
        if not (np.all(pix >= margin_px) and np.all(pix[:, 0] <= w - 1 - margin_px)
                and np.all(pix[:, 1] <= h - 1 - margin_px)):
            return False
        if self.occluder is None:
            return True
        centre = np.array([[cube.x, cube.y, cube.z]])
        return not bool(self.occluder.blocked(self.camera_position(robot), centre)[0])

    def render(self, t: float, robot: Pose2D, cube: CubePose | None) -> U8:
        """A frame (H, W) uint8 at time ``t`` (s) from the robot's true pose; ``cube`` None when the
        teacher is not showing it."""
        import cv2

        self._advance_lighting(t)
        cam_from_map = self.camera_from_map(robot)
        frame = self._render_floor(cv2, cam_from_map)
        if cube is not None:
            self._render_cube(cv2, frame, cam_from_map, cube)
        if self._noise:
            pos, neg = self._noise[int(self._rng.integers(len(self._noise)))]
            ox, oy = (int(v) for v in self._rng.integers(0, 32, 2))
            h, w = frame.shape
            cv2.add(frame, pos[oy : oy + h, ox : ox + w], frame)
            cv2.subtract(frame, neg[oy : oy + h, ox : ox + w], frame)
        self.frames += 1
        return frame

    def _advance_lighting(self, t: float) -> None:
        cfg = self.config
        if self._t_last is None:
            self._t_last = t
            return
        dt = max(0.0, t - self._t_last)
        self._t_last = t
        rho = math.exp(-dt / cfg.lighting_tau_s)
        q = math.sqrt(max(0.0, 1.0 - rho * rho))
        e = self._rng.standard_normal(2)
        self._gain = 1.0 + rho * (self._gain - 1.0) + q * cfg.lighting_gain_std * float(e[0])
        self._offset = rho * self._offset + q * cfg.lighting_offset_std * float(e[1])

    def _render_floor(self, cv2: object, cam_from_map: FloatArray) -> U8:
        """Floor and wall at reduced size with lighting and vignetting, scaled up to full size."""
        key = cam_from_map.tobytes()
        if key != self._floor_key:
            self._floor_key, self._floor_view = key, self._floor_view_at(cv2, cam_from_map)
        cfg = self.config
        small = cv2.convertScaleAbs(self._floor_view, alpha=self._gain, beta=self._offset)  # type: ignore[attr-defined]
        if cfg.vignetting > 0:
            cv2.multiply(small, self._vignette, small, scale=1.0 / 255.0)  # type: ignore[attr-defined]
        if self._small == self._size:
            return np.asarray(small, dtype=np.uint8)
        if self._pyr_up:
            return np.asarray(cv2.pyrUp(small), dtype=np.uint8)  # type: ignore[attr-defined]
        frame = cv2.resize(small, self._size, interpolation=cv2.INTER_LINEAR)  # type: ignore[attr-defined]
        return np.asarray(frame, dtype=np.uint8)

    def _floor_view_at(self, cv2: object, cam_from_map: FloatArray) -> U8:
        """The reduced floor and wall as seen from ``cam_from_map``, before the frame's lighting.
        It depends on the pose only, so a robot standing still reuses it (``_render_floor``)."""
        cfg = self.config
        r = cam_from_map[:3, :3]
        tr = cam_from_map[:3, 3]
        img_from_map = self._K @ np.column_stack([r[:, 0], r[:, 1], tr])
        h_full = img_from_map @ self._floor.map_from_texture
        small = cv2.warpPerspective(  # type: ignore[attr-defined]
            self._floor.image,
            self._to_small @ h_full,
            self._small,
            flags=cv2.INTER_LINEAR,  # type: ignore[attr-defined]
            borderMode=cv2.BORDER_REPLICATE,  # type: ignore[attr-defined]
        )
        wall = self._wall_polygon(cam_from_map)
        if wall is not None:
            pts = wall @ self._to_small[:2, :2].T + self._to_small[:2, 2]
            cv2.fillConvexPoly(small, np.round(pts * 16).astype(np.int32), int(cfg.wall_gray), cv2.LINE_8, 4)  # type: ignore[attr-defined]
        return np.asarray(small, dtype=np.uint8)

    def _wall_polygon(self, cam_from_map: FloatArray) -> FloatArray | None:
        """The image region (polygon, pixels) whose rays do not meet the floor within ``far_m``
        ahead: above the horizon or farther away. Both bounds are lines in the image."""
        cfg = self.config
        map_from_cam = cam_from_map[:3, :3].T
        cam_pos = -map_from_cam @ cam_from_map[:3, 3]
        height = cam_pos[2]
        # A pixel's ray in the map frame is map_from_cam @ K^-1 @ (u, v, 1): linear in (u, v).
        rays = map_from_cam @ self._K_inv
        fwd = map_from_cam[:, 2].copy()
        fwd[2] = 0.0
        norm = float(np.hypot(fwd[0], fwd[1]))
        if norm < 1e-9 or height <= 0:
            return None
        fwd /= norm
        # Ray meets the floor at forward distance height * (fwd . ray) / (-ray_z); it is "wall"
        # where height * (fwd . ray) + far * ray_z >= 0 (this also covers ray_z >= 0 ahead).
        coeff = height * (fwd @ rays) + cfg.far_m * rays[2]
        w, h = self._size
        rect = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [w - 0.5, h - 0.5], [-0.5, h - 0.5]])
        poly = _clip_half_plane(rect, coeff)
        return poly if len(poly) >= 3 else None

    def _render_cube(self, cv2: object, frame: U8, cam_from_map: FloatArray, cube: CubePose) -> None:
        r_cube = cube.matrix
        centre = np.array([cube.x, cube.y, cube.z])
        r = cam_from_map[:3, :3]
        tr = cam_from_map[:3, 3]
        cam_pos = -r.T @ tr
        normals = self._normals @ r_cube.T
        centres = centre + normals * (0.5 * self._cube.size_m)
        facing = np.einsum("ij,ij->i", normals, cam_pos - centres) > 0.0
        if not facing.any():
            return
        corners_map: FloatArray | None = None
        if self.occluder is not None:
            # A face behind a wall or a cupboard (any corner's line of sight blocked) is not drawn.
            corners_map = self._corners[facing] @ r_cube.T + centre
            hidden = self.occluder.blocked(cam_pos, corners_map.reshape(-1, 3)).reshape(-1, 4).any(axis=1)
            if hidden.any():
                facing[np.nonzero(facing)[0][hidden]] = False
                corners_map = None
                if not facing.any():
                    return
        # Corners of the faces in view, in the optical frame: (F, 4, 3). With none hidden they
        # are the corners just computed (the same faces, the same arithmetic).
        idx = np.nonzero(facing)[0]
        if corners_map is None:
            corners_map = self._corners[idx] @ r_cube.T + centre
        corners_cam = corners_map @ r.T + tr
        dist = np.linalg.norm(centres[idx] - cam_pos, axis=1)
        w, h = self._size
        sw, sh = self._small
        fx, fy, pcx, pcy = self.intrinsics.fx, self.intrinsics.fy, self.intrinsics.cx, self.intrinsics.cy
        # Per face a few dozen numbers: Python floats, in the same IEEE operations as
        # CameraIntrinsics.project and numpy's elementwise arithmetic (the same bits).
        cam_corners = corners_cam.tolist()
        for j in np.argsort(-dist).tolist():
            i = int(idx[j])
            cc = cam_corners[j]
            if min(c[2] for c in cc) < 0.05:
                continue
            pix = [(fx * x / z + pcx, fy * y / z + pcy) for x, y, z in cc]
            us, vs = [p[0] for p in pix], [p[1] for p in pix]
            x0 = max(0, math.floor(min(us)))
            y0 = max(0, math.floor(min(vs)))
            x1 = min(w, math.ceil(max(us)) + 1)
            y1 = min(h, math.ceil(max(vs)) + 1)
            if x1 <= x0 or y1 <= y0:
                continue
            levels = self._mips[i]
            side_px = self._side_px(pix, levels)
            # The smallest level still at least as large as the face appears: no aliasing.
            k = 0
            while k + 1 < len(levels) and levels[k + 1].shape[0] >= side_px:
                k += 1
            level = levels[k]
            src = self._mip_corners[i][k]
            dst = np.array([(u - x0, v - y0) for u, v in pix], dtype=np.float32)
            hom = cv2.getPerspectiveTransform(src, dst)  # type: ignore[attr-defined]
            # Light from above, a little from +x; then the frame's lighting and vignetting.
            n = normals[i]
            lit = 0.75 + 0.25 * float(n[2]) + 0.1 * float(n[0])
            cx = min(sw - 1, max(0, int((x0 + x1) * 0.5 * sw / w)))
            cy = min(sh - 1, max(0, int((y0 + y1) * 0.5 * sh / h)))
            gain = self._gain * lit * float(self._vignette[cy, cx]) / 255.0
            lo = self._black * gain + self._offset
            hi = self._white * gain + self._offset
            shaded = cv2.convertScaleAbs(level, alpha=(hi - lo) / 255.0, beta=lo)  # type: ignore[attr-defined]
            roi = frame[y0:y1, x0:x1]
            cv2.warpPerspective(  # type: ignore[attr-defined]
                shaded,
                hom,
                (x1 - x0, y1 - y0),
                dst=roi,
                flags=cv2.INTER_LINEAR,  # type: ignore[attr-defined]
                borderMode=cv2.BORDER_TRANSPARENT,  # type: ignore[attr-defined]
            )


def _clip_half_plane(poly: FloatArray, coeff: FloatArray) -> FloatArray:
    """The part of a convex polygon (N, 2) where coeff . (u, v, 1) >= 0 (Sutherland-Hodgman)."""
    out: list[FloatArray] = []
    vals = poly @ coeff[:2] + coeff[2]
    n = len(poly)
    for k in range(n):
        a, b = poly[k], poly[(k + 1) % n]
        va, vb = vals[k], vals[(k + 1) % n]
        if va >= 0:
            out.append(a)
        if (va >= 0) != (vb >= 0):
            t = va / (va - vb)
            out.append(a + t * (b - a))
    return np.array(out) if out else np.zeros((0, 2))


def cube_model_from_layout(layout: CubeLayout, side_px: int = 256) -> CubeModel:
    """The renderer's cube from the marker interface's layout: the same ids on the same faces,
    the same face and marker sizes, the printed face images ``side_px`` wide."""
    faces = tuple(
        CubeFace(
            normal=np.asarray(f.normal, dtype=np.float64),
            up=np.asarray(f.cube_from_face[:3, 1], dtype=np.float64),
            image=np.asarray(layout.face_image(f, side_px), dtype=np.uint8),
            marker_id=int(f.marker_id),
        )
        for f in layout.faces
    )
    return CubeModel(size_m=float(layout.face_size_m), faces=faces)
