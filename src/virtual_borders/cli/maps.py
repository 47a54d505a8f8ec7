"""Map subcommands: ``apply`` (merge a border given on the command line), ``borders`` (list,
remove, undo, rebuild) and ``info``."""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..core.border import Border, KeepOffSide, check_simple, polygon_miss
from ..core.fusion import border_cells
from ..core.geometry import distance_to_polyline
from ..core.grid import OccupancyGrid
from ..errors import BorderError, ConfigError, RegistryError
from ..io.outputs import check_outputs
from ..io.registry import Registry, load_registry, registry_path_for, same_file, save_registry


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
    p.add_argument("--nav2-mask", type=Path, metavar="MASK.yaml", help="also write a Nav2 keepout mask")
    p.set_defaults(func=cmd_apply)

    b = sub.add_parser("borders", help="list, remove or undo the borders taught into a posterior map")
    bsub = b.add_subparsers(dest="action", metavar="ACTION")
    bsub.required = True
    for name, helptext in (
        ("list", "list the borders of a posterior map"),
        ("undo", "remove the last border and rebuild the posterior"),
        ("rebuild", "rebuild the posterior from the prior and the registry"),
        ("remove", "remove a border by id and rebuild the posterior"),
    ):
        q = bsub.add_parser(name, help=helptext, description=helptext)
        if name == "remove":
            q.add_argument("id", help="border id, as shown by `vborders borders list`")
        q.add_argument("--map", type=Path, required=True, metavar="OUT.yaml", help="the posterior map")
        if name == "list":
            q.add_argument("--json", action="store_true", help="print JSON")
        else:
            q.add_argument("--nav2-mask", type=Path, metavar="MASK.yaml", help="also rewrite a Nav2 keepout mask")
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


def _load_prior_and_registry(out: Path, prior_path: Path | None) -> tuple[Registry, Path]:
    reg_path = registry_path_for(out)
    if reg_path.exists() or reg_path.is_symlink():  # a dangling or looping link: say so on load
        registry = load_registry(reg_path)
        if prior_path is not None and not same_file(registry.prior, prior_path):
            raise RegistryError(
                f"{reg_path}: belongs to prior {registry.prior}, not {prior_path}; choose another --out"
            )
        return registry, reg_path
    if prior_path is None:
        raise RegistryError(f"{reg_path}: no registry beside {out} (was it written by `vborders apply`?)")
    return Registry(prior=prior_path), reg_path


def posterior_mode(registry: Registry) -> Any:
    """The prior's map mode, unless a border value would not survive it: a trinary image only has
    occupied (>= 65) and free, so lower values are saved in scale mode instead of being lost."""
    from ..io.mapfile import MapMode, read_map_yaml

    mode = read_map_yaml(registry.prior).mode
    if mode is MapMode.TRINARY and any(b.value < 65 for b in registry.borders):
        return MapMode.SCALE
    return mode


def write_posterior(
    registry: Registry, prior: OccupancyGrid, out: Path, reg_path: Path, nav2_mask: Path | None
) -> OccupancyGrid:
    """Rebuild and write the mask and the posterior, then the registry: the registry is written
    last, so that a failure leaves the previous, consistent registry in place (the posterior can
    always be rebuilt from it)."""
    from ..io.mapfile import save_map

    check_outputs(registry.prior, {"argument --out": out, "argument --nav2-mask": nav2_mask})
    posterior = registry.posterior(prior)
    if nav2_mask is not None:
        from ..io.nav2 import export_keepout_mask

        export_keepout_mask(prior, registry.borders, nav2_mask)
    save_map(posterior, out, mode=posterior_mode(registry))
    save_registry(registry, reg_path)
    return posterior


def cmd_apply(args: argparse.Namespace) -> int:
    from ..io.mapfile import load_map

    out: Path = args.out
    if same_file(out, args.prior):
        raise ConfigError(f"argument --out: {out} is the prior map; the prior is never overwritten")
    if not 1 <= args.value <= 100:
        raise ConfigError(f"argument --value: expected an occupancy in 1..100, got {args.value}")
    polygon = parse_polygon(args.polygon)
    prior = load_map(args.prior)
    check_outputs(args.prior, {"argument --out": out, "argument --nav2-mask": args.nav2_mask})
    registry, reg_path = _load_prior_and_registry(out, args.prior)
    source = "cli"
    try:
        if args.seed is not None:
            border = Border(polygon, np.array(parse_point(args.seed, "--seed")), value=args.value, source=source)
        else:
            border = Border.with_side(polygon, KeepOffSide(args.keep_off), value=args.value, source=source)
        check_simple(border.polygon, "border polygon")
    except BorderError as exc:
        raise BorderError(f"argument --polygon: {exc}") from None
    if args.seed is not None and distance_to_polyline(border.seed, border.polygon) < 0.5 * prior.resolution:
        raise BorderError(f"argument --seed: expected a point at least half a cell ({0.5 * prior.resolution:g} m) "
                          f"from the border line, got {args.seed!r}; which side it means is ambiguous")
    border = border.replace(created=time.time())
    if border_cells(prior, border) == 0:
        raise BorderError(f"argument --polygon: {polygon_miss(prior, border.polygon)} of {args.prior}; nothing written")
    registry = registry.add(border)
    write_posterior(registry, prior, out, reg_path, args.nav2_mask)
    added = registry.borders[-1]
    print(
        f"border {added.id}: keep off the {added.side.value}, {added.length:.2f} m, "
        f"{added.area:.2f} m² -> {out} (registry {reg_path}, {len(registry.borders)} border(s))"
    )
    if args.nav2_mask is not None:
        print(f"nav2 keepout mask -> {args.nav2_mask}")
    return 0


def cmd_borders(args: argparse.Namespace) -> int:
    from ..io.mapfile import load_map
    from ..io.registry import borders_summary

    registry, reg_path = _load_prior_and_registry(args.map, None)
    if args.action == "list":
        rows = borders_summary(registry.borders)
        if args.json:
            print(json.dumps({"prior": str(registry.prior), "borders": rows}, indent=1))
        elif not rows:
            print(f"{args.map}: no borders (prior {registry.prior})")
        else:
            print(f"{args.map}: {len(rows)} border(s) on prior {registry.prior}")
            for r in rows:
                print(
                    f"  {r['id']:>5}  keep off {r['side']:<7} value {r['value']:>3}  "
                    f"{r['vertices']:>5} vertices  {r['length_m']:8.2f} m  {r['area_m2']:8.2f} m²  "
                    f"{r['source']}  {r['created_utc']}"
                )
        return 0
    if args.action == "remove":
        registry = registry.remove(args.id)
        what = f"removed {args.id}"
    elif args.action == "undo":
        last = registry.borders[-1].id if registry.borders else None
        registry = registry.undo()
        what = f"undid {last}"
    else:
        what = "rebuilt"
    prior = load_map(registry.prior)
    write_posterior(registry, prior, args.map, reg_path, args.nav2_mask)
    print(f"{what}: {len(registry.borders)} border(s) left -> {args.map}")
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
