"""Interfaces by name: a registry maps a name (a scenario's or a node's ``interface:`` key) to a
factory and to the observation type the interface takes, so a simulator or a node builds it and
feeds it without knowing the class.

Shipped: ``markers`` (the paper's ArUco cube on camera frames, ``ImageObservation``) and
``ideal`` (ground truth with a small noise model, no rendering: ``GroundTruthObservation``).
A new interface is one module plus one ``register`` call.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ..core.camera import CameraIntrinsics, CameraMount
from ..errors import ConfigError
from ..teaching.hri import HumanRobotInterface, ImageMark, ImageObservation, InterfaceOutput


@dataclass(frozen=True)
class InterfaceContext:
    """What a factory may use: the camera (intrinsics, mount), the cube's marker settings (a
    ``MarkerConfig``, None for the defaults), a seed for an interface's own noise, and options
    (the interface's own settings, e.g. ``IdealConfig`` fields)."""

    intrinsics: CameraIntrinsics
    mount: CameraMount
    markers: Any = None
    seed: int = 0
    options: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class InterfaceSpec:
    """A registered interface: ``needs`` is the observation type its ``observe`` takes."""

    name: str
    needs: type
    factory: Callable[[InterfaceContext], HumanRobotInterface]
    summary: str = ""


_REGISTRY: dict[str, InterfaceSpec] = {}


def register(spec: InterfaceSpec) -> None:
    """Add (or replace) an interface under ``spec.name``."""
    _REGISTRY[spec.name] = spec


def names() -> tuple[str, ...]:
    return tuple(sorted(_REGISTRY))


def interface_spec(name: str, where: str = "interface") -> InterfaceSpec:
    """The interface called ``name``; ConfigError naming ``where`` and the known names otherwise."""
    spec = _REGISTRY.get(name) if isinstance(name, str) else None
    if spec is None:
        close = difflib.get_close_matches(str(name), names(), n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ConfigError(f"{where}: expected one of {', '.join(names())}, got {name!r}{hint}")
    return spec


def make_interface(name: str, context: InterfaceContext, where: str = "interface") -> HumanRobotInterface:
    """Build the interface called ``name``."""
    return interface_spec(name, where).factory(context)


def _markers_factory(context: InterfaceContext) -> HumanRobotInterface:
    return _CameraMarkers(context)


class _CameraMarkers:
    """``markers``: ``interfaces.markers.MarkerInterface`` taking ``ImageObservation``s and
    reporting the detected markers (and the chosen one) as marks."""

    def __init__(self, context: InterfaceContext) -> None:
        from .markers import MarkerConfig, MarkerInterface

        self.config = context.markers if isinstance(context.markers, MarkerConfig) else MarkerConfig()
        self.inner = MarkerInterface(context.intrinsics, context.mount, self.config)

    def reset(self) -> None:
        self.inner.reset()

    def observe(self, t: float, observation: object) -> InterfaceOutput:
        image = observation.image if isinstance(observation, ImageObservation) else observation
        out = self.inner.observe(t, image)
        if image is None:
            return out
        chosen = self.inner.last_chosen
        marks = tuple(
            ImageMark(d.corners.copy(), str(d.marker_id), chosen is not None and d is chosen)
            for d in self.inner.last_detections
        )
        return InterfaceOutput(out.events, out.target, marks)


def _ideal_factory(context: InterfaceContext) -> HumanRobotInterface:
    from .ideal import IdealConfig, IdealInterface

    return IdealInterface(context.mount, IdealConfig(**dict(context.options)), seed=context.seed)


def _ideal_needs() -> type:
    from .ideal import GroundTruthObservation

    return GroundTruthObservation


register(InterfaceSpec("markers", ImageObservation, _markers_factory,
                       "the paper's ArUco marker cube, detected in camera frames"))
register(InterfaceSpec("ideal", _ideal_needs(), _ideal_factory,
                       "ground-truth cube position and colour with a small noise model; no rendering"))
