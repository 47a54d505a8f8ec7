"""The sensitivity sweep and the noise-source ablation: which task runs under which overrides.

Both rerun the first trial(s) of every map with scenario overrides, so that each level is
compared with the others on the same start poses and seeds (paired), and the default level is
the very same trial as in the main run (``run_tasks`` runs equal tasks once).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from ..sim.noise import LocalizationNoise
from ..sim.teacher import TeacherConfig
from .dataset import DatasetMap, deep_merge
from .trials import TrialTask

# Localization error levels of the sweep (sigma per axis, m); the heading error scales with it
# as in the simulator's default (1.5 deg at 3 cm).
SWEEP_SIGMA_XY_M: tuple[float, ...] = (0.0, 0.015, 0.03, 0.06, 0.09)
# Lead distances (m): above the controller's 0.5 m stop distance, or the robot never moves off.
SWEEP_LEAD_M: tuple[float, ...] = (0.65, 0.8, 1.0, 1.2, 1.5)
DEFAULT_SIGMA_XY_M = LocalizationNoise().sigma_xy_m
DEFAULT_SIGMA_THETA_DEG = LocalizationNoise().sigma_theta_deg
DEFAULT_LEAD_M = TeacherConfig().lead_m


def localization_overrides(sigma_xy_m: float) -> dict[str, Any]:
    theta = DEFAULT_SIGMA_THETA_DEG * sigma_xy_m / DEFAULT_SIGMA_XY_M
    return {"noise": {"localization": {"sigma_xy_m": float(sigma_xy_m), "sigma_theta_deg": float(theta)}}}


def sweep_tasks(maps: Sequence[DatasetMap], trials_per_map: int = 1) -> list[TrialTask]:
    """Accuracy against localization error and against the teacher's lead distance: the first
    ``trials_per_map`` trials of every map at each level (the same trials at every level, so the
    comparison is paired)."""
    out = []
    for m in maps:
        for t in m.trials[:trials_per_map]:
            for s in SWEEP_SIGMA_XY_M:
                out.append(TrialTask("sweep", f"localization sigma {100 * s:g} cm", m, t.index,
                                     localization_overrides(s) if s != DEFAULT_SIGMA_XY_M else {},
                                     {"sigma_xy_m": s}))
            for lead in SWEEP_LEAD_M:
                out.append(TrialTask("sweep", f"lead {lead:g} m", m, t.index,
                                     {"teacher": {"lead_m": float(lead)}} if lead != DEFAULT_LEAD_M else {},
                                     {"lead_m": lead}))
    return out


NO_LOCALIZATION: dict[str, Any] = {"noise": {"localization": {"sigma_xy_m": 0.0, "sigma_theta_deg": 0.0}}}
NO_ODOMETRY: dict[str, Any] = {
    "noise": {"odometry": {"alpha1": 0.0, "alpha2": 0.0, "alpha3": 0.0, "alpha4": 0.0}}
}
NO_TEACHER: dict[str, Any] = {
    "teacher": {"placement_noise_m": 0.0, "face_angle_noise_deg": 0.0, "keep_off_noise_m": 0.0}
}
NO_CAMERA: dict[str, Any] = {
    "camera": {"pixel_noise_std": 0.0, "lighting_gain_std": 0.0, "lighting_offset_std": 0.0, "vignetting": 0.0}
}


def _merged(*parts: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for p in parts:
        out = deep_merge(out, p)
    return out


# Which error source costs how much: each row switches one source off (or all of them).
ABLATION_CONFIGS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("all noise (default)", {}),
    ("no localization error", NO_LOCALIZATION),
    ("no odometry noise", NO_ODOMETRY),
    ("no teacher placement/face noise", NO_TEACHER),
    ("no camera pixel/lighting noise", NO_CAMERA),
    ("only localization error", _merged(NO_ODOMETRY, NO_TEACHER, NO_CAMERA)),
    ("no noise at all", _merged(NO_LOCALIZATION, NO_ODOMETRY, NO_TEACHER, NO_CAMERA)),
)


def ablation_tasks(maps: Sequence[DatasetMap], trials_per_map: int = 1) -> list[TrialTask]:
    """The first ``trials_per_map`` trials of every map under each ``ABLATION_CONFIGS`` row."""
    return [
        TrialTask("ablation", label, m, t.index, overrides)
        for label, overrides in ABLATION_CONFIGS
        for m in maps
        for t in m.trials[:trials_per_map]
    ]


# Teacher paces of the pace sweep (m/s), for WALK and NOVICE.
PACE_LEVELS_M_S: tuple[float, ...] = (0.1, 0.2, 0.3, 0.4, 0.5)
PACE_STYLES: tuple[str, ...] = ("walk", "novice")
DEFAULT_PACE_M_S = TeacherConfig().speed_m_s


def pace_overrides(style: str, pace_m_s: float) -> dict[str, Any]:
    """The teacher overrides of one pace level. WALK walks at the pace; NOVICE's pace wanders in
    0.5..1.5 x the level (its default range, 0.1..0.5 m/s, is centred on 0.3 m/s). WALK's default
    pace gives the main run's overrides exactly, so that trial is not run twice."""
    teacher: dict[str, Any] = {"style": style}
    if style == "novice":
        teacher["novice"] = {"speed_min_m_s": 0.5 * pace_m_s, "speed_max_m_s": 1.5 * pace_m_s}
    elif pace_m_s != DEFAULT_PACE_M_S:
        teacher["speed_m_s"] = float(pace_m_s)
    return {"teacher": teacher}


def pace_tasks(maps: Sequence[DatasetMap], trials_per_map: int = 1,
               styles: Sequence[str] = PACE_STYLES) -> list[TrialTask]:
    """The first ``trials_per_map`` trials of every map at every pace level, per style (config
    ``"<style> <pace> m/s"``, params ``pace_m_s``)."""
    return [
        TrialTask("pace", f"{style} {v:g} m/s", m, t.index, pace_overrides(style, v), {"pace_m_s": v})
        for style in styles
        for v in PACE_LEVELS_M_S
        for m in maps
        for t in m.trials[:trials_per_map]
    ]
