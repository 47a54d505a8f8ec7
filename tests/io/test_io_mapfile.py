"""map_server map files: nav2 loading semantics, real maps, exact save/load round trips, errors."""

from __future__ import annotations

import math
import struct
import tempfile
import zlib
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import ArrayLike, NDArray

from virtual_borders.core.geometry import Pose2D
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.errors import MapFileError
from virtual_borders.io import mapfile
from virtual_borders.io.mapfile import (
    MapMetadata,
    MapMode,
    decode_lut,
    load_map,
    read_map_yaml,
    save_map,
)

DATA = Path(__file__).resolve().parents[1] / "data" / "maps"
SHARED = Path("/work/shared/data/maps")

YAML_OK = """\
image: {image}
mode: {mode}
resolution: 0.05
origin: [1.5, -2.25, 0.5]
negate: {negate}
occupied_thresh: {occ}
free_thresh: {free}
"""


# ------------------------------------------------------------------------------------------
# helpers


def png_bytes(pixels: NDArray[np.generic], color_type: int, depth: int = 8) -> bytes:
    """A minimal PNG (no filtering) in RGB(A) channel order, written independently of OpenCV so
    that gray+alpha, 16-bit and channel order are tested against the format, not cv2 itself."""
    h, w = pixels.shape[:2]
    dtype = ">u2" if depth == 16 else np.uint8
    rows = b"".join(b"\x00" + np.ascontiguousarray(pixels[y]).astype(dtype).tobytes() for y in range(h))

    def chunk(kind: bytes, body: bytes) -> bytes:
        crc = zlib.crc32(kind + body) & 0xFFFFFFFF
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", crc)

    header = struct.pack(">IIBBBBB", w, h, depth, color_type, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(rows))
        + chunk(b"IEND", b"")
    )


def pgm_bytes(pixels: NDArray[np.generic], maxval: int = 255) -> bytes:
    h, w = pixels.shape
    dtype = ">u2" if maxval > 255 else np.uint8
    return f"P5\n{w} {h}\n{maxval}\n".encode() + pixels.astype(dtype).tobytes()


def write_map(
    folder: Path,
    image: bytes,
    name: str = "m.pgm",
    mode: str = "trinary",
    negate: object = 0,
    occ: object = 0.65,
    free: object = 0.196,
) -> Path:
    (folder / name).write_bytes(image)
    y = folder / "m.yaml"
    y.write_text(YAML_OK.format(image=name, mode=mode, negate=negate, occ=occ, free=free))
    return y


def cells_of(grey: ArrayLike, tmp_path: Path, **yaml_values: Any) -> NDArray[np.int8]:
    """Load a one-row 8-bit PGM holding ``grey`` with the given YAML values."""
    image = pgm_bytes(np.asarray(grey).reshape(1, -1))
    return load_map(write_map(tmp_path, image, **yaml_values)).data[0]


def read_image(path: Path) -> NDArray[Any]:
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    assert image is not None, path
    return np.asarray(image)


def value_counts(a: NDArray[np.generic]) -> dict[int, int]:
    u, c = np.unique(a, return_counts=True)
    return {int(k): int(n) for k, n in zip(u, c)}


# ------------------------------------------------------------------------------------------
# Real maps: the counts their PROVENANCE.txt files give


REAL_MAPS = [
    # yaml, (H, W), resolution, origin, counts
    (
        DATA / "nav2_bringup/tb3_sandbox.yaml",
        (384, 384),
        0.05,
        (-10.0, -10.0, 0.0),
        {-1: 138683, 0: 7903, 100: 870},
    ),
    (DATA / "nav2_bringup/depot.yaml", (307, 604), 0.05, (0.0, 0.0, 0.0), {0: 179481, 100: 5947}),
    (
        DATA / "nav2_bringup/depot_keepout.yaml",
        (307, 604),
        0.05,
        (0.0, 0.0, 0.0),
        {0: 154215, 100: 31213},
    ),
    (
        DATA / "willow_garage/willow-2010-02-18-0.10.yaml",
        (608, 566),
        0.1,
        (0.0, 0.0, 0.0),
        {-1: 234377, 0: 109207, 100: 544},
    ),
    (
        DATA / "nav2_keepout_demo/keepout_mask.yaml",
        (42, 38),
        0.1,
        (-0.45, -0.45, 0.0),
        {0: 1413, 100: 183},
    ),
]

