"""Reliability of ``vborders`` under bad input, concurrent writers, kills and Ctrl-C.

Every case runs the real command as a subprocess in a fresh folder and is judged from outside:

* bad input: exactly one stderr line starting with ``error:``, exit code 2, and the folder byte
  for byte as before (names, contents, sub-folders: hashed before and after);
* concurrency: pairs of ``apply`` on one output started back to back; a border is lost when the
  registry afterwards holds fewer than both;
* kill: SIGKILL at a random moment of an ``apply --nav2-mask`` onto a taught map; the bundle is
  mixed when the posterior or the mask on disk is not what prior + registry give (the registry
  is the record), or the registry cannot be read; leftover ``.tmp`` files are counted too;
* SIGINT: Ctrl-C at a random moment of start-up and work; a run fails when it prints a
  traceback from our code, or exits 130 without ending in ``error: interrupted``. Signals that
  land before the first line of the package runs (CPython's "Fatal Python error: init_…", or the
  console script's import statement with no frame of ours) are counted in their own column.

Prints a markdown table. Run: ``.venv/bin/python benchmarks/reliability.py`` (about 3 minutes;
``--runs 5`` for a quick look). Exit code 0 whatever the results: this measures, it does not gate.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import random
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MAPS = ROOT / "tests" / "data" / "maps"
SMALL = MAPS / "nav2_bringup" / "tb3_sandbox.yaml"  # 384 x 384
LARGE = MAPS / "willow_garage" / "willow-2010-02-18-0.10.yaml"  # the kill test wants long writes
SQUARE = "0,0 1,0 1,1 0,1"
OTHER = "2,2 3,2 3,3 2,3"
TIMEOUT_S = 60.0


def vborders() -> list[str]:
    script = Path(sys.executable).with_name("vborders")
    return [str(script)] if script.exists() else [sys.executable, "-m", "virtual_borders.cli"]


def run(argv: list[str], cwd: Path, timeout: float = TIMEOUT_S) -> tuple[int | None, str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("OPENCV_LOG_LEVEL", "VBORDERS_MAX_PIXELS")}
    try:
        r = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired as exc:
        err = exc.stderr.decode(errors="replace") if isinstance(exc.stderr, bytes) else (exc.stderr or "")
        return None, "", err
    return r.returncode, r.stdout, r.stderr


def folder_hash(root: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(root.rglob("*")):
        rel = str(p.relative_to(root)).encode()
        if p.is_symlink():
            h.update(b"L" + rel + os.readlink(p).encode())
        elif p.is_dir():
            h.update(b"D" + rel)
        elif p.is_file():
            h.update(b"F" + rel + hashlib.sha256(p.read_bytes()).digest())
    return h.hexdigest()


def copy_map(yaml_path: Path, folder: Path, name: str = "prior") -> Path:
    from virtual_borders.io.mapfile import read_map_yaml

    meta = read_map_yaml(yaml_path)
    folder.mkdir(parents=True, exist_ok=True)
    image = folder / f"{name}{meta.image.suffix}"
    shutil.copyfile(meta.image, image)
    text = yaml_path.read_text()
    out = folder / f"{name}.yaml"
    lines = [f"image: {image.name}" if ln.startswith("image:") else ln for ln in text.splitlines()]
    out.write_text("\n".join(lines) + "\n")
    return out


def taught(folder: Path, prior: Path, polygon: str = SQUARE, *extra: str) -> Path:
    out = folder / "post.yaml"
    rc, _, err = run(
        [*vborders(), "apply", str(prior), "--polygon", polygon, "--keep-off", "inside", "-o", str(out), *extra], folder
    )
    if rc != 0:
        raise SystemExit(f"setup failed: {err.strip()}")
    return out


def alias_bomb(levels: int) -> str:
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------- bad input


@dataclass
class Case:
    name: str
    setup: Callable[[Path, Path], list[str]]  # (folder, prior) -> argv after `vborders`
    note: str = ""
    expect: str = ""  # the error line must say this (the cause, not a symptom)


def _apply(prior: Path, out: Path, polygon: str, *side: str) -> list[str]:
    return ["apply", str(prior), "--polygon", polygon, "-o", str(out), *(side or ("--keep-off", "inside"))]


def _map_with(folder: Path, image_name: str, data: bytes, extra: str = "") -> Path:
    (folder / image_name).write_bytes(data)
    y = folder / "bad.yaml"
    y.write_text(
        f"image: {image_name}\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        f"occupied_thresh: 0.65\nfree_thresh: 0.196\n{extra}"
    )
    return y


def _registry_edit(folder: Path, prior: Path, **edit: object) -> list[str]:
    out = taught(folder, prior)
    reg = folder / "post.borders.json"
    doc = json.loads(reg.read_text())
    doc["borders"][0].update(edit)
    reg.write_text(json.dumps(doc, indent=1))
    return ["borders", "rebuild", "--map", str(out)]


def _prior_edited(folder: Path, prior: Path) -> list[str]:
    out = taught(folder, prior)
    other = copy_map(LARGE, folder, "other")
    reg = folder / "post.borders.json"
    doc = json.loads(reg.read_text())
    doc["prior"] = other.name
    reg.write_text(json.dumps(doc, indent=1))
    return ["borders", "rebuild", "--map", str(out)]


def _symlink_loop(folder: Path, name: str) -> Path:
    a, b = folder / name, folder / f"{name}.other"
    a.symlink_to(b.name)
    b.symlink_to(a.name)
    return a


def _corrupt_image(folder: Path, prior: Path) -> list[str]:
    data = (folder / "prior.pgm").read_bytes()
    return ["info", str(_map_with(folder, "cut.pgm", data[: len(data) // 3]))]


def _readonly_out(folder: Path, prior: Path) -> list[str]:
    if os.geteuid() == 0:
        raise NotImplementedError("running as root, which ignores folder permissions")
    ro = folder / "ro"
    ro.mkdir()
    os.chmod(ro, 0o555)
    return [*_apply(prior, ro / "post.yaml", SQUARE), "--nav2-mask", str(folder / "mask.yaml")]


def _posterior_image_is_a_dir(folder: Path, prior: Path) -> list[str]:
    out = taught(folder, prior)
    (folder / "post.pgm").unlink()
    (folder / "post.pgm").mkdir()
    return [*_apply(prior, out, OTHER), "--nav2-mask", str(folder / "mask.yaml")]


def _immutable(folder: Path, prior: Path, which: str) -> list[str]:
    out = taught(folder, prior)
    target = folder / ("post.borders.json" if which == "registry" else "post.yaml")
    if subprocess.run(["chattr", "+i", str(target)], capture_output=True).returncode != 0:
        raise NotImplementedError("chattr +i not available here")
    return [*_apply(prior, out, OTHER), "--nav2-mask", str(folder / "mask.yaml")]


def _camera_info_without_k(folder: Path, prior: Path) -> list[str]:
    p = folder / "camera_info.yaml"
    p.write_text("width: 640\nheight: 480\ndistortion_model: plumb_bob\nD: [0, 0, 0, 0, 0]\n")
    code = (
        "import sys\nfrom virtual_borders.errors import VirtualBordersError\n"
        "from virtual_borders.io.calibration import load_camera_info\n"
        "try:\n    load_camera_info(sys.argv[1])\n"
        "except VirtualBordersError as e:\n    print(f'error: {e}', file=sys.stderr); sys.exit(2)\n"
    )
    return ["__python__", "-c", code, str(p)]


def _bad_scenario(folder: Path, prior: Path) -> list[str]:
    s = folder / "bad_scenario.yaml"
    s.write_text("map: missing.yaml\nborder: [[0, 0], [1, 0], [1, 1]]\nkeep_off: inside\nstart_pose: [0, 0, 0]\n")
    return ["simulate", str(s), "--out", str(folder / "sim_out")]


CASES = [
    Case(
        "asymmetric bow-tie polygon",
        lambda f, p: _apply(p, f / "post.yaml", "0,0 2,2 2,0 0,3"),
        expect="self-intersecting",
    ),
    Case(
        "seed exactly on the border line",
        lambda f, p: _apply(p, f / "post.yaml", SQUARE, "--seed", "0.5,0"),
        expect="--seed",
    ),
    Case("registry's prior edited to another map", _prior_edited, "prior identity: integrator's workspace"),
    Case('registry "value": true', lambda f, p: _registry_edit(f, p, value=True)),
    Case("registry meta: 5", lambda f, p: _registry_edit(f, p, meta=5), expect="expected an object"),
    Case("±1e300 coordinates", lambda f, p: _apply(p, f / "post.yaml", "1e300,0 1,1 -1e300,0")),
    Case(
        "±1e308 coordinates", lambda f, p: _apply(p, f / "post.yaml", "1e308,0 1,1 -1e308,0", "--keep-off", "outside")
    ),
    Case(
        "PGM header claiming 100000 x 100000",
        lambda f, p: ["info", str(_map_with(f, "huge.pgm", b"P5\n100000 100000\n255\n"))],
    ),
    Case(
        "symlink loop (prior)",
        lambda f, p: _apply(_symlink_loop(f, "loop.yaml"), f / "post.yaml", SQUARE),
        expect="symlink loop",
    ),
    Case("symlink loop (map image)", lambda f, p: ["info", str(_loop_image(f))], expect="symlink loop"),
    Case(
        "YAML alias bomb (9 levels)",
        lambda f, p: ["info", str(_write(f / "bomb.yaml", alias_bomb(9) + "image: [*a8]\n"))],
        expect="alias",
    ),
    Case("YAML alias bomb (6 levels, in origin)", lambda f, p: ["info", str(_small_bomb(f))], expect="alias"),
    Case(
        "polygon wholly outside the map",
        lambda f, p: _apply(p, f / "post.yaml", "500,500 501,500 501,501"),
        expect="wholly outside",
    ),
    Case(
        "polygon smaller than a cell",
        lambda f, p: _apply(p, f / "post.yaml", "0.01,0.01 0.02,0.01 0.02,0.02"),
        expect="smaller than a cell",
    ),
    Case("corrupt image (OpenCV log lines)", _corrupt_image),
    Case("CameraInfo file without K", _camera_info_without_k, "library call: no vborders command reads it", "'K'"),
    Case("-o in a read-only folder, mask elsewhere", _readonly_out),
    Case("post.pgm replaced by a directory", _posterior_image_is_a_dir),
    Case("immutable registry (chattr +i)", lambda f, p: _immutable(f, p, "registry")),
    Case("immutable posterior YAML (chattr +i)", lambda f, p: _immutable(f, p, "yaml")),
    Case("simulate --out on a scenario whose map is missing", _bad_scenario, "cli/sim.py: another helper's"),
]


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _loop_image(folder: Path) -> Path:
    loop = _symlink_loop(folder, "loop.pgm")
    y = folder / "bad.yaml"
    y.write_text(
        f"image: {loop.name}\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    return y


def _small_bomb(folder: Path) -> Path:
    return _write(
        folder / "bomb.yaml",
        alias_bomb(6)
        + "image: m.pgm\nresolution: 0.05\norigin: *a5\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )


def _unfreeze(folder: Path) -> None:
    for p in folder.rglob("*"):
        if not p.is_symlink():
            subprocess.run(["chattr", "-i", str(p)], capture_output=True)
            if p.is_dir():
                os.chmod(p, 0o755)


def bad_input(work: Path) -> list[tuple[str, str, str]]:
    rows = []
    for i, case in enumerate(CASES):
        folder = work / f"case{i:02d}"
        prior = copy_map(SMALL, folder)
        try:
            argv = case.setup(folder, prior)
        except NotImplementedError as exc:
            rows.append((case.name, "n/a", str(exc)))
            continue
        cmd = [sys.executable, *argv[1:]] if argv[0] == "__python__" else [*vborders(), *argv]
        before = folder_hash(folder)
        t0 = time.perf_counter()
        rc, _, err = run(cmd, folder, timeout=30.0)
        dt = time.perf_counter() - t0
        after = folder_hash(folder)
        lines = err.strip().splitlines()
        problems = []
        if rc is None:
            problems.append("hung > 30 s")
        elif rc != 2:
            problems.append(f"exit {rc}")
        if not (len(lines) == 1 and lines[0].startswith("error: ")):
            problems.append(f"{len(lines)} stderr lines" if lines else "no error line")
        if len(err) > 1000:
            problems.append(f"{len(err)} bytes of stderr")
        if before != after:
            problems.append("folder changed")
        if case.expect and rc is not None and not (lines and case.expect in lines[-1]):
            problems.append(f"does not say {case.expect!r}")
        verdict = "ok" if not problems else "FAIL: " + ", ".join(problems)
        shown = (lines[-1] if lines else "").replace(str(folder), "…")
        shown = shown if len(shown) <= 150 else shown[:147] + "..."
        rows.append((case.name, verdict, f"{dt:.1f} s; {case.note + '; ' if case.note else ''}`{shown}`"))
        _unfreeze(folder)
    return rows


# ----------------------------------------------------------------------------- experiments


def concurrency(work: Path, runs: int) -> tuple[int, int, int]:
    """(runs, runs that lost a border, runs where both commands said they succeeded)."""
    lost = both_ok = 0
    for k in range(runs):
        folder = work / f"pair{k:02d}"
        prior = copy_map(SMALL, folder)
        out = folder / "post.yaml"
        procs = [
            subprocess.Popen(
                [*vborders(), *_apply(prior, out, poly)], cwd=folder, stdout=subprocess.PIPE, stderr=subprocess.PIPE
            )
            for poly in (SQUARE, OTHER)
        ]
        codes = [p.wait(timeout=TIMEOUT_S) for p in procs]
        for p in procs:
            assert p.stdout is not None and p.stderr is not None
            p.stdout.close()
            p.stderr.close()
        both_ok += all(c == 0 for c in codes)
        try:
            n = len(json.loads((folder / "post.borders.json").read_text())["borders"])
        except (OSError, ValueError, KeyError):
            n = 0
        lost += n < sum(c == 0 for c in codes)
    return runs, lost, both_ok


def _bundle_state(folder: Path, prior_yaml: Path, out: Path, mask: Path) -> str:
    """'consistent', 'mixed' or 'unreadable registry' for the bundle left on disk."""
    from virtual_borders.errors import VirtualBordersError
    from virtual_borders.io.mapfile import load_map
    from virtual_borders.io.nav2 import export_keepout_mask
    from virtual_borders.io.registry import load_registry

    prior = load_map(prior_yaml)
    try:
        reg = load_registry(folder / "post.borders.json")
    except VirtualBordersError:
        return "unreadable registry"
    try:
        if load_map(out) != reg.posterior(prior):
            return "mixed"
        with tempfile.TemporaryDirectory() as tmp:
            expected = export_keepout_mask(prior, reg.borders, Path(tmp) / "m.yaml")
            if mask.exists() and load_map(mask) != load_map(expected):
                return "mixed"
    except VirtualBordersError:
        return "mixed"
    return "consistent"


def kills(work: Path, runs: int, rng: random.Random) -> tuple[int, int, int, int]:
    """(runs, killed before exit, mixed bundles, runs leaving .tmp files)."""
    base = work / "kill_base"
    prior = copy_map(LARGE, base)
    out = taught(base, prior, SQUARE, "--nav2-mask", str(base / "mask.yaml"))
    durations = []
    for _ in range(3):
        probe = work / "kill_probe"
        shutil.copytree(base, probe)
        t0 = time.perf_counter()
        run(
            [
                *vborders(),
                *_apply(probe / prior.name, probe / out.name, OTHER),
                "--nav2-mask",
                str(probe / "mask.yaml"),
            ],
            probe,
        )
        durations.append(time.perf_counter() - t0)
        shutil.rmtree(probe)
    t = statistics.median(durations)
    killed = mixed = leftovers = 0
    for k in range(runs):
        folder = work / f"kill{k:02d}"
        shutil.copytree(base, folder)
        p = subprocess.Popen(
            [
                *vborders(),
                *_apply(folder / prior.name, folder / out.name, OTHER),
                "--nav2-mask",
                str(folder / "mask.yaml"),
            ],
            cwd=folder,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        # The writes come last: aim at the second half of the run.
        time.sleep(rng.uniform(0.5 * t, 1.05 * t))
        if p.poll() is None:
            p.send_signal(signal.SIGKILL)
            killed += 1
        p.wait()
        if _bundle_state(folder, folder / prior.name, folder / out.name, folder / "mask.yaml") != "consistent":
            mixed += 1
        leftovers += any(q.name.endswith(".tmp") for q in folder.iterdir())
    return runs, killed, mixed, leftovers


def _default_sigint() -> None:
    # A background job of a non-interactive shell starts with SIGINT ignored, and Python then
    # keeps it ignored: give the child the disposition a terminal user's command has.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def sigints(work: Path, runs: int, rng: random.Random) -> tuple[int, int, int, int, int]:
    """(runs, interrupted, tracebacks from our code, bad endings, CPython start-up reports)."""
    folder = work / "sigint"
    prior = copy_map(SMALL, folder)
    t0 = time.perf_counter()
    run([*vborders(), *_apply(prior, folder / "probe.yaml", SQUARE)], folder)
    t = time.perf_counter() - t0
    interrupted = tracebacks = bad = startup = 0
    for k in range(runs):
        p = subprocess.Popen(
            [*vborders(), *_apply(prior, folder / f"o{k}.yaml", SQUARE)],
            cwd=folder,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            preexec_fn=_default_sigint,
        )
        time.sleep(rng.uniform(0.0, t))
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=TIMEOUT_S)
        if p.returncode == 0:
            continue
        interrupted += 1
        frames = [ln for ln in err.splitlines() if ln.strip().startswith('File "')]
        if err.startswith("Fatal Python error: init_") or (
            "Traceback" in err and not any("/virtual_borders/" in ln for ln in frames)
        ):
            startup += 1  # before the first line of the package ran
        elif "Traceback" in err:
            tracebacks += 1
        elif not (
            p.returncode in (130, -signal.SIGINT) and err.strip().splitlines()[-1:] in ([], ["error: interrupted"])
        ):
            bad += 1
    return runs, interrupted, tracebacks, bad, startup


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=0, help="runs per experiment (default 20 pairs, 30 kills, 20 SIGINTs)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--skip-experiments", action="store_true", help="bad input only")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    np.random.seed(args.seed)
    with tempfile.TemporaryDirectory(prefix="vb-reliability-") as tmp:
        work = Path(tmp)
        rows = bad_input(work)
        ok = sum(r[1] == "ok" for r in rows)
        tried = sum(r[1] != "n/a" for r in rows)
        print(f"## Bad input: {ok} of {tried} kinds give one `error:` line, exit 2, folder unchanged\n")
        print("| input | result | time; last stderr line |")
        print("|---|---|---|")
        for name, verdict, detail in rows:
            cell = detail.replace("|", "\\|")
            print(f"| {name} | {verdict} | {cell} |")
        if args.skip_experiments:
            return 0
        n_pairs = args.runs or 20
        n_kills = args.runs or 30
        n_int = args.runs or 20
        runs, lost, both = concurrency(work, n_pairs)
        k_runs, killed, mixed, left = kills(work, n_kills, rng)
        s_runs, interrupted, tbs, bad, startup = sigints(work, n_int, rng)
        print("\n## Experiments\n")
        print("| experiment | runs | result |")
        print("|---|---|---|")
        print(
            f"| back-to-back `apply` pairs on one output | {runs} | {lost} lost a border "
            f"({both} pairs both reported success) |"
        )
        print(
            f"| SIGKILL during `apply --nav2-mask` | {k_runs} | {killed} killed before exit; {mixed} mixed bundles; "
            f"{left} left `.tmp` files |"
        )
        print(
            f"| SIGINT during start-up and work | {s_runs} | {interrupted} interrupted; {tbs} tracebacks; "
            f"{bad} other endings; {startup} before our first line ran |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
