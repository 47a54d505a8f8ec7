"""``vborders markers make``: the printable marker cube (face PNGs at true size, an A4 PDF) and
how to build it."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ConfigError
from ..io.atomic import atomic_write_bytes, atomic_write_text, ensure_dir
from ..io.cubeprint import MARKER_FRACTION, face_pages, face_png, faces_pdf, one_face_per_colour

__all__ = ["MARKER_FRACTION", "build_instructions", "face_pages", "face_png", "faces_pdf", "register"]

if TYPE_CHECKING:
    from ..interfaces.cube import CubeLayout

def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("markers", help="the ArUco marker cube of the marker interface")
    msub = p.add_subparsers(dest="markers_action", metavar="ACTION")
    msub.required = True
    m = msub.add_parser(
        "make",
        help="write the printable cube faces and print how to build the cube",
        description=(
            "Write the three cube faces (green = guide/cancel, blue = record, red = finish) as PNGs "
            "at true size, an A4 PDF with all six faces, and BUILD.txt; print the building instructions."
        ),
    )
    m.add_argument("--out", type=Path, required=True, metavar="DIR", help="folder to write into")
    m.add_argument("--size-cm", type=float, default=10.0, help="cube edge length in cm (default 10)")
    m.add_argument("--dictionary", default="DICT_4X4_50", help="OpenCV ArUco dictionary (default DICT_4X4_50)")
    m.add_argument("--ids", default="0,1,2", metavar="G,B,R", help="marker ids of green, blue, red (default 0,1,2)")
    m.add_argument("--dpi", type=int, default=300, help="PNG resolution (default 300)")
    m.add_argument("--no-pdf", action="store_true", help="write only the PNGs")
    m.set_defaults(func=cmd_make)


def cmd_make(args: argparse.Namespace) -> int:
    from ..interfaces.cube import cube_face_markers
    from ..interfaces.markers import MarkerConfig

    size_cm = float(args.size_cm)
    if not (math.isfinite(size_cm) and 2.0 <= size_cm <= 100.0):
        raise ConfigError(f"argument --size-cm: expected a length in 2..100 cm, got {args.size_cm}")
    if not 72 <= int(args.dpi) <= 2400:
        raise ConfigError(f"argument --dpi: expected 72..2400, got {args.dpi}")
    ids = _parse_ids(args.ids)
    config = MarkerConfig(
        dictionary=args.dictionary,
        green_id=ids[0],
        blue_id=ids[1],
        red_id=ids[2],
        cube_size_m=size_cm / 100.0,
        marker_length_m=MARKER_FRACTION * size_cm / 100.0,
    )
    layout = cube_face_markers(config)
    out: Path = ensure_dir(args.out)
    written = []
    for face in one_face_per_colour(layout):
        path = out / f"face_{face.colour.value}_id{face.marker_id}.png"
        atomic_write_bytes(path, face_png(layout, face, int(args.dpi)))
        written.append(path)
    pdf_note = ""
    if not args.no_pdf:
        pdf = faces_pdf(layout)
        if pdf is None:
            pdf_note = f"(no PDF: a {size_cm:g} cm face does not fit on A4 with margins; print the PNGs)\n"
        else:
            path = out / "cube_faces.pdf"
            atomic_write_bytes(path, pdf)
            written.append(path)
    text = build_instructions(layout, pdf=any(p.suffix == ".pdf" for p in written))
    atomic_write_text(out / "BUILD.txt", text)
    written.append(out / "BUILD.txt")
    print("wrote " + ", ".join(str(p) for p in written))
    print(pdf_note + text, end="")
    return 0


def build_instructions(layout: CubeLayout, pdf: bool = True) -> str:
    """How to print and build the cube, for this layout (also the README's text)."""
    from ..interfaces.cube import FaceColour

    edge = layout.face_size_m * 100.0
    mark = layout.marker_length_m * 100.0
    ids = {c: layout.faces_with(c)[0].marker_id for c in FaceColour}
    source = "cube_faces.pdf (it holds all six faces)" if pdf else "each face PNG twice"
    return (
        f"How to build the marker cube ({edge:g} cm, {layout.dictionary}, ids green {ids[FaceColour.GREEN]} / "
        f"blue {ids[FaceColour.BLUE]} / red {ids[FaceColour.RED]}):\n"
        f"1. Print {source} at 100 % scale (\"actual size\", not \"fit to page\").\n"
        f"   Measure a black square: it must be {mark:g} cm wide. If it is not, use the measured width\n"
        f"   as marker_length_m in MarkerConfig (the robot estimates distances from it).\n"
        f"2. Cut out the six faces along the thin grey lines, keeping the white border round each black square.\n"
        f"3. Glue them onto a {edge:g} cm cube (a cardboard box or foam block), same colours on OPPOSITE sides:\n"
        f"   green front and back, blue left and right, red top and bottom. Then from any side the robot sees\n"
        f"   at most one face of each colour. Which way up a marker is glued does not matter. Keep the paper\n"
        f"   flat; matte paper avoids reflections.\n"
        f"4. Teaching: show GREEN and the robot follows you to where the border starts (showing green later\n"
        f"   cancels a teaching). Show BLUE and walk along the border: the robot follows and records its path.\n"
        f"   Back at the start, show RED: the robot stops recording and turns to the cube. Put the cube down on\n"
        f"   the side the robot must keep off (inside the loop: a keep-off area; outside: a working area) and\n"
        f"   step back. After 10 s without the robot moving, the border is merged into the map.\n"
        f"5. If you changed --size-cm, --dictionary or --ids, give the marker interface the same values:\n"
        f"   MarkerConfig(dictionary=\"{layout.dictionary}\", green_id={ids[FaceColour.GREEN]}, "
        f"blue_id={ids[FaceColour.BLUE]}, red_id={ids[FaceColour.RED]},\n"
        f"                cube_size_m={layout.face_size_m:g}, marker_length_m={layout.marker_length_m:g}).\n"
    )


def _parse_ids(text: str) -> tuple[int, int, int]:
    try:
        parts = [int(p) for p in text.split(",")]
    except ValueError:
        parts = []
    if len(parts) != 3:
        raise ConfigError(f"argument --ids: expected three integers G,B,R, got {text!r}")
    return (parts[0], parts[1], parts[2])