WAREHOUSE = [
    (
        SHARED / "nav2_bringup/warehouse.yaml",
        (1674, 1006),
        0.03,
        (-15.1, -25.0, 0.0),
        {-1: 230801, 0: 1422292, 100: 30951},
    ),
    (
        SHARED / "nav2_bringup/warehouse_keepout.yaml",
        (1674, 1006),
        0.03,
        (-15.1, -25.0, 0.0),
        {-1: 229037, 0: 1388265, 100: 66742},
    ),
]


@pytest.mark.parametrize(
    ("yaml_path", "shape", "resolution", "origin", "counts"),
    REAL_MAPS + WAREHOUSE,
    ids=[p[0].stem for p in REAL_MAPS + WAREHOUSE],
)
def test_real_maps_load_to_their_provenance_counts(
    yaml_path: Path,
    shape: tuple[int, int],
    resolution: float,
    origin: tuple[float, float, float],
    counts: dict[int, int],
) -> None:
    if not yaml_path.exists():
        # Only the warehouse maps are read from the shared folder (1.7 MB images, not copied).
        pytest.skip(f"{yaml_path} absent: the warehouse images are not copied into tests/")
    grid = load_map(yaml_path)
    assert grid.shape == shape
    assert grid.resolution == resolution
    assert grid.origin == Pose2D(*origin)
    assert value_counts(grid.data) == counts
    assert grid.data.flags.c_contiguous


def test_real_map_rows_are_flipped_against_the_image() -> None:
    yaml_path = DATA / "willow_garage/willow-2010-02-18-0.10.yaml"
    image = read_image(yaml_path.with_suffix(".pgm"))
    grid = load_map(yaml_path)
    # Willow is trinary 0.65/0.196 with negate 0: image 254 is free, 0 occupied.
    assert np.array_equal(grid.data == 0, image[::-1] >= 206)
    assert np.array_equal(grid.data == 100, image[::-1] <= 89)


def test_metadata_of_a_real_map() -> None:
    meta = read_map_yaml(DATA / "nav2_bringup/tb3_sandbox.yaml")
    assert meta == MapMetadata(
        image=(DATA / "nav2_bringup/tb3_sandbox.pgm").absolute(),
        resolution=0.05,
        origin=Pose2D(-10.0, -10.0, 0.0),
        negate=False,
        occupied_thresh=0.65,
        free_thresh=0.196,
        mode=MapMode.TRINARY,
    )
    assert meta.image.is_absolute()


# ------------------------------------------------------------------------------------------
# nav2 semantics on synthetic images


def test_trinary_levels_and_the_205_pitfall(tmp_path: Path) -> None:
    grey = [0, 89, 90, 205, 254, 255]
    # occ = 1 - g/255: 1.0, 0.651, 0.647, 0.196, 0.004, 0.0
    assert cells_of(grey, tmp_path, free=0.196).tolist() == [100, 100, -1, -1, 0, 0]
    # nav2's default save threshold 0.25 turns map_saver's unknown grey 205 into free space.
    assert cells_of(grey, tmp_path, free=0.25).tolist() == [100, 100, -1, 0, 0, 0]


def test_thresholds_are_inclusive(tmp_path: Path) -> None:
    # occ of grey 0 is exactly 1.0 and of grey 255 exactly 0.0: >= and <= include the ties
    # (nav2 before the Eigen loader used > and <, which left both unknown).
    assert cells_of([0, 128, 255], tmp_path, occ=1.0, free=0.0).tolist() == [100, -1, 0]


def test_comparisons_are_float32_like_nav2(tmp_path: Path) -> None:
    # occupied_thresh equal in float64 to grey 65's occupancy 1 - 65/255. nav2 compares the
    # float32 occupancy (0.745098) with the threshold cast to float32 (0.74509805): not occupied.
    thresh = 1 - 65 / 255
    assert cells_of([64, 65, 66], tmp_path, occ=repr(thresh), free=0.196).tolist() == [100, -1, -1]


