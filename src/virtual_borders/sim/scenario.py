"""Scenario files: one simulated teaching, described in a small YAML file.

Format (every length in metres, every time in seconds, map-frame coordinates)::

    name: carpet                 # optional, for reports (default: the file's stem)
    map: lab                     # "lab" (the built-in lab) or a map_server YAML, relative to this file
    border:                      # the true border the teacher walks, from the first vertex on
      - [2.55, 1.05]
      - [4.45, 1.05]
      - [4.45, 2.35]
      - [2.55, 2.35]
    keep_off: inside             # inside: a keep-off area; outside: a working area
    kind: polygon                # optional: polygon (default), wall or split; for wall and split
                                 # ``border`` is an open line (its end >= 1 m from its start,
                                 # or >= 0.3 m in a nearly straight line: a doorway),
                                 # ``keep_off`` is left or right of it (split; seen walking it
                                 # from its first point) and omitted for a wall
    start_pose: [1.2, 1.0, 0.0]  # the robot's true start pose: x, y, yaw (radians)
    seed: 1                      # everything random derives from it (default 0)
    time_limit_s: 600            # the trial fails when it takes longer (default 600)
    cancel_at_s: 40              # optional: the teacher shows green at this time (cancels)
    interface: markers           # the interface by name: markers (default: rendered frames, ArUco)
                                 # or ideal (ground truth, no rendering; see interfaces.ideal)
    robot:    {radius_m: 0.18, max_v_m_s: 0.7, ...}           # RobotConfig
    camera:   {rate_hz: 15, pitch_deg: 33, pixel_noise_std: 1.5, ...}   # SimCameraConfig
    noise:
      odometry:     {alpha1: 0.01, alpha2: 0.001, alpha3: 0.01, alpha4: 0.001}
      localization: {sigma_xy_m: 0.03, sigma_theta_deg: 1.5, rate_hz: 5, ...,
                     jump: {t_s: 20, dx_m: 2.0, back_after_s: 0.3}}   # optional injected fault
    teacher:  {style: guide, speed_m_s: 0.2, lead_m: 0.8, hide_at_s: 30, ...,  # TeacherConfig
               novice: {speed_min_m_s: 0.1, speed_max_m_s: 0.5, ...}}            # NoviceConfig
    teaching: {keep_off_method: exact, border_source: robot_path, done_after_still_s: 10,
               controller: {stop_distance_m: 0.5, v_max: 0.4, ...}}           # TeachingConfig
    markers:  {dictionary: DICT_4X4_50, marker_length_m: ..., ...}           # MarkerConfig
    trials:                      # optional: further start poses and seeds of the same teaching
      - {start_pose: [1.2, 1.0, 0.0], seed: 1}
      - {start_pose: [0.6, 2.8, -0.5], seed: 2}

``teacher.style``: ``walk`` (the person walks along the border line, the robot chasing the cube
cuts the corners), ``guide`` (the default: the person leads the robot round every corner) or
``novice`` (an unpractised person: uneven pace, pauses, a carried cube, hidden now and then,
corners overshot); see ``sim.teacher``. ``trials`` (the evaluation's dataset files have it): trial K (1-based) is the
scenario with K's ``start_pose`` and ``seed`` instead of the top-level ones (``with_trial``,
``vborders simulate FILE --trial K``); without ``--trial`` the top-level ones are used.

The override sections take the fields of the named configuration classes (their docstrings give
the meaning and the defaults); enums are written by value (``exact``, ``robot_path``). An unknown
key anywhere is an error that names the file and the key and suggests the nearest valid one.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import types
import typing
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..core.border import KeepOffSide
from ..core.geometry import FloatArray, Pose2D, distinct_vertices, perimeter, signed_area
from ..errors import ConfigError
from ..teaching.config import TeachingConfig
from .camera import SimCameraConfig
from .noise import LocalizationNoise, NoiseConfig, OdometryNoise
from .robot import RobotConfig
from .teacher import TeacherConfig

LAB = "lab"


@dataclass(frozen=True)
class ScenarioTrial:
    """One entry of a scenario's ``trials``: the robot's true start pose and the seed."""

    start_pose: Pose2D
    seed: int


@dataclass(frozen=True, eq=False)
class Scenario:
    """One simulated teaching (see the module docstring for the meaning of the fields).

    ``map_path`` None means the built-in lab; ``border`` (N, 2) metres; ``markers`` holds
    overrides of the marker interface's ``MarkerConfig`` fields; ``source`` the YAML it came from.
    """

    border: FloatArray
    keep_off: KeepOffSide
    start_pose: Pose2D
    seed: int = 0
    map_path: Path | None = None
    name: str = "scenario"
    time_limit_s: float = 600.0
    cancel_at_s: float | None = None
    robot: RobotConfig = field(default_factory=RobotConfig)
    camera: SimCameraConfig = field(default_factory=SimCameraConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    teacher: TeacherConfig = field(default_factory=TeacherConfig)
    teaching: TeachingConfig = field(default_factory=TeachingConfig)
    markers: dict[str, Any] = field(default_factory=dict)
    source: Path | None = None
    trials: tuple[ScenarioTrial, ...] = ()
    interface: str = "markers"
    # The border kind (``LINE_KINDS``: an open line) and, for a split, the side of it kept off.
    kind: str = "polygon"
    line_side: str = ""

    def __post_init__(self) -> None:
        where = str(self.source) if self.source else "scenario"
        poly = np.asarray(self.border, dtype=np.float64)
        if self.kind not in ("polygon", *LINE_KINDS):
            raise ConfigError(f"{where}: key 'kind': expected polygon, wall or split, got {self.kind!r}")
        if self.kind in LINE_KINDS:
            object.__setattr__(self, "border", _check_line(poly, where))
            if self.kind == "split" and self.line_side not in ("left", "right"):
                raise ConfigError(
                    f"{where}: key 'keep_off': expected left or right for a split, got {self.line_side!r}"
                )
        else:
            object.__setattr__(self, "border", _check_border(poly, where))
        if not (math.isfinite(self.time_limit_s) and self.time_limit_s > 0):
            raise ConfigError(f"{where}: key 'time_limit_s': expected a number > 0, got {self.time_limit_s!r}")
        from ..interfaces.registry import interface_spec

        interface_spec(self.interface, f"{where}: key 'interface'")

    @property
    def border_length_m(self) -> float:
        return perimeter(self.border, closed=self.kind not in LINE_KINDS)

    def with_trial(self, k: int) -> Scenario:
        """The scenario of trial ``k`` (1-based) of ``trials``: its start pose and seed."""
        if not self.trials:
            raise ConfigError(f"{self.where('trials')}: expected a list of trials for --trial {k}, got none")
        if not 1 <= k <= len(self.trials):
            where = self.source or "scenario"
            raise ConfigError(f"argument --trial: expected 1..{len(self.trials)} ({where}), got {k}")
        t = self.trials[k - 1]
        return dataclasses.replace(self, start_pose=t.start_pose, seed=t.seed)

    def where(self, key: str) -> str:
        """``<file>: key '<key>'`` for error messages."""
        return f"{self.source or 'scenario'}: key '{key}'"

    def summary(self) -> dict[str, Any]:
        """A JSON-able echo of the scenario (for result.json)."""
        return {
            "name": self.name,
            "map": str(self.map_path) if self.map_path else LAB,
            "kind": self.kind,
            "border": [[float(x), float(y)] for x, y in self.border],
            "keep_off": self.keep_off.value,
            "start_pose": list(self.start_pose.as_tuple()),
            "seed": self.seed,
            "time_limit_s": self.time_limit_s,
            "cancel_at_s": self.cancel_at_s,
            "interface": self.interface,
            "source": str(self.source) if self.source else None,
            "robot": _jsonable(self.robot),
            "camera": _jsonable(self.camera),
            "noise": _jsonable(self.noise),
            "teacher": _jsonable(self.teacher),
            "teaching": _jsonable(self.teaching),
            "markers": dict(self.markers),
        }


_TOP_KEYS = (
    "name",
    "description",
    "map",
    "border",
    "keep_off",
    "start_pose",
    "seed",
    "time_limit_s",
    "cancel_at_s",
    "robot",
    "camera",
    "noise",
    "teacher",
    "teaching",
    "markers",
    "trials",
    "interface",
    "kind",
)
_REQUIRED = ("map", "border", "start_pose")
LINE_KINDS = ("wall", "split")


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML; raises ConfigError naming the file and the key."""
    p = Path(path).expanduser()
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such scenario file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{p}: cannot read the scenario ({exc})") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"{p}: not valid YAML{at} ({getattr(exc, 'problem', exc)})") from None
    return scenario_from_dict(doc, source=p)


