"""The page's API for walls, splits and speed zones, over HTTP against the real server: every edit
for every kind, refusals with the core's one-line error and nothing written, the preview, the
speed mask download, and the same edits through a running teaching service."""

from __future__ import annotations

import io
import json
import threading
import urllib.error
import urllib.request
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from virtual_borders.app.service import ServiceConfig, TeachingService
from virtual_borders.core.camera import CameraIntrinsics
from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.core.kinds.split import Split, make_split
from virtual_borders.core.kinds.wall import Wall, make_wall
from virtual_borders.core.kinds.zone import Zone
from virtual_borders.io.mapfile import load_map
from virtual_borders.web.server import serve_service

from .conftest import Editor
from .test_kinds_page import at
from .test_page import _check_bundle
from .test_security import _get


def _call(ed: Editor, method: str, path: str, body: Any = None) -> tuple[int, Any]:
    return _get(f"{ed.base}{path}", {"X-VB-Token": ed.token}, method, body)


def _bundle_bytes(ed: Editor) -> dict[str, bytes]:
    folder = ed.posterior.parent
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def _grid(ed: Editor) -> OccupancyGrid:
    return load_map(ed.prior)


def _wall(g: OccupancyGrid, **extra: Any) -> dict[str, Any]:
    return {"kind": "wall", "line": [at(g, 60.5, 10.0), at(g, 60.5, 70.0)], **extra}


def _split(g: OccupancyGrid, **extra: Any) -> dict[str, Any]:
    return {"kind": "split", "line": [at(g, 80.5, 5.0), at(g, 80.5, 75.0)], "seed": at(g, 100.0, 40.0), **extra}


def _zone(g: OccupancyGrid, limit: str = "30%", **extra: Any) -> dict[str, Any]:
    quad = [at(g, 40.0, 10.0), at(g, 70.0, 10.0), at(g, 70.0, 30.0), at(g, 40.0, 30.0)]
    return {"kind": "zone", "polygon": quad, "speed_limit": limit, **extra}


def _refused(ed: Editor, method: str, path: str, body: Any, error: str) -> None:
    """Refused with exactly ``error`` (a 400), and not one byte of the bundle changed."""
    before = _bundle_bytes(ed)
    status, answer = _call(ed, method, path, body)
    assert status == 400, answer
    assert answer["error"] == error
    assert _bundle_bytes(ed) == before


@pytest.mark.parametrize("make", [_wall, _split, _zone], ids=["wall", "split", "zone"])
def test_each_kind_is_added_disabled_enabled_relabelled_and_removed(editor: Editor, make: Any) -> None:
    g = _grid(editor)
    status, body = _call(editor, "POST", "/api/borders", make(g, label="door"))
    assert status == 200 and body["message"].startswith("added border b1")
    (row,) = body["borders"]
    assert row["kind"] == make(g)["kind"] and row["label"] == "door" and row["source"] == "drawn"
    posterior_on = load_map(editor.posterior).data
    for enabled in (False, True):
        status, body = _call(editor, "POST", "/api/borders/b1/enabled", {"enabled": enabled})
        assert status == 200 and body["borders"][0]["enabled"] is enabled
        ws = _check_bundle(editor)
        assert ws.borders[0].enabled is enabled
        if not enabled:
            assert np.array_equal(load_map(editor.posterior).data, g.data)
    assert np.array_equal(load_map(editor.posterior).data, posterior_on)
    status, body = _call(editor, "POST", "/api/borders/b1/label", {"label": "hall"})
    assert status == 200 and _check_bundle(editor).borders[0].label == "hall"
    status, body = _call(editor, "DELETE", "/api/borders/b1")
    assert status == 200 and body["borders"] == []
    assert _check_bundle(editor).borders == ()
    assert np.array_equal(load_map(editor.posterior).data, g.data)


def test_drawn_lines_are_the_cores(editor: Editor) -> None:
    """The page builds walls and splits through the core's own constructors (same extension, same
    region), with the CLI's defaults when the body leaves them out."""
    g = _grid(editor)
    _call(editor, "POST", "/api/borders", _wall(g))
    _call(editor, "POST", "/api/borders", _split(g))
    _call(editor, "POST", "/api/borders", _wall(g, width=0.25, extend=1.0))
    ws = _check_bundle(editor)
    wall, split, wide = ws.borders
    assert isinstance(wall, Wall) and isinstance(split, Split) and isinstance(wide, Wall)
    ref_wall = make_wall(g, _wall(g)["line"])
    assert wall.width == ref_wall.width and wall.extension is None
    assert np.allclose(wall.polyline, ref_wall.polyline)
    ref_split = make_split(g, _split(g)["line"], _split(g)["seed"])
    assert np.allclose(split.polyline, ref_split.polyline) and split.extension == ref_split.extension
    assert np.array_equal(split.region(g), ref_split.region(g))
    ref_wide = make_wall(g, _wall(g)["line"], 0.25, 1.0)
    assert np.allclose(wide.polyline, ref_wide.polyline) and wide.extension == ref_wide.extension