def test_negate_swaps_black_and_white(tmp_path: Path) -> None:
    assert cells_of([0, 128, 255], tmp_path, negate=1).tolist() == [0, -1, 100]
    assert cells_of([0, 128, 255], tmp_path, negate="true").tolist() == [0, -1, 100]
    assert cells_of([0, 128, 255], tmp_path, negate="false").tolist() == [100, -1, 0]


def test_scale_mode_matches_a_float64_reference_away_from_ties(tmp_path: Path) -> None:
    grey = np.arange(256)
    for occ_t, free_t in ((0.65, 0.25), (0.9, 0.1), (0.65, 0.196), (1.0, 0.0)):
        got = cells_of(grey, tmp_path, mode="scale", occ=occ_t, free=free_t)
        occ = 1.0 - grey / 255.0
        scaled = (occ - free_t) / (occ_t - free_t) * 100.0
        want = np.where(occ >= occ_t, 100, np.where(occ <= free_t, 0, np.floor(scaled + 0.5)))
        near_tie = (
            (np.abs(occ - occ_t) < 1e-6)
            | (np.abs(occ - free_t) < 1e-6)
            | (np.abs(scaled - np.floor(scaled) - 0.5) < 1e-4)
        )
        assert np.array_equal(got[~near_tie], want[~near_tie]), (occ_t, free_t)
        assert near_tie.sum() <= 8  # the comparison covers nearly every level


def test_scale_mode_known_values(tmp_path: Path) -> None:
    # grey 128: occ 0.498039, (0.498039 - 0.25) / 0.4 * 100 = 62.01 -> 62
    # grey 160: occ 0.372549 -> 30.64 -> 31; 205: occ 0.196 <= 0.25 -> 0
    got = cells_of([0, 128, 160, 205, 255], tmp_path, mode="scale", occ=0.65, free=0.25)
    assert got.tolist() == [100, 62, 31, 0, 0]


def test_raw_mode_uses_grey_directly_and_ignores_negate(tmp_path: Path) -> None:
    grey = np.arange(256)
    want = np.where(grey <= 100, grey, -1)
    assert np.array_equal(cells_of(grey, tmp_path, mode="raw"), want)
    assert np.array_equal(cells_of(grey, tmp_path, mode="raw", negate=1), want)


@pytest.mark.parametrize("spelling", ["Trinary", "SCALE", "Raw", " raw "])
def test_mode_is_case_insensitive(tmp_path: Path, spelling: str) -> None:
    meta = read_map_yaml(write_map(tmp_path, pgm_bytes(np.zeros((1, 1))), mode=spelling))
    assert meta.mode is MapMode(spelling.strip().lower())


def test_mode_defaults_to_trinary(tmp_path: Path) -> None:
    (tmp_path / "m.pgm").write_bytes(pgm_bytes(np.array([[0, 205, 254]])))
    y = tmp_path / "m.yaml"
    y.write_text(YAML_OK.format(image="m.pgm", mode="x", negate=0, occ=0.65, free=0.196).replace("mode: x\n", ""))
    assert read_map_yaml(y).mode is MapMode.TRINARY
    assert load_map(y).data.tolist() == [[100, -1, 0]]


def test_image_rows_flip_and_geometry(tmp_path: Path) -> None:
    image = np.array([[0, 0, 0], [254, 254, 254]])  # top row black, bottom row white
    grid = load_map(write_map(tmp_path, pgm_bytes(image)))
    assert grid.data.tolist() == [[0, 0, 0], [100, 100, 100]]  # row 0 = bottom image row
    assert grid.resolution == 0.05
    assert grid.origin == Pose2D(1.5, -2.25, 0.5)
    assert grid.data.dtype == np.int8


def test_colour_pixels_use_rec601_luma_in_rgb_order(tmp_path: Path) -> None:
    rgb = np.array([[[255, 0, 0], [0, 255, 0], [0, 0, 255], [60, 60, 60], [200, 100, 50]]])
    grid = load_map(write_map(tmp_path, png_bytes(rgb, color_type=2), name="m.png", mode="raw"))
    # GraphicsMagick luma (306 R + 601 G + 117 B) >> 10: red 76, green 149 (> 100: unknown),
    # blue 29, grey 60 stays 60, (200, 100, 50) -> 124 (unknown).
    assert grid.data.tolist() == [[76, -1, 29, 60, -1]]