def scenario_from_dict(doc: Any, source: Path | None = None, base_dir: Path | None = None) -> Scenario:
    """A Scenario from a parsed YAML document. Relative map paths resolve against ``base_dir``
    (default: the source file's folder, else the working directory)."""
    file = str(source) if source else "scenario"
    if not isinstance(doc, dict):
        raise ConfigError(f"{file}: expected a mapping of scenario keys, got {type(doc).__name__}")
    _check_keys(doc, _TOP_KEYS, file, "")
    for key in _REQUIRED:
        if key not in doc:
            raise ConfigError(f"{file}: key '{key}': expected a value, got no such key")
    base = base_dir or (source.parent if source else Path.cwd())

    map_value = doc["map"]
    if not isinstance(map_value, str) or not map_value.strip():
        raise ConfigError(f"{file}: key 'map': expected 'lab' or a map YAML path, got {map_value!r}")
    map_path = None if map_value.strip().lower() == LAB else (base / map_value).expanduser()

    border = _points(doc["border"], file, "border")
    kind = doc.get("kind", "polygon")
    if kind not in ("polygon", *LINE_KINDS):
        raise ConfigError(f"{file}: key 'kind': expected polygon, wall or split, got {kind!r}")
    line_side = ""
    if kind == "polygon":
        if "keep_off" not in doc:
            raise ConfigError(f"{file}: key 'keep_off': expected a value, got no such key")
        keep_off = _enum(KeepOffSide, doc["keep_off"], file, "keep_off")
    else:
        # A line keeps off its own cells (wall) or one side's region (split): scored as kept-off cells.
        keep_off = KeepOffSide.INSIDE
        side = doc.get("keep_off")
        if kind == "split":
            if side not in ("left", "right"):
                raise ConfigError(f"{file}: key 'keep_off': expected left or right for a split, got {side!r}")
            line_side = side
        elif side not in (None, "line"):
            raise ConfigError(f"{file}: key 'keep_off': a wall keeps off its line (omit the key), got {side!r}")
    start = _pose(doc["start_pose"], file, "start_pose")
    seed = _seed(doc.get("seed", 0), file, "seed")
    trials = _trials(doc.get("trials"), file)
    time_limit = _number(doc.get("time_limit_s", 600.0), file, "time_limit_s", positive=True)
    cancel = doc.get("cancel_at_s")
    cancel_at = None if cancel is None else _number(cancel, file, "cancel_at_s", positive=True)
    interface = doc.get("interface", "markers")
    if not isinstance(interface, str):
        raise ConfigError(f"{file}: key 'interface': expected an interface name such as markers, got {interface!r}")
    name = doc.get("name", source.stem if source else "scenario")
    if not isinstance(name, str):
        raise ConfigError(f"{file}: key 'name': expected a string, got {name!r}")

    noise_doc = doc.get("noise") or {}
    if not isinstance(noise_doc, dict):
        raise ConfigError(f"{file}: key 'noise': expected a mapping, got {type(noise_doc).__name__}")
    _check_keys(noise_doc, ("odometry", "localization"), file, "noise.")
    noise = NoiseConfig(
        odometry=build_dataclass(OdometryNoise, noise_doc.get("odometry"), file, "noise.odometry"),
        localization=build_dataclass(LocalizationNoise, noise_doc.get("localization"), file, "noise.localization"),
    )
    markers = doc.get("markers") or {}
    if not isinstance(markers, dict):
        raise ConfigError(f"{file}: key 'markers': expected a mapping, got {type(markers).__name__}")
    _check_marker_keys(markers, file)
    try:
        return Scenario(
            border=border,
            keep_off=keep_off,
            start_pose=start,
            seed=seed,
            map_path=map_path,
            name=name,
            time_limit_s=time_limit,
            cancel_at_s=cancel_at,
            robot=build_dataclass(RobotConfig, doc.get("robot"), file, "robot"),
            camera=build_dataclass(SimCameraConfig, doc.get("camera"), file, "camera"),
            noise=noise,
            teacher=build_dataclass(TeacherConfig, doc.get("teacher"), file, "teacher"),
            teaching=_with_lines(build_dataclass(TeachingConfig, doc.get("teaching"), file, "teaching"), kind),
            markers=dict(markers),
            source=source,
            trials=trials,
            interface=interface.strip(),
            kind=kind,
            line_side=line_side,
        )
    except ConfigError as exc:
        msg = str(exc)
        raise ConfigError(msg if msg.startswith(file) else f"{file}: {msg}") from None