def test_width_and_speed_limit_edits(editor: Editor) -> None:
    g = _grid(editor)
    _call(editor, "POST", "/api/borders", _wall(g))
    _call(editor, "POST", "/api/borders", _zone(g, "30%"))
    status, body = _call(editor, "POST", "/api/borders/b1/width", {"width": 0.4})
    assert status == 200 and body["message"] == "changed border b1; saved"
    status, body = _call(editor, "POST", "/api/borders/b2/speed_limit", {"speed_limit": "20%"})
    assert status == 200
    ws = _check_bundle(editor)
    assert ws.borders[0].width == 0.4 and str(ws.borders[1].limit) == "20%"  # type: ignore[attr-defined]
    assert [b.id for b in ws.borders] == ["b1", "b2"]  # edited in place, not re-added
    assert ws.paths is not None and set(np.unique(load_map(ws.paths.speed).data)) == {0, 20}
    _refused(editor, "POST", "/api/borders/b2/width", {"width": 0.4},
             "width: only a wall has one; border b2 is a zone")
    _refused(editor, "POST", "/api/borders/b1/speed_limit", {"speed_limit": "20%"},
             "speed_limit: only a speed zone has one; border b1 is a wall")
    _refused(editor, "POST", "/api/borders/b1/width", {"width": -1}, "width: expected a width > 0 m, got -1")
    _refused(editor, "POST", "/api/borders/b1/width", {"width": "wide"}, "width: expected a width > 0 m, got 'wide'")
    _refused(editor, "POST", "/api/borders/b9/width", {"width": 1}, "border 'b9': no such border")


@pytest.mark.parametrize(("limit", "error"), [
    ("-3%", "speed_limit: expected a percentage such as 30% or a speed such as 0.3m/s, got '-3%'"),
    ("150%", "speed_limit: expected a percentage in (0, 100], got 150%"),
    ("fast", "speed_limit: expected a percentage such as 30% or a speed such as 0.3m/s, got 'fast'"),
    (30, "speed_limit: expected a percentage such as 30% or a speed such as 0.3m/s, got 30"),
    ("0.001m/s", "speed_limit: speed limit 0.001m/s: below the mask's smallest step of 0.01m/s; nothing written"),
])
def test_bad_speed_limits_are_refused(editor: Editor, limit: Any, error: str) -> None:
    _refused(editor, "POST", "/api/borders", _zone(_grid(editor), limit), error)


def test_mixing_units_is_refused_also_by_enabling(editor: Editor) -> None:
    g = _grid(editor)
    mix = ("speed_limit: speed zones: cannot mix % and m/s limits in one mask (Nav2's mask has one type); "
           "nothing written")
    assert _call(editor, "POST", "/api/borders", _zone(g, "30%"))[0] == 200
    _refused(editor, "POST", "/api/borders", _zone(g, "0.3m/s"), mix)
    # With the % zone disabled, an m/s zone may come; enabling the % zone again would mix them.
    assert _call(editor, "POST", "/api/borders/b1/enabled", {"enabled": False})[0] == 200
    assert _call(editor, "POST", "/api/borders", _zone(g, "0.3m/s"))[0] == 200
    _refused(editor, "POST", "/api/borders/b1/enabled", {"enabled": True}, mix)
    assert _call(editor, "POST", "/api/borders", _zone(g, "30%", value=50))[1]["error"] == (
        "value: not allowed for a speed zone (a speed zone keeps nothing off)")