def test_alpha_below_255_is_unknown_in_trinary_and_scale(tmp_path: Path) -> None:
    ga = np.array([[[0, 255], [0, 254], [254, 0], [254, 255]]])  # grey + alpha
    png = png_bytes(ga, color_type=4)
    assert load_map(write_map(tmp_path, png, name="m.png")).data.tolist() == [[100, -1, -1, 0]]
    got = load_map(write_map(tmp_path, png, name="m.png", mode="scale", free=0.25))
    assert got.data.tolist() == [[100, -1, -1, 0]]
    rgba = np.array([[[0, 0, 0, 255], [0, 0, 0, 1], [40, 40, 40, 0]]])
    got = load_map(write_map(tmp_path, png_bytes(rgba, color_type=6), name="m.png"))
    assert got.data.tolist() == [[100, -1, -1]]


def test_raw_mode_ignores_alpha(tmp_path: Path) -> None:
    ga = np.array([[[7, 255], [7, 0], [100, 3]]])
    got = load_map(write_map(tmp_path, png_bytes(ga, color_type=4), name="m.png", mode="raw"))
    assert got.data.tolist() == [[7, 7, 100]]


def test_sixteen_bit_images_reduce_like_graphicsmagick(tmp_path: Path) -> None:
    raw16 = np.array([[0, 7 * 257, 100 * 257, 100 * 257 + 256, 101 * 257 - 1, 65535]])
    want = [[0, 7, 100, 100, 100, -1]]  # v // 257: 26212 and 26213 both give 100
    got = load_map(write_map(tmp_path, pgm_bytes(raw16, maxval=65535), mode="raw"))
    assert got.data.tolist() == want
    got = load_map(write_map(tmp_path, png_bytes(raw16, 0, depth=16), name="m.png", mode="raw"))
    assert got.data.tolist() == want


def test_pgm_maxval_is_stretched_to_full_range(tmp_path: Path) -> None:
    # maxval 100: 100 is white (255), 50 -> round(50 * 65535 / 100) // 257 = 127
    got = load_map(write_map(tmp_path, pgm_bytes(np.array([[0, 50, 100]]), maxval=100), mode="raw"))
    assert got.data.tolist() == [[0, -1, -1]]
    got = load_map(write_map(tmp_path, pgm_bytes(np.array([[0, 50, 100]]), maxval=100)))
    assert got.data.tolist() == [[100, -1, 0]]


def test_bmp_and_ascii_pgm_images(tmp_path: Path) -> None:
    ok, bmp = cv2.imencode(".bmp", np.array([[0, 205, 254]], dtype=np.uint8))
    assert ok
    assert load_map(write_map(tmp_path, bmp.tobytes(), name="m.bmp")).data.tolist() == [[100, -1, 0]]
    ascii_pgm = b"P2\n# comment\n3 1\n255\n0 205 254\n"
    assert load_map(write_map(tmp_path, ascii_pgm, name="a.pgm")).data.tolist() == [[100, -1, 0]]


def test_image_paths_relative_to_the_yaml_folder_or_absolute(tmp_path: Path) -> None:
    (tmp_path / "img").mkdir()
    (tmp_path / "img" / "x.pgm").write_bytes(pgm_bytes(np.array([[0]])))
    y = tmp_path / "sub" / "m.yaml"
    y.parent.mkdir()
    y.write_text(YAML_OK.format(image="../img/x.pgm", mode="trinary", negate=0, occ=0.65, free=0.2))
    assert load_map(y).data.tolist() == [[100]]
    absolute = (tmp_path / "img" / "x.pgm").absolute()
    y.write_text(YAML_OK.format(image=absolute, mode="trinary", negate=0, occ=0.65, free=0.2))
    assert read_map_yaml(y).image == absolute
    assert load_map(y).data.tolist() == [[100]]


