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

from ..core.border import Border, KeepOffSide, check_seed_clear, check_simple, polygon_miss
from ..core.fusion import border_cells
from ..core.grid import OccupancyGrid
from ..core.kinds import TaughtBorder
from ..core.kinds.common import DEFAULT_EXTEND_M, describe_extension
from ..core.kinds.split import Split, make_split
from ..core.kinds.wall import DEFAULT_WALL_WIDTH_M, Wall, make_wall
from ..core.kinds.zone import SpeedLimit, Zone
from ..errors import BorderError, ConfigError


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "apply",
        help="merge a border (polygon, wall, split or speed zone) into a map and record it in the registry",
        description=(
            "Merge a virtual border into PRIOR and write the posterior map OUT (YAML + image) and "
            "its registry OUT.borders.json. If OUT already has a registry for the same prior, the "
            "border is added to those already taught. PRIOR is never written. Kinds: --polygon with "
            "--seed or --keep-off (a polygon border); --line (a wall), --line with --seed (a split "
            "of the room: the side of the line the seed lies on is kept off); --polygon with "
            "--speed-limit (a speed zone, which only feeds the Nav2 speed mask)."
        ),
    )
    p.add_argument("prior", type=Path, metavar="PRIOR.yaml", help="the prior map (map_server YAML)")
    shape = p.add_mutually_exclusive_group(required=True)
    shape.add_argument("--polygon", help='border vertices in metres, map frame: "x1,y1 x2,y2 x3,y3 ..."')
    shape.add_argument(
        "--line", help='an open line in metres, map frame: "x1,y1 x2,y2 ...": a wall, or with --seed a split'
    )
    side = p.add_mutually_exclusive_group()
    side.add_argument("--seed", help="the keep-off point X,Y: the side of the border or line it lies on is kept off")
    side.add_argument(
        "--keep-off", choices=[s.value for s in KeepOffSide], help="keep off the inside or the outside (polygons)"
    )
    p.add_argument("-o", "--out", type=Path, required=True, metavar="OUT.yaml", help="posterior map to write")
    p.add_argument(
        "--value", type=int, default=None, help="occupancy written into kept-off cells (1..100, default 100)"
    )
    p.add_argument("--width", type=float, default=None, help=f"wall width in metres (default {DEFAULT_WALL_WIDTH_M:g})")
    p.add_argument(
        "--extend", type=float, nargs="?", const=DEFAULT_EXTEND_M, default=None, metavar="MAX_M",
        help=f"extend the line's ends to the first occupied cell within MAX_M metres (default {DEFAULT_EXTEND_M:g}); "
        "a split's ends are always extended",
    )
    p.add_argument(
        "--speed-limit", metavar="LIMIT",
        help="make the polygon a speed zone: 30%% (of the maximum speed) or 0.3m/s; leaves the posterior unchanged",
    )
    p.add_argument(
        "--nav2-speed-mask", type=Path, metavar="SPEED.yaml",
        help="where the Nav2 speed filter mask goes (default OUT_speed.yaml; its parameters beside it as "
        "SPEED_params.yaml); recorded in the registry",
    )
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


def parse_line(text: str, arg: str = "--line") -> np.ndarray:
    points = [parse_point(tok, arg) for tok in text.split()]
    if len(points) < 2:
        raise BorderError(f"argument {arg}: expected at least 2 points 'x,y', got {len(points)}")
    return np.array(points, dtype=np.float64)


def _check_apply_args(args: argparse.Namespace) -> None:
    """Refuse argument combinations that do not make one kind of border (before any work)."""

    def refuse(arg: str, why: str) -> None:
        raise ConfigError(f"argument {arg}: {why}")

    if args.value is not None and not 1 <= args.value <= 100:
        refuse("--value", f"expected an occupancy in 1..100, got {args.value}")
    if args.line is not None:
        if args.keep_off is not None:
            refuse("--keep-off", "not allowed with --line (a wall keeps off its line; give --seed X,Y for a split)")
        if args.speed_limit is not None:
            refuse("--speed-limit", "only with --polygon (a speed zone is an area)")
        if args.seed is not None and args.width is not None:
            refuse("--width", "only for a wall (--line without --seed); a split keeps off a region")
    else:
        for name, given in (("--width", args.width), ("--extend", args.extend)):
            if given is not None:
                refuse(name, "only with --line")
        if args.speed_limit is not None:
            for name, given in (("--seed", args.seed), ("--keep-off", args.keep_off), ("--value", args.value)):
                if given is not None:
                    refuse(name, "not allowed with --speed-limit (a speed zone keeps nothing off)")
        elif args.seed is None and args.keep_off is None:
            refuse("--polygon", "give --seed X,Y or --keep-off inside|outside (or --speed-limit for a speed zone)")
    if args.nav2_speed_mask is not None and args.speed_limit is None:
        refuse("--nav2-speed-mask", "only with --speed-limit")
    if args.width is not None and not (math.isfinite(args.width) and args.width > 0):
        refuse("--width", f"expected a width > 0 m, got {args.width:g}")
    if args.extend is not None and not (math.isfinite(args.extend) and args.extend >= 0):
        refuse("--extend", f"expected a distance >= 0 m, got {args.extend:g}")