def _pose(pose: Any, file: str, key: str) -> Pose2D:
    if not (isinstance(pose, list) and len(pose) == 3 and all(_is_number(v) for v in pose)):
        raise ConfigError(f"{file}: key '{key}': expected [x, y, yaw] (m, m, rad), got {pose!r}")
    return Pose2D(float(pose[0]), float(pose[1]), float(pose[2]))


def _seed(seed: Any, file: str, key: str) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"{file}: key '{key}': expected an integer >= 0, got {seed!r}")
    return seed


def _trials(value: Any, file: str) -> tuple[ScenarioTrial, ...]:
    if value is None:
        return ()
    if not isinstance(value, list):
        raise ConfigError(f"{file}: key 'trials': expected a list of {{start_pose, seed}}, got {value!r}")
    out = []
    for i, item in enumerate(value):
        key = f"trials[{i}]"
        if not isinstance(item, dict):
            raise ConfigError(f"{file}: key '{key}': expected a mapping {{start_pose, seed}}, got {item!r}")
        _check_keys(item, ("start_pose", "seed"), file, f"{key}.")
        if "start_pose" not in item:
            raise ConfigError(f"{file}: key '{key}.start_pose': expected a value, got no such key")
        out.append(ScenarioTrial(_pose(item["start_pose"], file, f"{key}.start_pose"),
                                 _seed(item.get("seed", 0), file, f"{key}.seed")))
    return tuple(out)


