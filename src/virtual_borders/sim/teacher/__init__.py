"""The simulated person: carries the marker cube along the border and shows its colours.

``base`` holds what every style shares (phases, colours, the view cone, the keep-off side) and
the configuration; each style is one class: ``walk.WalkTeacher``, ``guide.GuideTeacher``,
``novice.NoviceTeacher``. ``make_teacher`` builds the one a ``TeacherConfig`` names.
"""

from __future__ import annotations

from typing import Any

from .base import (
    BorderPath,
    Colour,
    Corner,
    NoviceConfig,
    Teacher,
    TeacherConfig,
    TeacherOutput,
    TeacherPhase,
    TeacherStyle,
    ViewCone,
)
from .guide import GuideTeacher
from .novice import NoviceTeacher
from .walk import WalkTeacher

__all__ = [
    "BorderPath",
    "Colour",
    "Corner",
    "GuideTeacher",
    "NoviceConfig",
    "NoviceTeacher",
    "Teacher",
    "TeacherConfig",
    "TeacherOutput",
    "TeacherPhase",
    "TeacherStyle",
    "ViewCone",
    "WalkTeacher",
    "make_teacher",
]

_STYLES: dict[TeacherStyle, type[Teacher]] = {
    TeacherStyle.WALK: WalkTeacher,
    TeacherStyle.GUIDE: GuideTeacher,
    TeacherStyle.NOVICE: NoviceTeacher,
}


def make_teacher(config: TeacherConfig, *args: Any, **kwargs: Any) -> Teacher:
    """The teacher of ``config.style``; the other arguments are ``Teacher``'s."""
    return _STYLES[config.style](config, *args, **kwargs)
