"""Teaching open curves (teaching/curves.py): open or closed, wall or split from where red is
shown, and the ambiguous cases that fail with a reason."""

from __future__ import annotations

import numpy as np
import pytest
from kinds_helpers import lab_with_door

from virtual_borders import Split, Wall
from virtual_borders.errors import ConfigError
from virtual_borders.sim.lab import build_lab
from virtual_borders.teaching.curves import (
    LineRules,
    continued,
    distance_to_line,
    is_open_curve,
    line_border,
    line_from_path,
)

RULES = LineRules()
ACROSS = np.array([[2.0, 0.4], [2.0, 3.1]])  # across the lab, 0.4 m short of both walls


def test_open_or_closed_by_the_distance_of_the_ends() -> None:
    assert is_open_curve([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]])
    assert not is_open_curve([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.2, 0.5]])  # 0.54 m apart
    assert not is_open_curve([[0.0, 0.0]])


def test_a_short_nearly_straight_recording_is_an_open_line_and_a_short_loop_is_not() -> None:
    """A wall across a gap records 0.3-0.6 m; a loop that stops short of its start is far from
    straight. Jitter within the simplification tolerance does not count against straightness."""
    x = np.linspace(0.0, 0.45, 37)
    jitter = 0.01 * np.sin(40.0 * x)
    assert is_open_curve(np.column_stack([x, jitter]))  # 0.45 m, nearly straight
    assert not is_open_curve([[0.0, 0.0], [0.2, 0.0]])  # under short_open_m: no line at all
    # 0.5 m apart, but after 1.4 m of walking round: a loop not closed, not a line.
    loop = [[0.0, 0.0], [0.6, 0.0], [0.6, 0.5], [0.3, 0.4]]
    assert not is_open_curve(loop)
    assert is_open_curve(loop, LineRules(straight_fraction=0.3))  # the fraction is what tells them apart
    assert is_open_curve([[0.0, 0.0], [0.45, 0.0]], RULES)
    assert not is_open_curve([[0.0, 0.0], [0.45, 0.0]], LineRules(short_open_m=0.5))
    with pytest.raises(ConfigError, match="straight_fraction"):
        LineRules(straight_fraction=1.5)


def test_red_beside_the_line_teaches_a_split_of_the_room() -> None:
    grid = build_lab().grid
    made = line_border(ACROSS, (1.0, 1.5), grid, RULES, value=100, source="teaching")
    assert isinstance(made, Split)
    region = made.region(grid)
    centres = grid.world_from_cell(np.argwhere(region)[:, ::-1])
    assert (centres[:, 0] < 2.0).all() and region.sum() > 4000
    # The other side from a point on the right.
    right = line_border(ACROSS, (3.0, 1.5), grid, RULES)
    assert isinstance(right, Split) and not (right.region(grid) & region).any()


@pytest.mark.parametrize("red", [(3.1, 1.65), (3.05, 2.05)])  # on the line; straight on from its end
def test_red_on_the_line_teaches_a_wall_extended_to_the_jambs(red: tuple[float, float]) -> None:
    grid = lab_with_door()
    line = np.array([[3.05, 1.4], [3.05, 1.9]])
    made = line_border(line, red, grid, RULES)
    assert isinstance(made, Wall)
    assert made.extension is not None and made.extension.start is not None and made.extension.end is not None
    assert made.width == RULES.wall_width_m


def test_red_beyond_an_end_but_to_one_side_is_a_split() -> None:
    # 0.2 m past the line's end and 0.8 m to its right: the full line (continued straight on)
    # has it clearly on one side.
    made = line_border(ACROSS, (2.8, 3.3), build_lab().grid, RULES)
    assert isinstance(made, Split)


@pytest.mark.parametrize(
    ("point", "others", "words"),
    [
        ((1.7, 1.5), (), "neither on it nor clearly on one side"),
        ((2.3, 0.1), (), "neither on it nor clearly"),  # beyond an end, near the continuation
        ((2.05, 1.5), [("robot", np.array([1.2, 1.5]))], "disagree"),
        ((1.0, 1.5), [("robot", np.array([2.02, 1.5]))], "disagree"),
        ((1.0, 1.5), [("robot", np.array([3.0, 1.5]))], "different sides"),
    ],
)
def test_ambiguous_indications_fail_with_a_reason(
    point: tuple[float, float], others: list[tuple[str, np.ndarray]], words: str
) -> None:
    made = line_border(ACROSS, point, build_lab().grid, RULES, others=others)
    assert isinstance(made, str) and words in made
    assert "teach the line again" in made


def test_a_split_that_leaks_fails_and_one_without_a_map_is_refused() -> None:
    grid = build_lab().grid
    short = LineRules(extend_m=0.1)
    made = line_border(ACROSS, (1.0, 1.5), grid, short)
    assert isinstance(made, str) and "leaks" in made
    assert "needs the map" in str(line_border(ACROSS, (1.0, 1.5), None, RULES))


def test_line_helpers() -> None:
    line = line_from_path(np.column_stack([np.linspace(0, 2, 50), np.zeros(50)]), 0.02)
    np.testing.assert_allclose(line, [[0.0, 0.0], [2.0, 0.0]])
    assert distance_to_line(line, (1.0, 0.5)) == pytest.approx(0.5)
    assert distance_to_line(line, (7.0, 0.3)) == pytest.approx(0.3)  # the continuation counts
    full = continued(line)
    assert len(full) == 4 and full[0, 0] < -50 and full[-1, 0] > 50
    with pytest.raises(ConfigError, match="side_margin_m"):
        LineRules(on_line_m=0.5, side_margin_m=0.4)