def test_decode_lut_is_the_loader_table() -> None:
    meta = MapMetadata(Path("x"), 1.0, Pose2D(), False, 0.65, 0.196, MapMode.TRINARY)
    lut = decode_lut(meta)
    assert lut.shape == (256,)
    assert lut.dtype == np.int8
    # occupied: grey 0..89 (occ >= 0.65); free: 206..255 (occ <= 0.196; 205 has occ 0.19608).
    assert value_counts(lut) == {100: 90, -1: 116, 0: 50}
    assert lut[89] == 100 and lut[90] == -1 and lut[205] == -1 and lut[206] == 0


# ------------------------------------------------------------------------------------------
# YAML errors: one line, naming the file and the key, "expected ..., got ..."


def bad_yaml_cases() -> list[tuple[str, str, str]]:
    good = {
        "image": "m.pgm",
        "resolution": "0.05",
        "origin": "[0.0, 0.0, 0.0]",
        "negate": "0",
        "occupied_thresh": "0.65",
        "free_thresh": "0.196",
    }

    def doc(**changes: str | None) -> str:
        d = {**good, **changes}
        return "".join(f"{k}: {v}\n" for k, v in d.items() if v is not None)

    cases = [(f"missing-{k}", doc(**{k: None}), k) for k in good]
    cases += [
        ("resolution-str", doc(resolution='"abc"'), "resolution"),
        ("resolution-quoted-number", doc(resolution='"0.05"'), "resolution"),
        ("resolution-bool", doc(resolution="true"), "resolution"),
        ("resolution-zero", doc(resolution="0"), "resolution"),
        ("resolution-negative", doc(resolution="-0.05"), "resolution"),
        ("resolution-inf", doc(resolution=".inf"), "resolution"),
        ("resolution-nan", doc(resolution=".nan"), "resolution"),
        ("origin-two", doc(origin="[0.0, 0.0]"), "origin"),
        ("origin-four", doc(origin="[0, 0, 0, 0]"), "origin"),
        ("origin-str", doc(origin='"0 0 0"'), "origin"),
        ("origin-text-item", doc(origin="[0, a, 0]"), "origin"),
        ("origin-nan", doc(origin="[0, .nan, 0]"), "origin"),
        ("origin-mapping", doc(origin="{x: 0}"), "origin"),
        ("negate-maybe", doc(negate="maybe"), "negate"),
        ("negate-float", doc(negate="0.5"), "negate"),
        ("negate-list", doc(negate="[0]"), "negate"),
        ("occupied-above-1", doc(occupied_thresh="1.5"), "occupied_thresh"),
        ("occupied-str", doc(occupied_thresh="high"), "occupied_thresh"),
        ("free-negative", doc(free_thresh="-0.1"), "free_thresh"),
        ("free-nan", doc(free_thresh=".nan"), "free_thresh"),
        ("occupied-equals-free", doc(occupied_thresh="0.5", free_thresh="0.5"), "occupied_thresh"),
        ("occupied-below-free", doc(occupied_thresh="0.2", free_thresh="0.5"), "free_thresh"),
        ("mode-unknown", doc() + "mode: fancy\n", "mode"),
        ("mode-number", doc() + "mode: 3\n", "mode"),
        ("image-empty", doc(image='""'), "image"),
        ("image-number", doc(image="5"), "image"),
        ("image-null", doc(image="null"), "image"),
    ]
    return cases


@pytest.mark.parametrize(("text", "key"), [c[1:] for c in bad_yaml_cases()], ids=[c[0] for c in bad_yaml_cases()])
def test_bad_yaml_values_name_file_and_key(tmp_path: Path, text: str, key: str) -> None:
    (tmp_path / "m.pgm").write_bytes(pgm_bytes(np.array([[0]])))
    y = tmp_path / "m.yaml"
    y.write_text(text)
    with pytest.raises(MapFileError) as info:
        load_map(y)
    msg = str(info.value)
    assert str(y) in msg
    assert f"'{key}" in msg  # 'origin' or 'origin[1]'
    assert "expected" in msg and "got" in msg
    assert "\n" not in msg


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("image: [m.pgm\nresolution: 0.05\n", "expected valid YAML"),
        ("key: value: other\n", "expected valid YAML"),
        ("- image\n- resolution\n", "expected a YAML mapping"),
        ("just a string\n", "expected a YAML mapping"),
        ("", "got an empty file"),
        ("\x00\x01\x02", "expected valid YAML"),
    ],
    ids=["unclosed-flow", "nested-colon", "list", "scalar", "empty", "binary"],
)
def test_unparseable_or_non_mapping_yaml(tmp_path: Path, text: str, fragment: str) -> None:
    y = tmp_path / "m.yaml"
    y.write_text(text)
    with pytest.raises(MapFileError) as info:
        load_map(y)
    msg = str(info.value)
    assert str(y) in msg and fragment in msg and "got" in msg
    assert "\n" not in msg


