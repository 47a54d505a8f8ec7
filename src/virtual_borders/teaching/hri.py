"""The contract between a human-robot interface and the teaching session (the HRI contract).

An interface turns whatever it senses (camera frames, button presses, …) into teaching events
and the position the person shows. Adding a new one means writing one class with ``observe``
and ``reset`` (and registering a factory by name in ``interfaces.registry``); nothing in the
teaching layer changes. It lives here, beside the session that consumes it;
``interfaces.base`` re-exports it.

Observations are typed: a camera interface takes an ``ImageObservation``; other interfaces
define their own (``interfaces.ideal.GroundTruthObservation``). What an interface saw, for
pictures and animations, comes back in its output (``InterfaceOutput.marks``), so no caller
reads an interface's internals.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from ..core.geometry import FloatArray
from .events import Event


@dataclass(frozen=True, eq=False)
class Target:
    """The position the person shows, as seen in one observation.

    ``position_robot`` (2,): on the floor in base_link (x forward, y left), metres.
    ``distance``: |CP|, camera-to-marker distance in metres (what the paper measures).
    ``position_camera`` (3,): the marker (cube) centre in the camera optical frame, when known.
    """

    position_robot: FloatArray
    distance: float
    position_camera: FloatArray | None = None

    def __post_init__(self) -> None:
        p = np.array(self.position_robot, dtype=np.float64).reshape(-1)
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise ValueError(f"target position_robot: expected 2 finite numbers, got {self.position_robot!r}")
        p.flags.writeable = False
        object.__setattr__(self, "position_robot", p)
        object.__setattr__(self, "distance", float(self.distance))
        if self.position_camera is not None:
            c = np.array(self.position_camera, dtype=np.float64).reshape(-1)
            if c.shape != (3,):
                raise ValueError(f"target position_camera: expected 3 numbers, got {self.position_camera!r}")
            c.flags.writeable = False
            object.__setattr__(self, "position_camera", c)


@dataclass(frozen=True, eq=False)
class ImageMark:
    """Something an interface found in an image, for pictures: ``corners`` (K, 2) pixels of its
    outline, a ``label`` (e.g. the marker id), and whether it is the one that ``chosen`` counted."""

    corners: FloatArray
    label: str
    chosen: bool = False


@dataclass(frozen=True)
class InterfaceOutput:
    """What an interface made of one observation: events (in order), the target or None when
    it was not seen this time, and ``marks`` (what it found in an image; empty otherwise)."""

    events: tuple[Event, ...] = ()
    target: Target | None = None
    marks: tuple[ImageMark, ...] = ()


@dataclass(frozen=True, eq=False)
class ImageObservation:
    """One camera frame: uint8 (H, W) grey or (H, W, 3) BGR."""

    image: NDArray[np.uint8]


@runtime_checkable
class HumanRobotInterface(Protocol):
    """Anything with ``observe`` and ``reset``. ``t`` is the observation's time (s);
    ``observation`` is the input the interface understands (an ``ImageObservation``, a raw
    image, a message …) or None when nothing new came in. ``reset`` forgets what the interface
    carried over from earlier observations (a debounced colour, a search window): the session
    calls it when it starts afresh."""

    def observe(self, t: float, observation: object) -> InterfaceOutput: ...

    def reset(self) -> None: ...