def test_self_crossing_and_off_map_are_refused(editor: Editor) -> None:
    # Lobes of different sizes: the signed area is not zero, so only the simple-polygon check
    # (the CLI's) can refuse it; before the page called it, this polygon was saved.
    bow = [[3.0, 0.0], [5.0, 2.0], [5.0, 0.0], [3.0, 1.0]]
    crossing = ("self-intersecting: segments 0 and 2 (from vertex 0 and from vertex 2) meet at "
                "(3.66667, 0.666667); ")
    _refused(editor, "POST", "/api/borders", {"polygon": bow, "side": "inside"},
             f"polygon: border polygon: {crossing}expected a simple polygon")
    _refused(editor, "POST", "/api/borders", {"kind": "zone", "polygon": bow, "speed_limit": "30%"},
             f"polygon: zone polygon: {crossing}expected a simple polygon")
    far = [[300.0, 0.0], [400.0, 1.0]]
    _refused(editor, "POST", "/api/borders", {"kind": "wall", "line": far},
             "line: the line lies wholly outside the map; nothing written")
    _refused(editor, "POST", "/api/borders", {"kind": "zone", "polygon": [*far, [350.0, 5.0]], "speed_limit": "30%"},
             "polygon: the polygon lies wholly outside the map; nothing written")
    g = _grid(editor)
    _refused(editor, "POST", "/api/borders", _split(g, seed=[300.0, 0.0]),
             "line: split: seed (300, 0) is off the map; nothing written")
    _refused(editor, "POST", "/api/borders", _split(g, seed=list(at(g, 80.5, 40.0))),
             f"line: split: seed ({at(g, 80.5, 40.0)[0]:g}, {at(g, 80.5, 40.0)[1]:g}) lies on the line; "
             "put it clearly on one side; nothing written")
    _refused(editor, "POST", "/api/borders", {"kind": "wall", "line": [[3.0, 0.0]]},
             "line: expected at least 2 points, got 1")
    _refused(editor, "POST", "/api/borders", {"kind": "wall", "line": [[3.0, 0.0], [1e300, 0.0]]},
             "line: expected coordinates within ±1e+06 m, got point 1 = [1e+300, 0.0]")
    _refused(editor, "POST", "/api/borders", _split(g, width=0.3), "width: only for a wall; a split keeps off a region")
    _refused(editor, "POST", "/api/borders", _wall(g, extend=-1), "extend: expected a distance >= 0 m, got -1")
    _refused(editor, "POST", "/api/borders", {"kind": "curve", "line": far},
             "kind: expected one of polygon, wall, split, zone, got 'curve'")


def test_a_keep_off_point_on_the_border_line_is_refused(editor: Editor) -> None:
    """The CLI's rule on the page too: a seed nearer than half a cell to the line could mean
    either side (before, the page saved it and rasterised whichever side it fell on)."""
    g = _grid(editor)
    square = [[3.0, 0.5], [4.0, 0.5], [4.0, 1.5], [3.0, 1.5]]
    clear = 0.5 * g.resolution
    _refused(editor, "POST", "/api/borders", {"polygon": square, "seed": [3.5, 0.5 + 0.5 * clear]},
             f"seed: expected a point at least half a cell ({clear:g} m) from the border line, got "
             f"(3.5, {0.5 + 0.5 * clear:g}); which side it means is ambiguous")
    status, body = _call(editor, "POST", "/api/borders", {"polygon": square, "seed": [3.5, 0.5 + 2 * clear]})
    assert status == 200, body


def test_a_huge_extension_is_the_map_diagonal(editor: Editor) -> None:
    """A ray stops at the map's edge, so asking for 1e9 m finds what the diagonal finds (and does
    not build a 1e9 m ray)."""
    g = _grid(editor)
    line = [at(g, 60.5, 30.0), at(g, 60.5, 50.0)]
    status, _ = _call(editor, "POST", "/api/borders", {"kind": "wall", "line": line, "extend": 1e9})
    assert status == 200
    (wall,) = _check_bundle(editor).borders
    diagonal = float(np.hypot(g.width, g.height) * g.resolution)
    ref = make_wall(g, line, extend_m=diagonal)
    assert isinstance(wall, Wall) and wall.extension == ref.extension
    assert np.allclose(wall.polyline, ref.polyline)


def test_preview_writes_nothing_and_shows_the_cores_region(editor: Editor) -> None:
    g = _grid(editor)
    before = _bundle_bytes(editor)
    status, body = _call(editor, "POST", "/api/preview", _split(g))
    assert status == 200 and body["type"] == "preview" and body["kind"] == "split"
    region = make_split(g, _split(g)["line"], _split(g)["seed"]).region(g)
    assert body["cells"] == int(np.count_nonzero(region))
    assert body["area_m2"] == pytest.approx(body["cells"] * g.resolution**2, abs=1e-3)
    rows, cols = np.flatnonzero(region.any(axis=1)), np.flatnonzero(region.any(axis=0))
    img = body["region"]
    # Placed in image pixels: columns as cells, rows flipped (the image's top row is the last).
    assert (img["x"], img["w"]) == (cols[0], cols[-1] + 1 - cols[0])
    assert (img["y"], img["h"]) == (g.height - rows[-1] - 1, rows[-1] + 1 - rows[0])
    assert img["href"].startswith("data:image/png;base64,")
    status, body = _call(editor, "POST", "/api/preview", _wall(g, extend=2.0))
    assert status == 200 and body["region"] is None and len(body["drawing"]["outlines"][0]["points"]) == 4
    short = [at(g, 60.5, 30.0), at(g, 60.5, 50.0)]
    status, body = _call(editor, "POST", "/api/preview", _split(g, extend=0, line=short))
    assert status == 400 and "leaks round an end of the line" in body["error"]
    assert _bundle_bytes(editor) == before