def test_missing_yaml_and_directory(tmp_path: Path) -> None:
    with pytest.raises(MapFileError, match="expected an existing map YAML file, got no such file"):
        load_map(tmp_path / "nope.yaml")
    (tmp_path / "d.yaml").mkdir()
    with pytest.raises(MapFileError, match="got a directory"):
        load_map(tmp_path / "d.yaml")


@pytest.mark.parametrize(
    ("image", "fragment"),
    [
        (None, "got no such file"),
        (b"", "got 0 bytes"),
        (b"\x89PNG garbage garbage garbage", "OpenCV cannot decode"),
        (b"not an image at all", "OpenCV cannot decode"),
        (b"P5\n0 0\n255\n", "expected"),
        (b"P5\n4 4\n255\n\x00", "expected"),  # truncated pixel data
    ],
    ids=["missing", "zero-bytes", "bad-png", "text", "zero-by-zero", "truncated"],
)
def test_bad_images_name_image_yaml_and_key(tmp_path: Path, image: bytes | None, fragment: str) -> None:
    y = tmp_path / "m.yaml"
    y.write_text(YAML_OK.format(image="m.pgm", mode="trinary", negate=0, occ=0.65, free=0.196))
    if image is not None:
        (tmp_path / "m.pgm").write_bytes(image)
    with pytest.raises(MapFileError) as info:
        load_map(y)
    msg = str(info.value)
    assert str(tmp_path / "m.pgm") in msg and str(y) in msg and "'image'" in msg
    assert fragment in msg and "expected" in msg
    assert "\n" not in msg


def test_image_that_is_a_directory(tmp_path: Path) -> None:
    (tmp_path / "m.pgm").mkdir()
    y = tmp_path / "m.yaml"
    y.write_text(YAML_OK.format(image="m.pgm", mode="trinary", negate=0, occ=0.65, free=0.196))
    with pytest.raises(MapFileError, match="got a directory"):
        load_map(y)


# ------------------------------------------------------------------------------------------
# Saving


def grid_strategy(values: list[int]) -> st.SearchStrategy[OccupancyGrid]:
    def floats(lo: float, hi: float) -> st.SearchStrategy[float]:
        return st.floats(lo, hi, allow_nan=False, allow_infinity=False)

    @st.composite
    def build(draw: st.DrawFn) -> OccupancyGrid:
        h = draw(st.integers(1, 12))
        w = draw(st.integers(1, 12))
        cells = draw(st.lists(st.sampled_from(values), min_size=h * w, max_size=h * w))
        res = draw(floats(1e-4, 100.0))
        origin = Pose2D(
            draw(floats(-1e6, 1e6)),
            draw(floats(-1e6, 1e6)),
            draw(floats(-math.pi, math.pi)),
        )
        return OccupancyGrid(np.array(cells, dtype=np.int8).reshape(h, w), res, origin)

    return build()


ROUND_TRIPS = [
    (MapMode.TRINARY, "pgm", [-1, 0, 100]),
    (MapMode.TRINARY, "png", [-1, 0, 100]),
    (MapMode.TRINARY, "bmp", [-1, 0, 100]),
    (MapMode.SCALE, "png", list(range(-1, 101))),
    (MapMode.RAW, "pgm", list(range(-1, 101))),
    (MapMode.RAW, "png", list(range(-1, 101))),
    (MapMode.RAW, "bmp", list(range(-1, 101))),
]


