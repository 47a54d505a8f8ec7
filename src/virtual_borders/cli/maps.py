"""Map subcommands: ``apply`` (merge a border given on the command line), ``borders`` (list,
remove, undo, rebuild) and ``info``."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..core.border import Border, KeepOffSide, check_simple, polygon_miss
from ..core.fusion import border_cells
from ..core.geometry import distance_to_polyline
from ..errors import BorderError, ConfigError


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "apply",
        help="merge a border polygon into a map and record it in the registry",
        description=(
            "Merge a virtual border into PRIOR and write the posterior map OUT (YAML + image) and "
            "its registry OUT.borders.json. If OUT already has a registry for the same prior, the "
            "border is added to those already taught. PRIOR is never written."
        ),
    )
    p.add_argument("prior", type=Path, metavar="PRIOR.yaml", help="the prior map (map_server YAML)")
    p.add_argument(
        "--polygon", required=True, help='border vertices in metres, map frame: "x1,y1 x2,y2 x3,y3 ..."'
    )
    side = p.add_mutually_exclusive_group(required=True)
    side.add_argument("--seed", help="the keep-off point X,Y: the side of the border it lies on is kept off")
    side.add_argument(
        "--keep-off", choices=[s.value for s in KeepOffSide], help="keep off the inside or the outside"
    )
    p.add_argument("-o", "--out", type=Path, required=True, metavar="OUT.yaml", help="posterior map to write")
    p.add_argument("--value", type=int, default=100, help="occupancy written into kept-off cells (1..100)")
    p.add_argument(
        "--nav2-mask",
        type=Path,
        metavar="MASK.yaml",
        help="where the Nav2 keepout mask goes (default OUT_keepout.yaml; its filter parameters "
        "go beside it as MASK_params.yaml); recorded in the registry",
    )
    p.set_defaults(func=cmd_apply)

    b = sub.add_parser("borders", help="list, remove, undo, enable or disable the borders of a posterior map")
    bsub = b.add_subparsers(dest="action", metavar="ACTION")
    bsub.required = True
    for name, helptext in (
        ("list", "list the borders of a posterior map"),
        ("undo", "remove the last border and rewrite the posterior and its masks"),
        ("rebuild", "rewrite the posterior and its masks from the prior and the registry"),
        ("remove", "remove a border by id and rewrite the posterior and its masks"),
        ("enable", "enable a disabled border again"),
        ("disable", "keep a border in the registry but stop it keeping anything off"),
        ("label", "give a border a label"),
        ("reanchor", "move every border onto a new prior map of the same place (after re-mapping)"),
    ):
        q = bsub.add_parser(name, help=helptext, description=helptext)
        if name in ("remove", "enable", "disable", "label"):
            q.add_argument("id", help="border id, as shown by `vborders borders list`")
        if name == "label":
            q.add_argument("text", help="the new label")
        if name == "reanchor":
            q.add_argument("--prior", type=Path, required=True, metavar="NEW_PRIOR.yaml", help="the new prior map")
        q.add_argument("--map", type=Path, required=True, metavar="OUT.yaml", help="the posterior map")
        if name == "list":
            q.add_argument("--json", action="store_true", help="print JSON")
        q.set_defaults(func=cmd_borders)

    i = sub.add_parser("info", help="print a map's size, resolution, origin and cell counts")
    i.add_argument("map", type=Path, metavar="MAP.yaml")
    i.add_argument("--json", action="store_true", help="print JSON")
    i.set_defaults(func=cmd_info)


def parse_point(text: str, arg: str) -> tuple[float, float]:
    parts = text.replace(";", ",").split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        x, y = float(parts[0]), float(parts[1])
    except ValueError:
        raise ConfigError(f"argument {arg}: expected X,Y, got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ConfigError(f"argument {arg}: expected finite numbers, got {text!r}")
    return x, y


def parse_polygon(text: str, arg: str = "--polygon") -> np.ndarray:
    points = [parse_point(tok, arg) for tok in text.split()]
    if len(points) < 3:
        raise BorderError(f"argument {arg}: expected at least 3 points 'x,y', got {len(points)}")
    return np.array(points, dtype=np.float64)


def cmd_apply(args: argparse.Namespace) -> int:
    from ..io.workspace import Workspace

    out: Path = args.out
    if not 1 <= args.value <= 100:
        raise ConfigError(f"argument --value: expected an occupancy in 1..100, got {args.value}")
    polygon = parse_polygon(args.polygon)
    mask_arg = "argument --nav2-mask" if args.nav2_mask else ""
    ws = Workspace.open(args.prior, out, keepout=args.nav2_mask, keepout_arg=mask_arg)
    source = "cli"
    try:
        if args.seed is not None:
            border = Border(polygon, np.array(parse_point(args.seed, "--seed")), value=args.value, source=source)
        else:
            border = Border.with_side(polygon, KeepOffSide(args.keep_off), value=args.value, source=source)
        check_simple(border.polygon, "border polygon")
    except BorderError as exc:
        raise BorderError(f"argument --polygon: {exc}") from None
    if args.seed is not None and distance_to_polyline(border.seed, border.polygon) < 0.5 * ws.prior.resolution:
        raise BorderError(f"argument --seed: expected a point at least half a cell ({0.5 * ws.prior.resolution:g} m) "
                          f"from the border line, got {args.seed!r}; which side it means is ambiguous")
    border = border.replace(created=time.time())
    if border_cells(ws.prior, border) == 0:
        miss = polygon_miss(ws.prior, border.polygon)
        raise BorderError(f"argument --polygon: {miss} of {args.prior}; nothing written")
    added = ws.add(border)
    assert isinstance(added, Border)
    paths = ws.paths
    assert paths is not None
    n = len(ws.borders)
    print(
        f"border {added.id}: keep off the {added.side.value}, {added.length:.2f} m, "
        f"{added.area:.2f} m² -> {out} (registry {paths.registry}, {n} border(s))"
    )
    print(f"nav2 keepout mask -> {paths.keepout} (filter parameters {paths.keepout_params})")
    return 0


def cmd_borders(args: argparse.Namespace) -> int:
    from ..io.registry import borders_summary
    from ..io.workspace import Workspace

    ws = Workspace.open(args.map, None, arg="argument --map")
    for note in ws.notes:
        print(f"note: {note}", file=sys.stderr)
    if args.action == "list":
        for problem in ws.problems:
            print(f"warning: {problem}", file=sys.stderr)
        rows = borders_summary(ws.borders)
        prior = ws.registry.prior
        if args.json:
            print(json.dumps({"prior": str(prior), "revision": ws.revision, "borders": rows}, indent=1))
        elif not rows:
            print(f"{args.map}: no borders (prior {prior})")
        else:
            print(f"{args.map}: {len(rows)} border(s) on prior {prior}")
            for r in rows:
                state = "" if r["enabled"] else "  (disabled)"
                label = f"  {r['label']!r}" if r["label"] else ""
                print(
                    f"  {r['id']:>5}  {r['kind']:<8} keep off {r['side']:<7} value {r['value']:>3}  "
                    f"{r['vertices']:>5} vertices  {r['length_m']:8.2f} m  {r['area_m2']:8.2f} m²  "
                    f"{r['source']}  {r['created_utc']}{label}{state}"
                )
        return 0
    if args.action == "remove":
        ws.remove(args.id)
        what = f"removed {args.id}"
    elif args.action == "undo":
        what = f"undid {ws.undo().id}"
    elif args.action in ("enable", "disable"):
        ws.set_enabled(args.id, args.action == "enable")
        what = f"{args.action}d {args.id}"
    elif args.action == "label":
        ws.relabel(args.id, args.text)
        what = f"labelled {args.id} {args.text!r}"
    elif args.action == "reanchor":
        ws.reanchor(args.prior)
        what = f"re-anchored onto {args.prior}"
    else:
        problems = len(ws.problems)
        ws.rebuild()
        what = f"rebuilt ({problems} output(s) did not match the registry)" if problems else "rebuilt"
    print(f"{what}: {len(ws.borders)} border(s) -> {args.map}")
    return 0


def map_info(path: Path) -> dict[str, Any]:
    from ..io.mapfile import load_map, read_map_yaml

    meta = read_map_yaml(path)
    grid = load_map(path)
    o = grid.origin
    return {
        "map": str(path),
        "image": str(meta.image),
        "mode": meta.mode.value,
        "width": grid.width,
        "height": grid.height,
        "resolution": grid.resolution,
        "size_m": [round(grid.width * grid.resolution, 6), round(grid.height * grid.resolution, 6)],
        "origin": [o.x, o.y, o.theta],
        "cells": grid.counts(),
    }


def cmd_info(args: argparse.Namespace) -> int:
    info = map_info(args.map)
    if args.json:
        print(json.dumps(info, indent=1))
        return 0
    c = info["cells"]
    print(f"{info['map']}  (image {info['image']}, mode {info['mode']})")
    print(
        f"  size        {info['width']} x {info['height']} cells = "
        f"{info['size_m'][0]:g} m x {info['size_m'][1]:g} m"
    )
    print(f"  resolution  {info['resolution']:g} m/cell")
    print(f"  origin      x {info['origin'][0]:g}  y {info['origin'][1]:g}  yaw {info['origin'][2]:g}")
    print(
        f"  cells       free {c['free']}  occupied {c['occupied']}  "
        f"intermediate {c['intermediate']}  unknown {c['unknown']}"
    )
    return 0
