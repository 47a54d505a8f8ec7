"""The printable marker cube: each face as a PNG at true size (with its dpi recorded) and an A4 PDF
of all six faces with a scale bar. Used by ``vborders markers make``; the drawing is here so any
front end can offer it (OpenCV and matplotlib are imported only when drawing)."""

from __future__ import annotations

import io
import struct
import zlib
from typing import TYPE_CHECKING, Any

from ..errors import ConfigError

if TYPE_CHECKING:
    from ..interfaces.cube import CubeFace, CubeLayout

# The black square covers this share of a face: 8 cm on the paper's 10 cm cube, leaving a 1 cm
# white quiet zone on every side.
MARKER_FRACTION = 0.8
_A4_CM = (21.0, 29.7)
_PAGE_MARGIN_CM = 1.0  # most printers cannot print the outer ~5 mm
_LABEL_CM = 0.8
_GAP_CM = 0.5
_TITLE_CM = 1.2


def face_png(layout: CubeLayout, face: CubeFace, dpi: int) -> bytes:
    """One face at true size: the face, a thin grey cut line round it and a coloured label below;
    PNG bytes with the resolution recorded (pHYs), so image viewers print it at true size."""
    import cv2
    import numpy as np

    px_per_cm = dpi / 2.54
    face_px = round(layout.face_size_m * 100.0 * px_per_cm)
    pad = max(4, round(0.3 * px_per_cm))
    label_px = round(_LABEL_CM * px_per_cm)
    gray = layout.face_image(face, face_px)
    h, w = face_px + 2 * pad + label_px, face_px + 2 * pad
    img = np.full((h, w, 3), 255, dtype=np.uint8)
    img[pad : pad + face_px, pad : pad + face_px] = gray[..., None]
    cv2.rectangle(img, (pad - 1, pad - 1), (pad + face_px, pad + face_px), (170, 170, 170), 1)
    text = f"{face.colour.name}  id {face.marker_id}  {layout.dictionary}  - {face.colour.meaning}"
    font = cv2.FONT_HERSHEY_SIMPLEX
    scale = 1.0
    thick = max(1, round(label_px / 25))
    (tw, th), _ = cv2.getTextSize(text, font, scale, thick)
    scale = min(0.5 * label_px / th, 0.95 * face_px / tw)
    (tw, th), _ = cv2.getTextSize(text, font, scale, thick)
    org = (pad, pad + face_px + (label_px + th) // 2)
    cv2.putText(img, text, org, font, scale, face.colour.bgr, thick, cv2.LINE_AA)
    ok, buf = cv2.imencode(".png", img)
    if not ok:  # pragma: no cover - encoding a uint8 image does not fail
        raise ConfigError("markers make: PNG encoding failed")
    return _with_dpi(buf.tobytes(), dpi)


def faces_pdf(layout: CubeLayout) -> bytes | None:
    """All six faces at true size on A4 pages with cut lines, labels and a 5 cm scale bar;
    None when a face does not fit on a page."""
    from matplotlib.backends.backend_pdf import PdfPages

    pages = face_pages(layout)
    if not pages:
        return None
    buf = io.BytesIO()
    with PdfPages(buf, metadata={"Title": "virtual-borders marker cube", "Creator": "vborders markers make"}) as pdf:
        for fig in pages:
            pdf.savefig(fig)
    return buf.getvalue()


def face_pages(layout: CubeLayout) -> list[Any]:
    """The A4 pages (matplotlib Figures, 21 x 29.7 cm) with all six faces; [] if a face is too big."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    from ..interfaces.cube import FaceColour

    s = layout.face_size_m * 100.0
    pw, ph = _A4_CM
    cols = int((pw - 2 * _PAGE_MARGIN_CM + _GAP_CM) // (s + _GAP_CM))
    rows = int((ph - 2 * _PAGE_MARGIN_CM - _TITLE_CM + _GAP_CM) // (s + _LABEL_CM + _GAP_CM))
    if cols < 1 or rows < 1:
        return []
    per_page = cols * rows
    order = list(FaceColour)
    faces = sorted(layout.faces, key=lambda f: order.index(f.colour))
    cells = _crisp_px(layout)
    pages = []
    for start in range(0, len(faces), per_page):
        fig = Figure(figsize=(pw / 2.54, ph / 2.54))
        fig.text(
            _PAGE_MARGIN_CM / pw,
            1 - (_PAGE_MARGIN_CM + 0.5) / ph,
            f"Marker cube {s:g} cm, {layout.dictionary}: print at 100 % (actual size). "
            "Glue same colours on opposite faces.",
            fontsize=9,
        )
        _scale_bar(fig, pw, ph)
        x0 = (pw - cols * s - (cols - 1) * _GAP_CM) / 2.0
        for k, face in enumerate(faces[start : start + per_page]):
            r, c = divmod(k, cols)
            left = x0 + c * (s + _GAP_CM)
            top = _PAGE_MARGIN_CM + _TITLE_CM + r * (s + _LABEL_CM + _GAP_CM)
            bottom = ph - top - s
            ax = fig.add_axes((left / pw, bottom / ph, s / pw, s / ph))
            ax.imshow(layout.face_image(face, cells), cmap="gray", vmin=0, vmax=255, interpolation="nearest")
            ax.set_axis_off()
            fig.add_artist(
                Rectangle(
                    (left / pw, bottom / ph),
                    s / pw,
                    s / ph,
                    transform=fig.transFigure,
                    fill=False,
                    edgecolor="0.65",
                    linewidth=0.3,
                )
            )
            rgb = tuple(v / 255.0 for v in face.colour.bgr[::-1])
            fig.text(
                left / pw,
                (bottom - 0.55) / ph,
                f"{face.colour.name}  id {face.marker_id}  ({face.colour.meaning})",
                fontsize=9,
                color=rgb,
                fontweight="bold",
            )
        pages.append(fig)
    return pages


def _scale_bar(fig: Any, pw: float, ph: float) -> None:
    from matplotlib.lines import Line2D

    x0, y = (pw - _PAGE_MARGIN_CM - 5.0) / pw, (_PAGE_MARGIN_CM * 0.6) / ph
    fig.add_artist(Line2D([x0, x0 + 5.0 / pw], [y, y], transform=fig.transFigure, color="black", linewidth=1.0))
    for x in (x0, x0 + 5.0 / pw):
        fig.add_artist(Line2D([x, x], [y - 0.1 / ph, y + 0.1 / ph], transform=fig.transFigure, color="black", lw=1.0))
    fig.text(x0, y + 0.2 / ph, "5 cm when printed at actual size", fontsize=7)


def _crisp_px(layout: CubeLayout) -> int:
    """A face size in pixels at which the marker's cells and the white margin are whole pixels, so
    the PDF (nearest-neighbour scaling) has perfectly sharp edges."""
    from ..interfaces.markers import aruco_dictionary

    cells = int(aruco_dictionary(layout.dictionary).markerSize) + 2
    return 20 * cells  # marker = 0.8 * 20 * cells = 16 px per cell, margin = 2 * cells px


def one_face_per_colour(layout: CubeLayout) -> list[CubeFace]:
    seen: dict[object, CubeFace] = {}
    for f in layout.faces:
        seen.setdefault(f.colour, f)
    return list(seen.values())


def _with_dpi(png: bytes, dpi: int) -> bytes:
    """``png`` with a pHYs chunk (pixels per metre) right after IHDR."""
    ppm = round(dpi / 0.0254)
    body = b"pHYs" + struct.pack(">IIB", ppm, ppm, 1)
    chunk = struct.pack(">I", 9) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)
    ihdr_end = 8 + 4 + 4 + 13 + 4  # signature, length, type, IHDR data, CRC
    return png[:ihdr_end] + chunk + png[ihdr_end:]
