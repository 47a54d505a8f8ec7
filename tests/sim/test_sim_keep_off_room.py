"""Showing the side of a small area the robot stands in: the robot backs away as the person
puts the cube down deep in the area, so the side is certain (before, the person could only put
it down near the border, out of the robot's way, and the teaching failed as uncertain)."""

from __future__ import annotations

from virtual_borders.evaluation.dataset import load_dataset
from virtual_borders.evaluation.pipeline import select_maps
from virtual_borders.evaluation.trials import Method, TrialTask, run_task
from virtual_borders.teaching.config import BorderSource, KeepOffMethod


def test_a_walked_small_keep_off_area_with_the_robot_inside_it_is_taught() -> None:
    # The 1.2 m x 0.8 m border walked from its fourth start: the robot, 0.5 m behind the cube,
    # ends the loop in the middle of the area.
    m = select_maps(load_dataset(), ["4"])[0]
    rec = run_task(TrialTask("main", "walk", m, 4, {"teacher": {"style": "walk"}}))
    assert rec.success and rec.cause == "done", rec.reason
    assert rec.score(Method.of(BorderSource.FUSED, KeepOffMethod.EXACT)).region_iou > 0.85
