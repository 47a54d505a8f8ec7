"""One error hierarchy: every user mistake is a ``VirtualBordersError`` with a one-line message."""

from __future__ import annotations


class VirtualBordersError(Exception):
    """Base of every error the project raises on purpose (bad input, impossible request)."""


class MapFileError(VirtualBordersError):
    """A map YAML or image is missing, malformed or inconsistent."""


class BorderError(VirtualBordersError):
    """A border polygon or seed is unusable (too few points, no area, not finite)."""


class RegistryError(VirtualBordersError):
    """The border registry file is malformed or does not belong to the map."""


class TeachingError(VirtualBordersError):
    """A teaching session was used wrongly or could not produce a border."""


class OutputError(VirtualBordersError):
    """An output file or folder cannot be written (exists as a file, no permission, disk full)."""


class ConfigError(VirtualBordersError):
    """A configuration, scenario or calibration file has a missing or bad key."""


class CalibrationError(ConfigError):
    """A camera calibration file is missing keys or has malformed matrices."""
