"""The Markdown report of an evaluation, composed of the tables in ``tables``. It states every
target with met or missed, and says so in words when one is missed."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from .report import PAPER_JACCARD_AVG, PAPER_JACCARD_MAX, PAPER_JACCARD_MIN, all_targets
from .tables import (
    config_table,
    failures_table,
    pace_table,
    per_map_table,
    style_table,
    targets_table,
    teaching_time_table,
)
from .trials import OUR_METHOD, PAPER_METHOD, Method, TrialRecord

STYLE_TEXT = {
    "walk": "walks along the border line with the cube on it at a steady pace (0.2 m/s by default), waits while the "
            "robot lags (more than the lead distance, 0.8 m, away or about to lose the cube from view) and walks on "
            "past the start until the robot stands on it. The robot chases the cube and stops 0.5 m short of it, so "
            "its own path cuts the corners.",
    "guide": "leads the robot round every corner: carries the cube past the corner, lets the robot stop on the "
             "corner and swings the cube round it onto the next edge, so the robot's path is accurate and the "
             "marker trail bulges at the corners.",
    "novice": "an unpractised person: walks the border like `walk`, but the pace wanders between 0.1 and 0.5 m/s, "
              "with pauses; the cube is carried at a height wandering from the floor to the top of the camera's "
              "view; it is hidden for 0.5-2 s now and then (legs, furniture) while the person walks on; at sharp "
              "corners the person overshoots by 0.15-0.4 m half the time and comes back.",
}


def _section_intro(by_style: Mapping[str, Sequence[TrialRecord]], run: Mapping[str, Any]) -> list[str]:
    out = ["# Evaluation: teaching by three teacher styles, in simulation\n"]
    n = sum(len(v) for v in by_style.values())
    first = next(iter(by_style.values()), [])
    n_maps = len({r.map_name for r in first})
    maps = list(run.get("maps", ["lab"]))
    where = ("in the built-in 6.1 m x 3.5 m lab at 2.5 cm per cell" if maps == ["lab"] else
             "on the maps " + ", ".join("the built-in lab" if m == "lab" else f"`{m}`" for m in maps))
    out.append(
        f"{n} simulated teachings: {n_maps} borders x {len(first) // max(1, n_maps)} trials (start poses and "
        f"seeds) x {len(by_style)} teacher style(s), {where}, with the "
        f"`{run.get('interface', 'markers')}` interface: the real ArUco marker detection, teaching session, "
        "follow controller and recorder run on rendered 640 x 480 camera frames (walls and furniture, extruded "
        "to 0.5 m, hide the cube), and the session only ever sees the *estimated* pose (odometry drift plus an "
        "amcl-like 3 cm / 1.5° localization error), never the true one. Defaults throughout; nothing is tuned to "
        "these trials.\n")
    for style in by_style:
        out.append(f"- `{style}`: " + STYLE_TEXT.get(style, style))
    out.append("")
    out.append(f"Command: `{run.get('command', 'vborders evaluate')}`\n")
    wall = run.get("main_wall_time_s")
    if wall is not None:
        out.append(
            f"**Wall time of the {n} main trials: {wall:.0f} s ({wall / 60:.1f} min)** with {run.get('workers', '?')} "
            f"worker processes on {run.get('cpu_count', '?')} CPUs ({run.get('simulated_s', math.nan):.0f} simulated "
            f"seconds, {run.get('real_time_factor', math.nan):.1f}x real time per worker); the pace sweep and other "
            f"studies took {run.get('extra_wall_time_s', 0):.0f} s more.\n")
        load = run.get("load_average")
        if load and all(x is not None for x in load):
            out.append(f"The machine's 1-minute load average was {load[0]:.1f} at the start and {load[1]:.1f} at the "
                       f"end of the main trials ({run.get('cpu_count', '?')} CPUs): a load above the CPU count slows "
                       "every worker and every wall-time and speed figure above by about load / CPUs.\n")
    out.append(f"*Default* = `{OUR_METHOD.value}`, what a user gets with the default settings (the targets are "
               f"for it). *Paper* = `{PAPER_METHOD.value}`, the paper's robot path with its keep-off rule. All "
               "border source x keep-off combinations are built from the *same* recording of each trial, so "
               "their differences are paired.\n")
    return out


def render_report(
    by_style: Mapping[str, Sequence[TrialRecord]],
    pace: Sequence[TrialRecord] = (),
    sweep: Sequence[TrialRecord] = (),
    ablation: Sequence[TrialRecord] = (),
    run: Mapping[str, Any] | None = None,
    pictures: Mapping[str, str] | None = None,
) -> str:
    """The report. ``pictures`` maps a role (accuracy, gallery, dataset, pace, teaching_time)
    to a file name beside the report."""
    run = run or {}
    pictures = pictures or {}
    out = _section_intro(by_style, run)
    add = out.append

    targets = all_targets(by_style, pace, run)
    missed = [t for t in targets if t.met is False]
    add("## Targets\n")
    add(targets_table(targets))
    add("")
    if missed:
        add(f"**{len(missed)} of {len(targets)} targets are missed:** " + "; ".join(
            f"{t.name} ({t.measured}, wanted {t.wanted})" for t in missed) + ".\n")
    else:
        add(f"All {len(targets)} targets are met.\n")

    add("## Every method under every teacher style\n")
    add("paper-Jaccard: cells equal in the posterior and the ground truth over all cells of the map (the paper's "
        f"figure; the paper reports {100 * PAPER_JACCARD_AVG:.1f} % on average, {100 * PAPER_JACCARD_MIN:.1f}–"
        f"{100 * PAPER_JACCARD_MAX:.1f} %). Region IoU: the IoU of the border's own region over the prior's free "
        "cells, T = the free cells inside the true polygon, L = the cells newly occupied (keep-off area) or still "
        "free inside the learned border (working area). A failed trial (any trial that does not end done with the "
        "true side: session failure, collision, time limit, wrong side) is scored with the unchanged map and "
        "counts in every mean and min; the cause columns count them.\n")
    add("The *localization floor* is the same trials scored with the teacher's true cube path (while the session "
        "recorded) moved onto the true border and put through the same localization error the session saw, made "
        "into a polygon the way the session makes one, with the true side: what perfect following, perfect "
        "perception and a person exactly on the line would learn. "
        "*gap to floor* is the method's mean region IoU minus the floor's, trial by trial.\n")
    add(style_table(by_style))
    add("")
    if "accuracy" in pictures:
        add(f"![region IoU per border]({pictures['accuracy']})\n")

    add("## Failed trials (default method)\n")
    add(failures_table(by_style, OUR_METHOD))
    add("")

    for style, recs in by_style.items():
        add(f"## Per border, `{style}` (default method)\n")
        add(per_map_table(recs, OUR_METHOD))
        add("")
    if "gallery" in pictures:
        add(f"![learned borders]({pictures['gallery']})\n")

    if pace:
        add("## Teacher pace\n")
        add("The first trial of every border at each pace (paired: same start poses and seeds). `walk` walks at the "
            "pace; `novice`'s pace wanders in 0.5–1.5 x the level.\n")
        add(pace_table(pace, OUR_METHOD))
        add("")
        if "pace" in pictures:
            add(f"![pace sweep]({pictures['pace']})\n")

    add("## Teaching time\n")
    add("From entering Record to done, as the paper measures it (the paper: 59 s at 4 m, 176 s at 13 m).\n")
    add(teaching_time_table(by_style))
    add("")
    if "teaching_time" in pictures:
        add(f"![teaching time]({pictures['teaching_time']})\n")

    methods = [OUR_METHOD, PAPER_METHOD] if OUR_METHOD != PAPER_METHOD else [OUR_METHOD]
    if sweep:
        add("## Sensitivity: localization error and lead distance (first style)\n")
        add(config_table(sweep, methods))
        add("")
    if ablation:
        add("## Which noise sources make the error (first style)\n")
        add(config_table(ablation, [*methods, Method.PATH_EXACT] if Method.PATH_EXACT not in methods else methods))
        add("")

    add("## The dataset\n")
    add("Ten borders of 4, 5, …, 13 m (perimeters exact to 1 mm), five of them non-convex (L, T, notch, U), "
        "five keep-off areas (inside) and five working areas (outside); every border point at least 0.35 m from "
        "furniture and walls; five start poses per border on free floor. Files: "
        "`src/virtual_borders/data/evaluation/*.yaml` (regenerate with `vborders dataset DIR`).\n")
    if "dataset" in pictures:
        add(f"![dataset]({pictures['dataset']})\n")
    add("## Reproduce\n")
    add("```sh\nvborders evaluate --full --out docs/evaluation   # this report: three styles + the pace sweep\n"
        "vborders evaluate --teacher novice --out out/eval  # one style\n"
        "vborders evaluate --quick --out out/eval-quick    # 2 trials, a smoke run\n```\n")
    add("Everything except the wall times is determined by the scenario seeds: the same command gives the same "
        "`results.csv` apart from the `wall_time_s` column, whatever the number of workers.\n")
    env = run.get("environment")
    if env:
        add("Environment: " + ", ".join(f"{k} {v}" for k, v in env.items()) + ".\n")
    return "\n".join(out).rstrip() + "\n"
