"""The contract between a human-robot interface and the teaching framework.

An interface turns whatever it senses (camera frames, button presses, …) into teaching events
and the position the person shows. Adding a new one means writing one class with ``observe``;
nothing in the teaching layer changes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ..core.geometry import FloatArray
from ..teaching.events import Event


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


@dataclass(frozen=True)
class InterfaceOutput:
    """What an interface made of one observation: events (in order) and the target, or None
    when the target was not seen this time."""

    events: tuple[Event, ...] = ()
    target: Target | None = None


@runtime_checkable
class HumanRobotInterface(Protocol):
    """Anything with ``observe``. ``t`` is the observation's time (s); ``observation`` is the raw
    input the interface understands (an image, a message …) or None when nothing new came in."""

    def observe(self, t: float, observation: object) -> InterfaceOutput: ...
