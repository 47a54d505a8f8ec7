"""Evaluation subcommands: ``evaluate`` (the paper's protocol in simulation, with the report) and
``dataset`` (regenerate or check the 10 evaluation scenario files)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

DEFAULT_OUT = Path("out/evaluation")


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "evaluate",
        help="reproduce the paper's evaluation (10 borders x 5 trials) in simulation and write a report",
        description=(
            "Run the paper's evaluation protocol in the simulator: 10 borders of 4..13 m in the built-in "
            "lab, TRIALS teachings each from different start poses and seeds, in parallel worker processes, "
            "with rendered camera frames and the real marker interface, under one or all teacher styles. "
            "Every border source x keep-off method is scored on the same trials, with the localization "
            "floor beside it. Writes results.csv, summary.json, report.md and PNG plots into DIR; --pace, "
            "--ablation and --sweep add the pace sweep and the noise-source and sensitivity studies."
        ),
    )
    p.add_argument("--trials", type=int, default=5, help="trials per border (default 5, the paper's)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: one per CPU)")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, metavar="DIR",
                   help=f"output folder (default {DEFAULT_OUT})")
    p.add_argument("--maps", nargs="+", default=[], metavar="MAP",
                   help="only these borders, by name (border_04m) or length (4)")
    p.add_argument("--sweep", action="store_true",
                   help="also sweep the localization error and the teacher's lead distance")
    p.add_argument("--ablation", action="store_true", help="also rerun with each noise source switched off")
    p.add_argument("--full", action="store_true",
                   help="all three teacher styles (the 150 main trials) and the pace sweep: what docs/evaluation "
                   "shows")
    p.add_argument("--pace", action="store_true",
                   help="also sweep the teacher's pace 0.1..0.5 m/s for walk and novice (first trial of each border)")
    p.add_argument("--pace-trials", type=int, default=1, help="trials per border and pace level (default 1)")
    p.add_argument("--sweep-trials", type=int, default=1, help="trials per border and sweep level (default 1)")
    p.add_argument("--ablation-trials", type=int, default=1,
                   help="trials per border and noise configuration (default 1)")
    p.add_argument("--quick", action="store_true", help="a smoke run: 1 trial on the 4 m and 5 m borders only")
    p.add_argument("--dataset", type=Path, default=None, metavar="DIR",
                   help="dataset folder (default: the committed files in virtual_borders/data/evaluation); "
                        "a file's 'map' may name a map_server YAML (relative to the file) instead of the lab")
    p.add_argument("--teacher", choices=("walk", "guide", "novice"), default="walk",
                   help="how the simulated person teaches: walk the border line (default), guide the robot "
                   "round each corner, or novice (an unpractised person: uneven pace, pauses, carried cube, "
                   "hidden now and then, corners overshot)")
    p.add_argument("--all-styles", "--both-styles", dest="all_styles", action="store_true",
                   help="run the main trials under all three teacher styles, --teacher's first (on with --full)")
    p.add_argument("--interface", choices=("markers", "ideal"), default=None,
                   help="the interface of every trial (default: the scenarios', markers); ideal skips rendering")
    p.add_argument("--seed-offset", type=int, default=0, metavar="N",
                   help="add N to every trial's seed: the same borders and start poses with other noise and "
                   "other choices of the simulated person (a held-out check; the report's figures use 0)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--make-dataset", type=Path, default=None, metavar="DIR",
                   help="only write the dataset files into DIR (same as `vborders dataset DIR`)")
    p.set_defaults(func=cmd_evaluate)

    q = sub.add_parser(
        "evaluate-lines",
        help="teach the 11 line borders (walls and splits of the lab, a split of tb3_sandbox, walls of the depot, "
             "walls across two doorways) "
             "and write their table",
        description=(
            "Teach each line border of the evaluation (three splits and two walls across the built-in lab, "
            "a split of the tb3_sandbox arena, three walls across gaps of the depot, walls across a 0.9 m and a "
            "1.2 m doorway of the lab split by a partition) "
            "TRIALS times in the simulator and write lines.md (the table: splits by region IoU, walls by "
            "whether they close their opening and by the line's deviation) and lines.csv into DIR."
        ),
    )
    q.add_argument("--trials", type=int, default=5, help="trials per line border (default 5)")
    q.add_argument("--out", type=Path, default=DEFAULT_OUT, metavar="DIR",
                   help=f"output folder (default {DEFAULT_OUT})")
    q.add_argument("--teacher", choices=("walk", "guide", "novice"), default="walk",
                   help="the simulated person's style")
    q.add_argument("--interface", choices=("markers", "ideal"), default="ideal",
                   help="ideal (default: ground truth, no rendering) or markers (rendered frames, ArUco)")
    q.set_defaults(func=cmd_evaluate_lines)

    d = sub.add_parser(
        "dataset",
        help="regenerate the evaluation's scenario files",
        description=(
            "Make the 10 evaluation borders (perimeters 4..13 m, drivable, 5 start poses each) and write one "
            "scenario file per border into DIR. With --check, compare them with the files already in DIR "
            "(default: the committed dataset) instead of writing."
        ),
    )
    d.add_argument("dir", type=Path, nargs="?", default=None, metavar="DIR", help="folder to write (or check)")
    d.add_argument("--check", action="store_true", help="compare instead of writing; exit 1 on a difference")
    d.set_defaults(func=cmd_dataset)


def cmd_dataset(args: argparse.Namespace) -> int:
    from ..errors import ConfigError
    from ..evaluation.dataset import dataset_files, make_dataset, packaged_dataset_dir, write_dataset

    if args.check:
        folder = args.dir or packaged_dataset_dir()
        expected = dataset_files(make_dataset())
        bad = []
        for name, text in expected.items():
            f = folder / name
            if not f.is_file() or f.read_text(encoding="utf-8") != text:
                bad.append(name)
        extra = sorted(p.name for p in folder.glob("*.yaml") if p.name not in expected)
        for name in bad:
            print(f"{folder / name}: differs from the generator's output", file=sys.stderr)
        for name in extra:
            print(f"{folder / name}: not made by the generator", file=sys.stderr)
        if bad or extra:
            return 1
        print(f"{folder}: the {len(expected)} dataset files match the generator")
        return 0
    if args.dir is None:
        raise ConfigError("argument DIR: expected the folder to write the dataset into (or --check)")
    for path in write_dataset(args.dir):
        print(path)
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    from ..errors import ConfigError
    from ..evaluation.pipeline import ALL_STYLES, EvaluationOptions, command_line, evaluate
    from ..sim.teacher import TeacherStyle

    if args.make_dataset is not None:
        return cmd_dataset(argparse.Namespace(dir=args.make_dataset, check=False))
    for name in ("trials", "sweep_trials", "ablation_trials", "pace_trials"):
        if getattr(args, name) < 1:
            flag = "--" + name.replace("_", "-")
            raise ConfigError(f"argument {flag}: expected an integer >= 1, got {getattr(args, name)}")
    trials, maps = args.trials, tuple(args.maps)
    if args.quick:
        trials, maps = 1, maps or ("4", "5")
    first = TeacherStyle(args.teacher)
    styles = (first, *(s for s in ALL_STYLES if s is not first)) if args.all_styles or args.full else (first,)
    options = EvaluationOptions(
        out=args.out,
        trials=trials,
        workers=args.workers,
        maps=maps,
        sweep=args.sweep,
        ablation=args.ablation,
        sweep_trials=args.sweep_trials,
        ablation_trials=args.ablation_trials,
        dataset_dir=args.dataset,
        progress=not args.no_progress,
        plots=not args.no_plots,
        command=command_line(),
        styles=styles,
        pace=args.pace or args.full,
        pace_trials=args.pace_trials,
        overrides={"interface": args.interface} if args.interface else {},
        seed_offset=args.seed_offset,
    )
    result = evaluate(options)
    _print_headline(result.summary, result.main_wall_time_s, len(result.main))
    width = max(len(k) for k in result.files)
    for role, path in result.files.items():
        print(f"  {role:<{width}}  {path}")
    return 0


def _print_headline(summary: dict[str, Any], wall: float, n: int) -> None:
    def num(x: float | None, scale: float = 1.0, digits: int = 3) -> str:
        return "  —  " if x is None else f"{scale * x:.{digits}f}"

    default = summary["methods"]["default"]
    print(f"{n} main trials in {wall:.0f} s wall")
    print("  teacher   paper-Jaccard %  region IoU mean   min    floor   failed")
    for style, block in summary["styles"].items():
        b = block["methods"][default]
        f = block["floor"]["region_iou"]
        print(f"  {style:<8}  {num(b['jaccard']['mean'], 100, 2):>15}  {num(b['region_iou']['mean']):>15}  "
              f"{num(b['region_iou']['min'])}  {num(f['mean'])}  {b['failed']:>6}")
    missed = [t for t in summary["targets"] if t["met"] is False]
    print(f"  targets: {len(summary['targets']) - len(missed)} of {len(summary['targets'])} met"
          + (": missed " + "; ".join(f"{t['name']} ({t['measured']})" for t in missed) if missed else ""))


def cmd_evaluate_lines(args: argparse.Namespace) -> int:
    import csv
    import io

    from ..errors import ConfigError
    from ..evaluation.lines import evaluate_lines, line_table
    from ..io.atomic import atomic_write_text, ensure_dir

    if args.trials < 1:
        raise ConfigError(f"argument --trials: expected a number >= 1, got {args.trials}")
    out = ensure_dir(args.out)
    rows = evaluate_lines(
        trials=args.trials, interface=args.interface, style=args.teacher,
        progress=lambda r: print(f"{r.border} #{r.trial}: {'ok' if r.success else r.reason}", file=sys.stderr),
    )
    table = line_table(rows)
    atomic_write_text(out / "lines.md", "# Line borders\n\n" + table)
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["border", "kind", "trial", "success", "learned_kind", "region_iou", "closed",
                "deviation_mean_m", "deviation_max_m", "sim_time_s", "reason"])
    for r in rows:
        dev = r.deviation_m or (None, None)
        w.writerow([r.border, r.kind, r.trial, r.success, r.learned_kind, f"{r.region_iou:.4f}", r.closed,
                    dev[0], dev[1], f"{r.sim_time_s:.1f}", r.reason])
    atomic_write_text(out / "lines.csv", buf.getvalue())
    print(table)
    print(f"wrote {out / 'lines.md'} and {out / 'lines.csv'}")
    return 0