@pytest.mark.parametrize(("mode", "fmt", "values"), ROUND_TRIPS, ids=[f"{m.value}-{f}" for m, f, _ in ROUND_TRIPS])
def test_save_then_load_round_trips_exactly(mode: MapMode, fmt: str, values: list[int]) -> None:
    @settings(max_examples=25, deadline=None)
    @given(grid=grid_strategy(values))
    def check(grid: OccupancyGrid) -> None:
        with tempfile.TemporaryDirectory() as d:
            out = save_map(grid, Path(d) / "map.yaml", mode=mode, image_format=fmt)
            assert out == Path(d) / "map.yaml"
            back = load_map(out)
            assert np.array_equal(back.data, grid.data)
            assert back.resolution == grid.resolution
            assert back.origin == grid.origin
            assert sorted(p.name for p in Path(d).iterdir()) == sorted(["map.yaml", f"map.{fmt}"])

    check()


@settings(max_examples=40, deadline=None)
@given(
    free=st.floats(0.0, 0.6),
    band=st.floats(0.4, 1.0),
    cells=st.lists(st.integers(-1, 100), min_size=1, max_size=40),
)
def test_scale_round_trips_for_any_band_of_at_least_0_4(free: float, band: float, cells: list[int]) -> None:
    occupied = min(1.0, free + band)
    grid = OccupancyGrid(np.array(cells, dtype=np.int8).reshape(1, -1), 0.05)
    with tempfile.TemporaryDirectory() as d:
        out = save_map(grid, Path(d) / "m.yaml", mode="scale", occupied_thresh=occupied, free_thresh=free)
        meta = read_map_yaml(out)
        assert (meta.occupied_thresh, meta.free_thresh) == (occupied, free)
        assert np.array_equal(load_map(out).data, grid.data)


def test_scale_levels_cover_every_value_and_keep_map_saver_ends() -> None:
    every = np.arange(-1, 101, dtype=np.int8).reshape(1, -1)
    with tempfile.TemporaryDirectory() as d:
        out = save_map(OccupancyGrid(every, 0.1), Path(d) / "s.yaml", mode=MapMode.SCALE)
        assert out.with_suffix(".png").exists()
        image = read_image(out.with_suffix(".png"))
        assert image.shape == (1, 102, 4)
        grey, alpha = image[0, :, 0], image[0, :, 3]
        assert alpha.tolist() == [0] + [255] * 101
        assert grey[1] == 255 and grey[101] == 0  # value 0 white, 100 black, as map_saver
        assert np.all(np.diff(grey[1:].astype(int)) < 0)  # darker for every higher value
        assert np.array_equal(load_map(out).data, every)


def test_trinary_classifies_like_map_saver(tmp_path: Path) -> None:
    values = np.array([[-1, -50, 0, 1, 25, 26, 64, 65, 99, 100, 120]], dtype=np.int8)
    out = save_map(OccupancyGrid(values, 0.05), tmp_path / "t.yaml")
    image = read_image(tmp_path / "t.pgm")
    assert image.tolist() == [[205, 205, 254, 254, 254, 205, 205, 0, 0, 0, 205]]
    assert load_map(out).data.tolist() == [[-1, -1, 0, 0, 0, -1, -1, 100, 100, 100, -1]]


