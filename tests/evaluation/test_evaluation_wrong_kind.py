"""A closed border that the session learned as a line is a failed trial, not an error."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from virtual_borders.core.border import KeepOffSide
from virtual_borders.core.kinds.wall import Wall
from virtual_borders.evaluation.trials import Method, _score_border


def test_a_line_learned_for_a_closed_border_scores_as_a_wrong_side() -> None:
    # In the first full three-style run, six novice trials whose recording ended 1 m or more from
    # its start became walls, and scoring them raised AttributeError ('Wall' has no 'side').
    wall = Wall(np.array([[1.0, 1.0], [3.0, 1.0]]))
    result = SimpleNamespace(ground_truth=None, prior=None, scenario=SimpleNamespace(keep_off=KeepOffSide.INSIDE))
    score = _score_border(wall, Method.PAPER, result, (0.99, 0.0, 0.0))
    assert not score.ok
    assert score.cause == "wrong_side"
    assert "learned a wall" in score.reason
    assert score.region_iou == 0.0 and score.jaccard == 0.99
