"""Simulator subcommands: ``simulate`` (one scenario file) and ``demo`` (the carpet in the lab)."""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

from . import web

DEMO_OUT = Path("out/demo")


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "simulate",
        help="run one simulated teaching from a scenario file",
        description=(
            "Run the teaching stack (marker interface on rendered camera frames, state machine, "
            "controller, recorder) in the simulator on SCENARIO.yaml and write the posterior map, "
            "the border registry, a Nav2 keepout mask, result.json and result.png into DIR."
        ),
    )
    p.add_argument("scenario", type=Path, metavar="SCENARIO.yaml", help="the scenario file")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    p.add_argument("--seed", type=int, help="override the scenario's seed")
    p.add_argument("--trial", type=int, metavar="K",
                   help="run trial K (1-based) of the scenario's `trials` list: its start pose and seed")
    p.add_argument("--animation", action="store_true", help="also write teaching.gif")
    p.add_argument("--progress", action="store_true", help="show a progress bar")
    web.add_web_args(p)
    p.set_defaults(func=cmd_simulate)

    d = sub.add_parser(
        "demo",
        help="teach a border around the carpet of the simulated lab, end to end",
        description=(
            "Teach a keep-off area around the carpet of the built-in 6.1 m x 3.5 m lab: a simulated "
            "person shows the marker cube, the robot's camera frames are rendered and the real "
            "ArUco interface, state machine and controller run on them. Prints the metrics and "
            "writes the maps, result.json, result.png and teaching.gif into DIR."
        ),
    )
    d.add_argument("--out", type=Path, default=DEMO_OUT, metavar="DIR", help=f"output folder (default {DEMO_OUT})")
    d.add_argument("--no-animation", action="store_true", help="skip the GIF (saves a few seconds)")
    web.add_web_args(d)
    d.set_defaults(func=cmd_demo)


def cmd_simulate(args: argparse.Namespace) -> int:
    from ..errors import ConfigError
    from ..sim.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    if args.trial is not None:
        scenario = scenario.with_trial(args.trial)
        scenario = dataclasses.replace(scenario, name=f"{scenario.name}_t{args.trial}")
    if args.seed is not None:
        if args.seed < 0:
            raise ConfigError(f"argument --seed: expected an integer >= 0, got {args.seed}")
        scenario = dataclasses.replace(scenario, seed=args.seed)
    if args.web:
        return web.run_web(scenario, args)
    return _run(scenario, args.out, animation=args.animation, progress=args.progress)


def cmd_demo(args: argparse.Namespace) -> int:
    from ..sim.scenario import demo_scenario

    if args.web:
        return web.run_web(demo_scenario(), args)
    return _run(demo_scenario(), args.out, animation=not args.no_animation, progress=True)


def _run(scenario: Any, out: Path, animation: bool, progress: bool) -> int:
    from ..io.atomic import check_dir_creatable
    from ..sim.outputs import write_trial
    from ..sim.runner import run_scenario

    # Checked before the run (a bad --out must not cost the simulation), created only after it
    # (a scenario refused on the way must leave no empty folder).
    check_dir_creatable(out)
    bar = _progress_bar(scenario.name) if progress else None
    finished = False
    try:
        result = run_scenario(
            scenario,
            progress=bar.update if bar is not None else None,
            animation_every_s=0.8 if animation else None,
        )
        finished = result.success
    finally:
        if bar is not None:
            bar.close(finished)
    files = write_trial(result, out, created=time.time(), animation=animation)
    _print_summary(result, files)
    return 0 if result.success else 1


class _Bar:
    """tqdm over the teacher's progress (percent), with the teaching state and simulated time."""

    def __init__(self, name: str) -> None:
        from tqdm import tqdm

        self._name = name
        self._bar = tqdm(
            total=100,
            desc=f"teaching {name}",
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}",
            file=sys.stderr,
            dynamic_ncols=True,
            mininterval=0.2,
        )
        self._done = 0

    def update(self, p: Any) -> None:
        self._bar.set_description_str(
            f"teaching {self._name} [{p.state.name.lower():>8}, sim {p.sim_time_s:5.1f} s]", refresh=False
        )
        pct = round(100 * p.fraction)
        if pct > self._done:
            self._bar.update(pct - self._done)
            self._done = pct
        else:
            self._bar.refresh()

    def close(self, finished: bool = False) -> None:
        if finished and self._done < 100:
            self._bar.update(100 - self._done)
        self._bar.close()


def _progress_bar(name: str) -> _Bar | None:
    try:
        return _Bar(name)
    except ImportError:
        return None


def _print_summary(result: Any, files: dict[str, Path]) -> None:
    r = result
    status = "success" if r.success else "FAILED"
    print(f"{r.scenario.name}: {status} ({r.reason})")
    if r.border is not None:
        dev = r.border_deviation_m
        print(f"  Jaccard (paper: equal cells / all cells)  {100 * r.jaccard:6.2f} %")
        print(f"  IoU of the kept-off cells                 {100 * r.iou:6.2f} %")
        print(f"  border deviation mean / max               {100 * dev[0]:6.2f} / {100 * dev[1]:.2f} cm")
        t, length = r.teaching_time_s, r.border_length_m
        print(f"  teaching time (Record -> done)            {t:6.1f} s for a {length:.2f} m border")
        side = "correct" if r.side_correct else "WRONG"
        from ..core.border import Border
        from ..core.kinds import spec_of

        b = r.border
        kept = b.side.value if isinstance(b, Border) else f"{b.kind}, {spec_of(b).summary(b)['side']}"
        print(f"  keep-off side                             {kept} ({side})")
    print(
        f"  simulated {r.sim_time_s:.1f} s in {r.wall_time_s:.1f} s wall ({r.real_time_factor:.1f}x real time, "
        f"{r.timing.frames} camera frames)"
    )
    width = max(len(k) for k in files)
    for role, path in files.items():
        print(f"  {role:<{width}}  {path}")
