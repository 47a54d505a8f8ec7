"""The border registry: add / list / remove / undo, JSON round trip, malformed files, atomic saves."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from virtual_borders import Border, KeepOffSide, RegistryError, apply_borders
from virtual_borders.core.grid import OccupancyGrid
from virtual_borders.io import atomic
from virtual_borders.io.registry import (
    FORMAT,
    VERSION,
    Registry,
    borders_summary,
    load_registry,
    registry_path_for,
    same_file,
    save_registry,
)

SQ = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
TRI = np.array([[0.2, 0.2], [1.8, 0.3], [0.9, 1.7]])


def border(poly: np.ndarray = SQ, side: KeepOffSide = KeepOffSide.INSIDE, **kw: Any) -> Border:
    return Border.with_side(poly, side, **kw)


def fields(b: Border) -> tuple[Any, ...]:
    return (b.id, b.polygon.tolist(), b.seed.tolist(), b.value, b.created, b.source, b.meta, b.side)


def test_registry_path_sits_beside_the_posterior() -> None:
    assert registry_path_for("out/taught/map.yaml") == Path("out/taught/map.borders.json")
    assert registry_path_for(Path("/x/lab.yml")) == Path("/x/lab.borders.json")


def test_add_gives_sequential_unique_ids_and_keeps_order(tmp_path: Path) -> None:
    r = Registry(prior=tmp_path / "prior.yaml")
    r1 = r.add(border(source="a"))
    r2 = r1.add(border(TRI, KeepOffSide.OUTSIDE, source="b"))
    assert r.borders == ()  # immutable: add returns a new registry
    assert r1.ids() == ["b1"]
    assert r2.ids() == ["b1", "b2"]
    assert [b.source for b in r2.borders] == ["a", "b"]
    assert r2.borders[1].side is KeepOffSide.OUTSIDE


def test_add_keeps_an_unused_explicit_id_and_refuses_a_used_one(tmp_path: Path) -> None:
    r = Registry(prior=tmp_path / "p.yaml").add(border(id="carpet"))
    assert r.ids() == ["carpet"]
    with pytest.raises(RegistryError, match="carpet"):
        r.add(border(id="carpet"))


def test_generated_ids_never_collide_with_explicit_ones(tmp_path: Path) -> None:
    r = Registry(prior=tmp_path / "p.yaml").add(border(id="b2")).add(border()).add(border())
    assert len(set(r.ids())) == 3


def test_remove_and_undo(tmp_path: Path) -> None:
    r = Registry(prior=tmp_path / "p.yaml")
    for _ in range(3):
        r = r.add(border())
    assert r.remove("b2").ids() == ["b1", "b3"]
    assert r.undo().ids() == ["b1", "b2"]
    # Removed ids are not reused.
    assert r.remove("b3").add(border()).ids() == ["b1", "b2", "b4"]
    assert r.undo().undo().undo().ids() == []


def test_remove_unknown_id_names_it_and_the_known_ones(tmp_path: Path) -> None:
    r = Registry(prior=tmp_path / "p.yaml").add(border())
    with pytest.raises(RegistryError, match=r"'b9'.*b1"):
        r.remove("b9")


def test_undo_of_an_empty_registry_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(RegistryError, match="no border"):
        Registry(prior=tmp_path / "p.yaml").undo()


def test_posterior_is_the_fusion_of_all_borders(tmp_path: Path) -> None:
    prior = OccupancyGrid.filled(30, 20, 0.1, value=-1)
    r = Registry(prior=tmp_path / "p.yaml").add(border(SQ)).add(border(TRI, value=50))
    assert r.posterior(prior) == apply_borders(prior, r.borders)
    assert r.undo().undo().posterior(prior) == prior


def test_json_round_trip(tmp_path: Path) -> None:
    prior = tmp_path / "maps" / "lab.yaml"
    r = Registry(prior=prior, extra={"note": "kept"})
    r = r.add(border(SQ, created=1765522800.25, source="markers", meta={"trial": 3, "path": [[1, 2]]}))
    r = r.add(border(TRI, KeepOffSide.OUTSIDE, value=55, source="cli"))
    r = r.add(border(SQ * 2)).remove("b1")
    path = tmp_path / "taught" / "lab.borders.json"
    assert save_registry(r, path) == path
    back = load_registry(path)
    assert [fields(b) for b in back.borders] == [fields(b) for b in r.borders]
    assert back.next_id == r.next_id == 4
    assert back.frame_id == "map"
    assert back.extra == {"note": "kept"}
    assert same_file(back.prior, prior)
    # Saving what was loaded gives the same bytes.
    again = tmp_path / "taught" / "again.borders.json"
    save_registry(back, again)
    assert again.read_text() == path.read_text()


def test_file_is_human_readable_json_in_the_documented_layout(tmp_path: Path) -> None:
    prior = tmp_path / "maps" / "lab.yaml"
    path = tmp_path / "taught" / "lab.borders.json"
    save_registry(Registry(prior=prior).add(border(SQ, created=0.0, source="cli")), path)
    text = path.read_text(encoding="utf-8")
    assert "\n" in text.strip()  # indented, not one long line
    doc = json.loads(text)
    assert doc["format"] == FORMAT
    assert doc["version"] == VERSION
    assert doc["frame_id"] == "map"
    assert doc["prior"] == "../maps/lab.yaml"  # relative to the registry file
    assert doc["next_id"] == 2
    (b,) = doc["borders"]
    assert b["id"] == "b1"
    assert b["side"] == "inside"
    assert b["value"] == 100
    assert b["polygon"] == SQ.tolist()
    assert len(b["seed"]) == 2
    assert b["created_utc"] == "1970-01-01T00:00:00Z"
    assert b["source"] == "cli"


def test_prior_path_survives_moving_the_folder(tmp_path: Path) -> None:
    # Both the registry and the prior live under one project folder that gets moved.
    (tmp_path / "proj" / "maps").mkdir(parents=True)
    (tmp_path / "proj" / "maps" / "lab.yaml").write_text("x")
    save_registry(Registry(prior=tmp_path / "proj" / "maps" / "lab.yaml").add(border()),
                  tmp_path / "proj" / "out" / "lab.borders.json")
    os.rename(tmp_path / "proj", tmp_path / "moved")
    back = load_registry(tmp_path / "moved" / "out" / "lab.borders.json")
    assert back.prior.resolve() == (tmp_path / "moved" / "maps" / "lab.yaml").resolve()
    assert back.prior.exists()


def test_borders_summary(tmp_path: Path) -> None:
    r = Registry(prior=tmp_path / "p.yaml").add(border(SQ, created=0.0, source="cli"))
    (row,) = borders_summary(r.borders)
    assert row["id"] == "b1"
    assert row["side"] == "inside"
    assert row["value"] == 100
    assert row["vertices"] == 4
    assert row["length_m"] == pytest.approx(4.0)
    assert row["area_m2"] == pytest.approx(1.0)
    assert row["source"] == "cli"
    assert row["created_utc"] == "1970-01-01T00:00:00Z"


# ---------------------------------------------------------------------------------------------
# Malformed files: RegistryError naming the file and the key.


def good_doc() -> dict[str, Any]:
    return {
        "format": FORMAT,
        "version": VERSION,
        "frame_id": "map",
        "prior": "lab.yaml",
        "next_id": 2,
        "borders": [{"id": "b1", "side": "inside", "value": 100, "seed": [0.5, 0.5], "polygon": SQ.tolist()}],
    }


def write(tmp_path: Path, doc: Any) -> Path:
    path = tmp_path / "lab.borders.json"
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return path


def test_good_doc_loads(tmp_path: Path) -> None:
    r = load_registry(write(tmp_path, good_doc()))
    assert r.ids() == ["b1"]
    assert r.prior == tmp_path / "lab.yaml"


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(RegistryError, match=r"nope\.borders\.json.*no such"):
        load_registry(tmp_path / "nope.borders.json")


@pytest.mark.parametrize("text", ["", "{", "not json", "\xff\xfe"])
def test_not_json(tmp_path: Path, text: str) -> None:
    path = tmp_path / "lab.borders.json"
    path.write_bytes(text.encode("latin-1"))
    with pytest.raises(RegistryError, match=r"lab\.borders\.json"):
        load_registry(path)


def mutate(doc: dict[str, Any], dotted: str, value: Any) -> dict[str, Any]:
    """Set (or with value ... delete) a key; 'borders.0.seed' reaches into the list."""
    parts = dotted.split(".")
    node: Any = doc
    for p in parts[:-1]:
        node = node[int(p)] if isinstance(node, list) else node[p]
    last: Any = int(parts[-1]) if isinstance(node, list) else parts[-1]
    if value is ...:
        del node[last]
    else:
        node[last] = value
    return doc


@pytest.mark.parametrize(
    ("key", "value", "named"),
    [
        ("format", "something-else", "'format'"),
        ("format", ..., "'format'"),
        ("version", 3, "'version'"),
        ("version", "1", "'version'"),
        ("prior", ..., "'prior'"),
        ("prior", "", "'prior'"),
        ("prior", 5, "'prior'"),
        ("borders", ..., "'borders'"),
        ("borders", {"b1": {}}, "'borders'"),
        ("next_id", 0, "'next_id'"),
        ("next_id", "3", "'next_id'"),
        ("borders.0", "b1", r"borders\[0\]"),
        ("borders.0.id", ..., r"borders\[0\].*'id'"),
        ("borders.0.polygon", ..., r"borders\[0\].*'polygon'"),
        ("borders.0.seed", ..., r"borders\[0\].*'seed'"),
        ("borders.0.polygon", [[0, 0], [1, 1]], r"borders\[0\].*3 distinct"),
        ("borders.0.polygon", [[0, 0], [1, 1], [2, 2]], r"borders\[0\].*area"),
        ("borders.0.polygon", [["a", "b"], [1, 0], [0, 1]], r"borders\[0\]"),
        ("borders.0.polygon", [[0, 0], [1], [0, 1]], r"borders\[0\]"),
        ("borders.0.seed", [0.5], r"borders\[0\].*seed"),
        ("borders.0.value", 0, r"borders\[0\].*value"),
        ("borders.0.value", 100.0, r"borders\[0\].*value"),
        ("borders.0.created", "yesterday", r"borders\[0\]'?\.created"),
        ("borders.0.side", "outside", r"borders\[0\]'?\.side"),
        ("borders.0.meta", 5, r"borders\[0\]"),
    ],
)
def test_malformed_keys_name_file_and_key(tmp_path: Path, key: str, value: Any, named: str) -> None:
    path = write(tmp_path, mutate(good_doc(), key, value))
    with pytest.raises(RegistryError) as info:
        load_registry(path)
    message = str(info.value)
    assert str(path) in message
    assert "\n" not in message
    assert re.search(named, message), message


def test_non_finite_numbers_are_refused(tmp_path: Path) -> None:
    # Python's json reads NaN / Infinity literals; the border must still refuse them.
    text = json.dumps(good_doc()).replace("[0.5, 0.5]", "[NaN, 0.5]")
    with pytest.raises(RegistryError, match=r"borders\[0\].*finite"):
        load_registry(write(tmp_path, text))
    text = json.dumps(mutate(good_doc(), "borders.0.created", 0.0)).replace('"created": 0.0', '"created": Infinity')
    with pytest.raises(RegistryError, match=r"borders\[0\]'?\.created"):
        load_registry(write(tmp_path, text))


def test_top_level_must_be_an_object(tmp_path: Path) -> None:
    with pytest.raises(RegistryError, match="JSON object"):
        load_registry(write(tmp_path, [good_doc()]))


def test_duplicate_ids_are_refused(tmp_path: Path) -> None:
    doc = good_doc()
    doc["borders"].append(dict(doc["borders"][0]))
    with pytest.raises(RegistryError, match="unique"):
        load_registry(write(tmp_path, doc))


def test_optional_keys_have_defaults(tmp_path: Path) -> None:
    doc = good_doc()
    for k in ("next_id", "frame_id"):
        del doc[k]
    for k in ("side", "value"):
        del doc["borders"][0][k]
    r = load_registry(write(tmp_path, doc))
    assert r.next_id == 2
    assert r.frame_id == "map"
    assert r.borders[0].value == 100
    assert r.borders[0].created == 0.0


# ---------------------------------------------------------------------------------------------
# Atomic saves.


def test_failed_save_keeps_the_old_registry_and_leaves_no_temp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "lab.borders.json"
    r = Registry(prior=tmp_path / "lab.yaml").add(border())
    save_registry(r, path)
    before = path.read_bytes()

    def failing_replace(src: str, dst: str) -> None:
        raise OSError(5, "I/O error")

    monkeypatch.setattr(atomic.os, "replace", failing_replace)
    with pytest.raises(RegistryError, match="I/O error"):
        save_registry(r.add(border(TRI)), path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lab.borders.json"]
    monkeypatch.undo()
    assert load_registry(path).ids() == ["b1"]


def test_same_file(tmp_path: Path) -> None:
    a = tmp_path / "a.yaml"
    a.write_text("x")
    (tmp_path / "sub").mkdir()
    assert same_file(a, tmp_path / "sub" / ".." / "a.yaml")
    assert not same_file(a, tmp_path / "b.yaml")
    assert same_file(tmp_path / "new.yaml", tmp_path / "sub" / ".." / "new.yaml")  # neither exists
    link = tmp_path / "link.yaml"
    link.symlink_to(a)
    assert same_file(a, link)
    hard = tmp_path / "hard.yaml"
    os.link(a, hard)
    assert same_file(a, hard)