def _make_border(args: argparse.Namespace, prior: OccupancyGrid) -> TaughtBorder:
    """The border the arguments describe, on ``prior`` (walls and splits need the map)."""
    common: dict[str, Any] = {"source": "cli", "created": time.time()}
    if args.value is not None:
        common["value"] = args.value
    if args.line is not None:
        line = parse_line(args.line)
        try:
            if args.seed is not None:
                seed = parse_point(args.seed, "--seed")
                extend = DEFAULT_EXTEND_M if args.extend is None else args.extend
                return make_split(prior, line, seed, extend, **common)
            width = DEFAULT_WALL_WIDTH_M if args.width is None else args.width
            return make_wall(prior, line, width, args.extend, **common)
        except BorderError as exc:
            hint = "; --extend MAX_M extends the ends further" if "found no occupied cell" in str(exc) else ""
            raise BorderError(f"argument --line: {exc}{hint}; nothing written") from None
    polygon = parse_polygon(args.polygon)
    try:
        if args.speed_limit is not None:
            try:
                limit = SpeedLimit.parse(args.speed_limit)
            except BorderError as exc:
                raise ConfigError(f"argument --speed-limit: {exc}") from None
            zone = Zone(polygon, limit, **common)
            check_simple(zone.polygon, "zone polygon")  # as the web page refuses it
            return zone
        if args.seed is not None:
            border = Border(polygon, np.array(parse_point(args.seed, "--seed")), **common)
        else:
            border = Border.with_side(polygon, KeepOffSide(args.keep_off), **common)
        check_simple(border.polygon, "border polygon")
    except ConfigError:
        raise
    except BorderError as exc:
        raise BorderError(f"argument --polygon: {exc}") from None
    if args.seed is not None:
        try:
            check_seed_clear(border, prior.resolution)
        except BorderError as exc:
            raise BorderError(f"argument --seed: {exc}") from None
    return border


def describe_border(b: TaughtBorder) -> str:
    """One line on what a border does, for the CLI's messages."""
    if isinstance(b, Border):
        return f"keep off the {b.side.value}, {b.length:.2f} m, {b.area:.2f} m²"
    if isinstance(b, Wall):
        ext = describe_extension(b.extend_max_m, b.extension)
        return f"wall {b.length:.2f} m long, {b.width:g} m wide" + (f", {ext}" if ext else "")
    if isinstance(b, Split):
        ext = describe_extension(b.extend_max_m, b.extension)
        sx, sy = b.seed
        return f"split, keep off the side of ({sx:g}, {sy:g}), line {b.length:.2f} m" + (f", {ext}" if ext else "")
    if isinstance(b, Zone):
        return f"speed zone {b.limit}, {b.area:.2f} m² (the posterior is unchanged)"
    return b.kind


def cmd_apply(args: argparse.Namespace) -> int:
    from ..io.workspace import Workspace

    out: Path = args.out
    _check_apply_args(args)
    # Parse what needs no map first, so a typo fails before the map is read.
    if args.line is not None:
        parse_line(args.line)
    else:
        parse_polygon(args.polygon)
    mask_arg = "argument --nav2-mask" if args.nav2_mask else ""
    speed_arg = "argument --nav2-speed-mask" if args.nav2_speed_mask else ""
    ws = Workspace.open(args.prior, out, keepout=args.nav2_mask, keepout_arg=mask_arg,
                        speed=args.nav2_speed_mask, speed_arg=speed_arg)
    border = _make_border(args, ws.prior)
    check_on_map(ws.prior, border, str(args.prior))
    try:
        added = ws.add(border)
    except BorderError as exc:
        # Refused while encoding the bundle (e.g. a speed zone whose unit differs from the
        # registry's other zones, or a split that no longer closes): nothing was written.
        arg = "--speed-limit" if args.speed_limit is not None else ("--line" if args.line is not None else "--polygon")
        raise BorderError(f"argument {arg}: {exc}; nothing written") from None
    paths = ws.paths
    assert paths is not None
    n = len(ws.borders)
    print(f"border {added.id}: {describe_border(added)} -> {out} (registry {paths.registry}, {n} border(s))")
    print(f"nav2 keepout mask -> {paths.keepout} (filter parameters {paths.keepout_params})")
    if "speed_mask" in ws.registry.outputs:
        print(f"nav2 speed mask -> {paths.speed} (filter parameters {paths.speed_params})")
    return 0


def check_on_map(grid: OccupancyGrid, border: TaughtBorder, where: str) -> None:
    """Refuse a border that would change nothing: wholly off the map, or smaller than a cell."""
    if border_cells(grid, border) > 0:
        return
    if isinstance(border, (Wall, Split)):
        points, arg = border.polyline, "--line"
    elif isinstance(border, (Border, Zone)):
        points, arg = border.polygon, "--polygon"
    else:
        raise BorderError(f"border of kind {border.kind}: covers no cell of {where}; nothing written")
    miss = polygon_miss(grid, points, "line" if arg == "--line" else "polygon")
    raise BorderError(f"argument {arg}: {miss} of {where}; nothing written")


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
                # A zone keeps nothing off and limits speed; the others keep off a side.
                what = "limits speed" if r["side"] == "none" or r["kind"] == "zone" else f"keep off {r['side']:<7}"
                value = "" if r["kind"] == "zone" else f" value {r['value']:>3}"
                area = "        -   " if r["area_m2"] is None else f"{r['area_m2']:8.2f} m²"
                print(
                    f"  {r['id']:>5}  {r['kind']:<7}  {what:<16}{value:<10}  "
                    f"{r['vertices']:>5} vertices  {r['length_m']:8.2f} m  {area}  {r['detail']}  "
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
