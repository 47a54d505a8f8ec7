"""``ideal``: perfect perception, for fast tests and for separating perception from the rest.

The simulator hands it the ground truth of each frame (``GroundTruthObservation``): the cube
centre in the camera's optical frame when the camera would see it (in the field of view, not
hidden, not occluded by furniture), and the colour the person shows. No image is rendered and
no marker is detected. The noise model is small and documented:

* the cube centre is off by an independent Gaussian error of ``position_noise_m`` per axis
  (default 5 mm, about what SUBPIX-refined ArUco gives at 1-2 m);
* a shown colour becomes an event after ``debounce_frames`` consecutive frames (default 1: at
  once), as with the marker interface's debounce;
* ``dropout`` is the probability that a frame misses the cube (default 0).

All noise is drawn from a generator seeded by the ``seed`` given, so a run is reproducible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..core.camera import CameraMount
from ..core.geometry import FloatArray
from ..errors import ConfigError, TeachingError
from ..teaching.events import Event
from ..teaching.hri import InterfaceOutput, Target

if TYPE_CHECKING:
    from .cube import FaceColour


@dataclass(frozen=True, eq=False)
class GroundTruthObservation:
    """What the camera would see in one frame, from the simulator's ground truth:
    ``cube_camera`` (3,) the cube centre in the optical frame (m), None when not in view, and
    the ``colour`` the person shows (None: no face shown)."""

    cube_camera: FloatArray | None
    colour: FaceColour | None


@dataclass(frozen=True)
class IdealConfig:
    """The ideal interface's noise model (see the module docstring)."""

    position_noise_m: float = 0.005
    debounce_frames: int = 1
    dropout: float = 0.0

    def __post_init__(self) -> None:
        if not (isinstance(self.position_noise_m, (int, float)) and math.isfinite(self.position_noise_m)
                and self.position_noise_m >= 0):
            raise ConfigError(f"ideal position_noise_m: expected a number >= 0, got {self.position_noise_m!r}")
        n = self.debounce_frames
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ConfigError(f"ideal debounce_frames: expected an integer >= 1, got {n!r}")
        if not (isinstance(self.dropout, (int, float)) and 0.0 <= self.dropout < 1.0):
            raise ConfigError(f"ideal dropout: expected a probability in [0, 1), got {self.dropout!r}")


class IdealInterface:
    """Implements ``HumanRobotInterface`` on ``GroundTruthObservation``s."""

    def __init__(self, mount: CameraMount, config: IdealConfig | None = None, seed: int = 0) -> None:
        self.mount = mount
        self.config = config or IdealConfig()
        self._base_from_camera = mount.base_from_camera()
        self._rng = np.random.default_rng(seed)
        self._active: FaceColour | None = None
        self._candidate: FaceColour | None = None
        self._streak = 0

    def reset(self) -> None:
        """Forget the debounced colour: the next colour shown becomes an event again."""
        self._active, self._candidate, self._streak = None, None, 0

    def observe(self, t: float, observation: object) -> InterfaceOutput:
        if observation is None:
            return InterfaceOutput()
        if not isinstance(observation, GroundTruthObservation):
            raise TeachingError(
                f"ideal interface: expected a GroundTruthObservation, got {type(observation).__name__}"
            )
        cfg = self.config
        seen = observation.cube_camera is not None
        if seen and cfg.dropout > 0 and float(self._rng.random()) < cfg.dropout:
            seen = False
        events = self._debounce(t, observation.colour if seen else None)
        if not seen or observation.cube_camera is None:
            return InterfaceOutput(events, None)
        centre = np.asarray(observation.cube_camera, dtype=np.float64).reshape(3)
        if cfg.position_noise_m > 0:
            centre = centre + cfg.position_noise_m * self._rng.standard_normal(3)
        tb = self._base_from_camera
        base = tb[:3, :3] @ centre + tb[:3, 3]
        return InterfaceOutput(events, Target(base[:2].copy(), float(np.linalg.norm(centre)), centre))

    def _debounce(self, t: float, seen: FaceColour | None) -> tuple[Event, ...]:
        # As the marker interface: an unseen frame neither confirms nor breaks a streak.
        if seen is None:
            return ()
        if seen is self._active:
            self._candidate, self._streak = None, 0
            return ()
        if seen is self._candidate:
            self._streak += 1
        else:
            self._candidate, self._streak = seen, 1
        if self._streak < self.config.debounce_frames:
            return ()
        self._active, self._candidate, self._streak = seen, None, 0
        return (Event(seen.event, t, f"{seen.value} shown (ideal)"),)