def test_saved_split_region_and_refusal_for_other_kinds(editor: Editor) -> None:
    g = _grid(editor)
    _call(editor, "POST", "/api/borders", _split(g))
    _call(editor, "POST", "/api/borders", _wall(g))
    status, body = _call(editor, "GET", "/api/borders/b1/region")
    assert status == 200 and body["id"] == "b1" and body["region"]["w"] > 0
    status, body = _call(editor, "GET", "/api/borders/b2/region")
    assert status == 400 and body["error"] == "border 'b2': expected the id of a split"


def test_speed_mask_download_is_the_bundles(editor: Editor) -> None:
    g = _grid(editor)
    status, body = _call(editor, "GET", "/api/download/speed")
    assert status == 400 and body["error"] == "output role speed: no enabled speed zone, so there is no speed mask"
    _call(editor, "POST", "/api/borders", _zone(g, "0.3m/s"))
    ws = editor.open()
    assert ws.paths is not None
    status, data = _call(editor, "GET", "/api/download/speed")
    assert status == 200
    files = (ws.paths.speed, ws.paths.speed.with_suffix(".png"), ws.paths.speed_params)
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        assert sorted(z.namelist()) == sorted(f.name for f in files)
        for f in files:
            assert z.read(f.name) == Path(f).read_bytes(), f.name
    state = _call(editor, "GET", "/api/state")[1]
    assert "speed" in state["roles"] and state["defaults"] == {"wall_width_m": 0.1, "extend_m": 2.0}


def test_live_page_edits_the_new_kinds_through_the_service() -> None:
    """Bound to a teaching service (in memory, saving nowhere), the page's width and limit edits
    go through the service, and a zone the mask could not hold is refused before it is kept,
    though nothing would refuse it at a save."""
    service = TeachingService(ServiceConfig())
    lock = threading.Lock()
    data = np.zeros((40, 60), dtype=np.int8)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = 100
    with lock:
        service.set_prior(OccupancyGrid(data, 0.1, Pose2D(0.0, 0.0, 0.0)))
        service.set_intrinsics(CameraIntrinsics(640, 480, 500.0, 500.0, 320.0, 240.0))
    page = serve_service(service, lock, 0, log=lambda _m: None)
    try:
        ed = Editor(Path("-"), Path("-"), backend=None, served=page.served)
        status, body = _call(ed, "POST", "/api/borders", {"kind": "wall", "line": [[3.0, 0.5], [3.0, 3.5]],
                                                          "extend": 1.0})
        assert status == 200, body
        status, body = _call(ed, "POST", "/api/borders/b1/width", {"width": 0.3})
        assert status == 200 and body["message"].startswith("changed border b1")
        assert service.borders[0].width == 0.3  # type: ignore[attr-defined]
        zone = {"kind": "zone", "polygon": [[1.0, 1.0], [2.0, 1.0], [2.0, 2.0]], "speed_limit": "30%"}
        assert _call(ed, "POST", "/api/borders", zone)[0] == 200
        status, body = _call(ed, "POST", "/api/borders", {**zone, "speed_limit": "0.2m/s"})
        assert status == 400 and "cannot mix % and m/s" in body["error"]
        assert [b.kind for b in service.borders] == ["wall", "zone"]
        status, body = _call(ed, "POST", "/api/borders/b2/speed_limit", {"speed_limit": "10%"})
        assert status == 200 and isinstance(service.borders[1], Zone) and str(service.borders[1].limit) == "10%"
    finally:
        page.stop()


def test_the_new_routes_need_the_token(editor: Editor) -> None:
    g = _grid(editor)
    assert _call(editor, "POST", "/api/borders", _split(g))[0] == 200
    before = _bundle_bytes(editor)
    for method, path, body in (("POST", "/api/preview", _split(g)), ("GET", "/api/borders/b1/region", None),
                               ("POST", "/api/borders/b1/width", {"width": 0.3}),
                               ("POST", "/api/borders/b1/speed_limit", {"speed_limit": "20%"}),
                               ("GET", "/api/download/speed", None)):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(f"{editor.base}{path}", data=data, method=method,
                                     headers={"Content-Type": "application/json", "X-VB-Token": "wrong"})
        with pytest.raises(urllib.error.HTTPError) as err:
            urllib.request.urlopen(req, timeout=10)
        assert err.value.code == 403, path
        assert json.loads(err.value.read())["error"] == "wrong access token", path
    assert _bundle_bytes(editor) == before