def test_trinary_yaml_records_thresholds_that_reload_unknown(tmp_path: Path) -> None:
    out = save_map(OccupancyGrid.filled(2, 2, 0.05, value=-1), tmp_path / "t.yaml", free_thresh=0.25)
    doc = yaml.safe_load(out.read_text())
    assert doc == {
        "image": "t.pgm",
        "mode": "trinary",
        "resolution": 0.05,
        "origin": [0.0, 0.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    assert list(out.read_text().splitlines()[0:2]) == ["image: t.pgm", "mode: trinary"]
    assert load_map(out).data.tolist() == [[-1, -1], [-1, -1]]


def test_yaml_floats_are_exact_and_yaml11_readable(tmp_path: Path) -> None:
    origin = Pose2D(-15.123456789012345, 1e-05, -3.0e-17)
    grid = OccupancyGrid(np.zeros((1, 1), dtype=np.int8), 1e-05, origin)
    out = save_map(grid, tmp_path / "f.yaml", mode="raw", occupied_thresh=0.9, free_thresh=1e-07)
    doc = yaml.safe_load(out.read_text())
    assert doc["resolution"] == 1e-05 and isinstance(doc["resolution"], float)
    assert doc["origin"] == [origin.x, origin.y, origin.theta]
    assert doc["free_thresh"] == 1e-07
    assert load_map(out).origin == origin


def test_odd_image_names_are_quoted(tmp_path: Path) -> None:
    grid = OccupancyGrid(np.array([[0, 100]], dtype=np.int8), 0.05)
    out = save_map(grid, tmp_path / "my map: v2 #1.yaml")
    assert yaml.safe_load(out.read_text())["image"] == "my map: v2 #1.pgm"
    assert load_map(out) == grid


def test_save_overwrites_atomically_and_leaves_no_temp_files(tmp_path: Path) -> None:
    a = OccupancyGrid(np.array([[0, 100]], dtype=np.int8), 0.05)
    b = OccupancyGrid(np.array([[100, -1], [0, 0]], dtype=np.int8), 0.1, Pose2D(1.0, 2.0, 0.0))
    save_map(a, tmp_path / "m.yaml")
    save_map(b, tmp_path / "m.yaml")
    assert load_map(tmp_path / "m.yaml") == b
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.pgm", "m.yaml"]


def test_save_accepts_yml_and_creates_the_folder(tmp_path: Path) -> None:
    grid = OccupancyGrid(np.array([[0, 100]], dtype=np.int8), 0.05)
    out = save_map(grid, tmp_path / "new" / "deeper" / "m.yml", image_format="PNG")
    assert (tmp_path / "new" / "deeper" / "m.png").exists()
    assert load_map(out) == grid


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"mode": "fancy"}, "mode"),
        ({"mode": 3}, "mode"),
        ({"occupied_thresh": 1.5}, "occupied_thresh"),
        ({"occupied_thresh": math.nan}, "occupied_thresh"),
        ({"occupied_thresh": "0.6"}, "occupied_thresh"),
        ({"free_thresh": -0.1}, "free_thresh"),
        ({"occupied_thresh": 0.3, "free_thresh": 0.3}, "occupied_thresh"),
        ({"image_format": "jpg"}, "image_format"),
        ({"mode": "scale", "image_format": "pgm"}, "image_format"),  # unknown cells need alpha
        ({"mode": "scale", "occupied_thresh": 0.45, "free_thresh": 0.25}, "occupied_thresh"),
    ],
    ids=["mode", "mode-int", "occ>1", "occ-nan", "occ-str", "free<0", "occ=free", "jpg", "scale-pgm", "narrow"],
)
def test_save_errors_write_nothing(tmp_path: Path, kwargs: dict[str, object], key: str) -> None:
    grid = OccupancyGrid(np.array([[-1, 0, 50, 100]], dtype=np.int8), 0.05)
    target = tmp_path / "out" / "m.yaml"
    target.parent.mkdir()
    with pytest.raises(MapFileError) as info:
        save_map(grid, target, **kwargs)  # type: ignore[arg-type]
    msg = str(info.value)
    assert str(target) in msg and key in msg and "expected" in msg and "got" in msg
    assert "\n" not in msg
    assert list(target.parent.iterdir()) == []


def test_save_needs_a_yaml_file_name(tmp_path: Path) -> None:
    grid = OccupancyGrid(np.zeros((1, 1), dtype=np.int8), 0.05)
    with pytest.raises(MapFileError, match=r"\.yaml or \.yml"):
        save_map(grid, tmp_path / "m.pgm")
    (tmp_path / "d.yaml").mkdir()
    with pytest.raises(MapFileError, match="got a directory"):
        save_map(grid, tmp_path / "d.yaml")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.yaml"]


def test_scale_without_unknown_cells_may_use_pgm(tmp_path: Path) -> None:
    grid = OccupancyGrid(np.arange(0, 101, dtype=np.int8).reshape(1, -1), 0.05)
    out = save_map(grid, tmp_path / "s.yaml", mode=MapMode.SCALE, image_format="pgm")
    assert load_map(out) == grid


def test_failed_yaml_write_removes_the_new_image(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def fail(path: object, text: str) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(mapfile, "atomic_write_text", fail)
    grid = OccupancyGrid(np.zeros((1, 1), dtype=np.int8), 0.05)
    with pytest.raises(MapFileError, match="No space left"):
        save_map(grid, tmp_path / "m.yaml")
    assert list(tmp_path.iterdir()) == []
