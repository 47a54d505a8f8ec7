"""The HRI contract, re-exported: it lives beside the teaching session (``teaching.hri``)."""

from __future__ import annotations

from ..teaching.hri import HumanRobotInterface, ImageMark, ImageObservation, InterfaceOutput, Target

__all__ = ["HumanRobotInterface", "ImageMark", "ImageObservation", "InterfaceOutput", "Target"]