def _check_marker_keys(markers: dict[str, Any], file: str) -> None:
    from ..interfaces.markers import MarkerConfig

    build_dataclass(MarkerConfig, markers, file, "markers")


def marker_config(scenario: Scenario) -> Any:
    """The scenario's ``MarkerConfig`` (defaults with its ``markers`` overrides)."""
    from ..interfaces.markers import MarkerConfig

    return build_dataclass(MarkerConfig, scenario.markers, str(scenario.source or "scenario"), "markers")


def _with_lines(teaching: TeachingConfig, kind: str) -> TeachingConfig:
    """A line scenario's person is taught to show lines: open recordings become walls/splits."""
    if kind in LINE_KINDS and not teaching.lines.enabled:
        return dataclasses.replace(teaching, lines=dataclasses.replace(teaching.lines, enabled=True))
    return teaching


def demo_scenario_path() -> Path:
    """The demo's scenario file (package data): the carpet in the built-in lab."""
    from importlib import resources

    return Path(str(resources.files("virtual_borders") / "data" / "scenarios" / "carpet.yaml"))


def demo_scenario() -> Scenario:
    return load_scenario(demo_scenario_path())


# ----------------------------------------------------------------------------- conversion


T = typing.TypeVar("T")


def build_dataclass(cls: type[T], data: Any, file: str, key: str) -> T:
    """``cls(**data)`` with every value checked against the field's type; unknown keys are
    errors with a did-you-mean hint. Nested dataclasses and enums (by value or name) are handled."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{file}: key '{key}': expected a mapping, got {type(data).__name__}")
    assert dataclasses.is_dataclass(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    _check_keys(data, tuple(fields), file, f"{key}.")
    hints = typing.get_type_hints(cls)
    kwargs = {name: _convert(hints[name], value, file, f"{key}.{name}") for name, value in data.items()}
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        raise ConfigError(f"{file}: key '{key}': {exc}") from None
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{file}: key '{key}': {exc}") from None


def _convert(hint: Any, value: Any, file: str, key: str) -> Any:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        options = [a for a in args if a is not type(None)]
        errors = []
        for a in options:
            try:
                return _convert(a, value, file, key)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(errors[0] if errors else f"{file}: key '{key}': unexpected {value!r}")
    if hint is Any:
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{file}: key '{key}': expected true or false, got {value!r}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{file}: key '{key}': expected an integer, got {value!r}")
        return value
    if hint is float:
        if not _is_number(value):
            raise ConfigError(f"{file}: key '{key}': expected a number, got {value!r}")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{file}: key '{key}': expected a string, got {value!r}")
        return value
    if isinstance(hint, type) and issubclass(hint, Enum):
        return _enum(hint, value, file, key)
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return build_dataclass(hint, value, file, key)
    if origin is tuple:
        if not isinstance(value, list):
            raise ConfigError(f"{file}: key '{key}': expected a list, got {value!r}")
        item = args[0] if args else Any
        return tuple(_convert(item, v, file, f"{key}[{i}]") for i, v in enumerate(value))
    return value


def _enum(cls: type[Any], value: Any, file: str, key: str) -> Any:
    if isinstance(value, cls):
        return value
    if isinstance(value, str):
        v = value.strip().lower()
        for member in cls:
            if v in (str(member.value).lower(), member.name.lower()):
                return member
    allowed = ", ".join(str(m.value) for m in cls)
    raise ConfigError(f"{file}: key '{key}': expected one of {allowed}, got {value!r}")


def _check_keys(doc: dict[Any, Any], allowed: tuple[str, ...], file: str, prefix: str) -> None:
    for k in doc:
        if k not in allowed:
            close = difflib.get_close_matches(str(k), allowed, n=1, cutoff=0.6)
            hint = f" (did you mean '{prefix}{close[0]}'?)" if close else ""
            valid = ", ".join(allowed)
            raise ConfigError(f"{file}: unknown key '{prefix}{k}'{hint}; expected one of: {valid}")


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _number(v: Any, file: str, key: str, positive: bool = False) -> float:
    if not _is_number(v) or (positive and v <= 0):
        bound = " > 0" if positive else ""
        raise ConfigError(f"{file}: key '{key}': expected a number{bound}, got {v!r}")
    return float(v)


def _points(v: Any, file: str, key: str) -> FloatArray:
    ok = isinstance(v, list) and all(isinstance(p, list) and len(p) == 2 and all(_is_number(c) for c in p) for p in v)
    if not ok:
        raise ConfigError(f"{file}: key '{key}': expected a list of [x, y] points (m), got {v!r}")
    return np.asarray(v, dtype=np.float64)


def _check_line(line: FloatArray, where: str) -> FloatArray:
    """An open line of at least 2 distinct points that the teaching takes for an open curve: its
    end at least 1 m from its start, or a shorter, nearly straight one (``LineRules``)."""
    from ..teaching.curves import LineRules, is_open_curve

    p = distinct_vertices(line) if line.ndim == 2 and line.shape[1:] == (2,) else line
    if p.ndim != 2 or p.shape[1:] != (2,) or len(p) < 2 or not np.all(np.isfinite(p)):
        raise ConfigError(f"{where}: key 'border': expected an open line of at least 2 points [x, y]")
    rules = LineRules()
    if not is_open_curve(p, rules):
        gap = float(np.hypot(*(p[-1] - p[0])))
        raise ConfigError(
            f"{where}: key 'border': a line's end must be at least {rules.open_distance_m:g} m from its start, "
            f"or {rules.short_open_m:g} m in a nearly straight line (else it is taught as a closed border), "
            f"got {gap:.2f} m"
        )
    return np.asarray(p, dtype=np.float64)


def _check_border(poly: FloatArray, where: str) -> FloatArray:
    if poly.ndim != 2 or poly.shape[1] != 2 or not np.all(np.isfinite(poly)):
        raise ConfigError(f"{where}: key 'border': expected finite [x, y] points, got shape {poly.shape}")
    p = distinct_vertices(poly)
    if len(np.unique(p, axis=0)) < 3:
        raise ConfigError(f"{where}: key 'border': expected at least 3 distinct points, got {len(p)}")
    if abs(signed_area(p)) < 1e-3:
        raise ConfigError(f"{where}: key 'border': expected a polygon enclosing an area, got {signed_area(p):.3g} m²")
    return p


def _jsonable(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, Enum):
        return obj.value
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj
