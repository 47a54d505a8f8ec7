"""The NOVICE teacher: uneven pace with pauses, a carried cube of varying height, hidden spells,
overshot corners; it still finishes the border with a follower (no deadlock)."""

from __future__ import annotations

import numpy as np
import pytest
from test_sim_teacher import CUBE, IDS, VIEW, _follow

from virtual_borders.core.border import KeepOffSide
from virtual_borders.core.geometry import Pose2D
from virtual_borders.errors import ConfigError
from virtual_borders.sim.teacher import (
    NoviceConfig,
    NoviceTeacher,
    TeacherConfig,
    TeacherPhase,
    TeacherStyle,
    make_teacher,
)

SQUARE = np.array([[2.0, 1.0], [3.6, 1.0], [3.6, 2.2], [2.0, 2.2]])


def _novice(seed: int) -> NoviceTeacher:
    t = make_teacher(TeacherConfig(style=TeacherStyle.NOVICE), SQUARE, KeepOffSide.INSIDE, CUBE, IDS, VIEW,
                     np.random.default_rng(seed))
    assert isinstance(t, NoviceTeacher)
    return t


def test_novice_habits_stay_within_their_documented_ranges() -> None:
    teacher = _novice(11)
    nc = teacher.config.novice
    paces = []
    orig = teacher._update_style

    def spy(t: float, dt: float) -> None:
        orig(t, dt)
        paces.append(teacher._pace())

    teacher._update_style = spy  # type: ignore[method-assign]
    log = _follow(teacher, Pose2D(1.0, 1.0, 0.0), 150.0)
    assert teacher.phase is TeacherPhase.HOLD  # finished the loop and showed the side
    moving = [p for p in paces if p > 0]
    assert min(moving) >= nc.speed_min_m_s - 1e-9 and max(moving) <= nc.speed_max_m_s + 1e-9
    assert max(moving) - min(moving) > 0.15  # the pace does vary
    assert any(p == 0 for p in paces)  # and the person pauses
    carried = [(pose, s.cube) for _, pose, s in log if s.cube is not None and s.phase is TeacherPhase.RECORD]
    heights = np.array([c.z for _, c in carried])
    half = 0.5 * CUBE.size_m
    assert heights.min() >= half - 1e-9 and heights.max() <= nc.height_max_m + 1e-9
    assert heights.max() - heights.min() > 0.1
    for pose, c in carried:  # below the top of the camera's view at its distance
        assert c.z + half <= VIEW.top_height(float(np.hypot(c.x - pose.x, c.y - pose.y))) + 1e-9
    # Hidden spells while carried: 0.5-2 s each (frame-rounded).
    hidden = [s.cube is None for _, _, s in log]
    spells, run = [], 0
    for h in hidden:
        if h:
            run += 1
        elif run:
            spells.append(run / 15)
            run = 0
    assert spells and all(0.5 - 0.1 <= s <= 2.0 + 0.1 for s in spells)
    assert any("overshoots a corner" in what for _, what in teacher.log)


def test_an_overshoot_goes_past_the_corner_and_comes_back() -> None:
    cfg = TeacherConfig(style=TeacherStyle.NOVICE, novice=NoviceConfig(overshoot_probability=1.0, hide_every_s=1e6,
                                                                        pause_every_s=1e6))
    teacher = make_teacher(cfg, SQUARE, KeepOffSide.INSIDE, CUBE, IDS, VIEW, np.random.default_rng(2))
    log = _follow(teacher, Pose2D(1.0, 1.0, 0.0), 150.0)
    xs = np.array([s.cube.x for _, _, s in log if s.cube is not None and s.phase is TeacherPhase.RECORD])
    assert xs.max() > 3.6 + 0.1  # past the first corner (3.6, 1.0) on the way along +x
    assert teacher.phase is TeacherPhase.HOLD


def test_novice_is_reproducible_and_validated() -> None:
    def cubes(seed: int) -> list[tuple[float, float, float] | None]:
        log = _follow(_novice(seed), Pose2D(1.0, 1.0, 0.0), 30.0)
        return [(s.cube.x, s.cube.y, s.cube.z) if s.cube else None for _, _, s in log]

    assert cubes(5) == cubes(5) != cubes(6)
    with pytest.raises(ConfigError, match=r"speed_min_m_s"):
        NoviceConfig(speed_min_m_s=0.6, speed_max_m_s=0.5)
    with pytest.raises(ConfigError, match=r"overshoot_probability"):
        NoviceConfig(overshoot_probability=1.5)


def test_no_orbit_after_an_overshot_corner() -> None:
    """The L of the evaluation's 6 m border, a novice who overshoots every sharp corner. Coming
    back to a corner the robot already stands on, the next point of the line lay at the robot's
    bumper, nearer than the camera sees: held there, the cube was only ever seen at the edge of
    the view, the robot turned after it, and the two circled each other for minutes (this trial
    recorded for 235 s and the loop crossed itself). The person now walks on."""
    from virtual_borders.sim.runner import run_scenario
    from virtual_borders.sim.scenario import scenario_from_dict

    doc = {
        "map": "lab",
        "border": [[3.65, 0.95], [4.55, 0.95], [4.55, 1.65], [3.75, 1.65], [3.75, 2.15], [2.75, 2.15], [2.75, 0.95]],
        "keep_off": "inside",
        "start_pose": [5.6, 2.5, -2.8643],
        "seed": 602,
        "interface": "ideal",
        "teacher": {"style": "novice", "novice": {"overshoot_probability": 1.0}},
        "time_limit_s": 300.0,
    }
    result = run_scenario(scenario_from_dict(doc))
    assert result.success, result.reason
    assert any("overshoots a corner" in e.detail for e in result.events)
    assert result.teaching_time_s is not None and result.teaching_time_s < 120.0, result.teaching_time_s
    assert result.region_iou > 0.85
