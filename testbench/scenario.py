"""Scenario files (TOML): parsing, validation and the shipped scenarios.

The schema is documented for users in docs/scenarios.md. Every problem is a
:class:`ScenarioError` whose message names the file, the dotted key (``targets[1].speed_kmh``)
and what was expected.
"""

from __future__ import annotations

import itertools
import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from testbench.controller_config import ControllerConfig
from testbench.monitors import MonitorConfig
from testbench.overrides import OverrideError, apply_overrides
from testbench.road import Road, Segment
from testbench.traffic import LaneChange, SpeedProfile, TargetSpec, Trigger

KMH = 1.0 / 3.6


class ScenarioError(ValueError):
    """A scenario file is invalid: ``file: key: expectation``."""

    def __init__(self, file: str, key: str, expectation: str) -> None:
        super().__init__(f"{file}: {key}: {expectation}")
        self.file = file
        self.key = key
        self.expectation = expectation


@dataclass(frozen=True)
class Rates:
    """Loop rates [Hz]: planner, controller (one vehicle step each), vehicle integration."""

    planner_hz: float = 10.0
    controller_hz: float = 100.0
    vehicle_hz: float = 1000.0


@dataclass(frozen=True)
class EgoSpec:
    """The ego's start lane and station, set speed and start speed [m/s]."""

    lane: int
    s0: float
    set_speed: float
    start_speed: float


@dataclass(frozen=True)
class Scenario:
    """A parsed, validated scenario."""

    name: str
    path: Path
    description: str
    seed: int
    duration: float
    rates: Rates
    segments: tuple[Segment, ...]
    n_lanes: int
    lane_width: float
    ego: EgoSpec
    targets: tuple[TargetSpec, ...]
    controller: ControllerConfig
    monitors: MonitorConfig = field(default_factory=MonitorConfig)
    planner_overrides: Mapping[str, Mapping[str, Any]] = field(
        default_factory=lambda: MappingProxyType({})
    )

    def road(self) -> Road:
        """The scenario's road."""
        return Road(self.segments, self.n_lanes, self.lane_width)

    def planner_config(self, kind: str, default: Any) -> Any:
        """``default`` (a planner config) with this scenario's ``[planner.<kind>]`` applied."""
        try:
            return apply_overrides(default, dict(self.planner_overrides.get(kind, {})))
        except OverrideError as exc:
            raise ScenarioError(str(self.path), f"planner.{kind}.{exc.key}",
                                exc.expectation) from None


# --- shipped scenarios -----------------------------------------------------------------------

def shipped() -> dict[str, Path]:
    """Names and file paths of the scenarios shipped with the package."""
    folder = resources.files("testbench") / "scenarios"
    return {
        Path(str(p)).stem: Path(str(p))
        for p in sorted(folder.iterdir(), key=lambda p: p.name)
        if p.name.endswith(".toml")
    }


def resolve_path(name_or_path: str) -> Path:
    """A shipped scenario's file, or ``name_or_path`` itself if it is a TOML path."""
    ships = shipped()
    if name_or_path in ships:
        return ships[name_or_path]
    path = Path(name_or_path)
    if path.suffix != ".toml" or not path.is_file():
        raise ScenarioError(
            name_or_path, "scenario",
            f"not a file; expected a shipped name ({', '.join(ships)}) or a path to a .toml file",
        )
    return path


def load(name_or_path: str) -> Scenario:
    """Load and validate a scenario by shipped name or path."""
    path = resolve_path(name_or_path)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(str(path), "(file)", f"valid TOML ({exc})") from None
    return parse(data, path)


# --- validation helpers ----------------------------------------------------------------------

class _Table:
    """A TOML table being read: typed access, and a check for unknown keys at the end."""

    def __init__(self, file: str, prefix: str, data: object) -> None:
        if not isinstance(data, dict):
            raise ScenarioError(file, prefix, "expected a table")
        self.file, self.prefix, self.data = file, prefix, data
        self.seen: set[str] = set()

    def key(self, name: str) -> str:
        return f"{self.prefix}.{name}" if self.prefix else name

    def error(self, name: str, expectation: str) -> ScenarioError:
        return ScenarioError(self.file, self.key(name), expectation)

    def raw(self, name: str, required: bool) -> Any:
        self.seen.add(name)
        if name not in self.data:
            if required:
                raise self.error(name, "missing; this key is required")
            return None
        return self.data[name]

    def number(self, name: str, default: float | None = None,
               check: Callable[[float], bool] = math.isfinite, expect: str = "a finite number"
               ) -> float:
        value = self.raw(name, default is None)
        if value is None:
            return float(default)  # type: ignore[arg-type]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(name, f"expected a number ({expect}), got {value!r}")
        if not (math.isfinite(value) and check(float(value))):
            raise self.error(name, f"expected {expect}, got {value!r}")
        return float(value)

    def integer(self, name: str, default: int | None = None,
                check: Callable[[int], bool] = lambda v: True, expect: str = "an integer") -> int:
        value = self.raw(name, default is None)
        if value is None:
            return int(default)  # type: ignore[arg-type]
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, f"expected an integer ({expect}), got {value!r}")
        if not check(value):
            raise self.error(name, f"expected {expect}, got {value!r}")
        return value

    def string(self, name: str, default: str | None = None) -> str:
        value = self.raw(name, default is None)
        if value is None:
            return str(default)
        if not isinstance(value, str):
            raise self.error(name, f"expected a string, got {value!r}")
        return value

    def array(self, name: str, required: bool = True) -> list[Any] | None:
        value = self.raw(name, required)
        if value is not None and not isinstance(value, list):
            raise self.error(name, f"expected an array, got {value!r}")
        return value

    def table(self, name: str) -> _Table:
        self.seen.add(name)
        return _Table(self.file, self.key(name), self.data.get(name, {}))

    def finish(self) -> None:
        unknown = sorted(set(self.data) - self.seen)
        if unknown:
            known = ", ".join(sorted(self.seen))
            raise self.error(unknown[0], f"unknown key; expected one of {known}")


def _positive(v: float) -> bool:
    return v > 0.0


def _non_negative(v: float) -> bool:
    return v >= 0.0


# --- parsing ---------------------------------------------------------------------------------

def parse(data: dict[str, Any], path: Path) -> Scenario:
    """Validate the TOML document ``data`` read from ``path``."""
    file = str(path)
    top = _Table(file, "", data)
    name = top.string("name", path.stem)
    description = top.string("description", "")
    seed = top.integer("seed", 0, lambda v: v >= 0, "an integer >= 0")
    duration = top.number("duration", None, _positive, "a duration > 0 s")
    rates = _rates(top.table("rates"))
    road_table = top.table("road")
    n_lanes = road_table.integer("lanes", None, lambda v: 1 <= v <= 8, "1 <= lanes <= 8")
    lane_width = road_table.number("lane_width", 3.5, lambda v: 2.0 <= v <= 6.0,
                                   "a width in [2, 6] m")
    segments = _segments(road_table)
    road_table.finish()

    def lane(table: _Table, key: str) -> int:
        return table.integer(key, None, lambda v: 0 <= v < n_lanes,
                             f"a lane index 0..{n_lanes - 1} (0 = rightmost)")

    ego_table = top.table("ego")
    set_speed = ego_table.number("speed_kmh", None, lambda v: 0.0 < v <= 250.0,
                                 "a set speed in (0, 250] km/h") * KMH
    ego = EgoSpec(
        lane=lane(ego_table, "lane"),
        s0=ego_table.number("s0", 0.0, _non_negative, "a station >= 0 m"),
        set_speed=set_speed,
        start_speed=ego_table.number("start_speed_kmh", set_speed / KMH,
                                     lambda v: 0.0 <= v <= 250.0,
                                     "a speed in [0, 250] km/h") * KMH,
    )
    ego_table.finish()
    targets_raw = top.array("targets", required=False) or []
    targets = tuple(
        _target(_Table(file, f"targets[{i}]", t), lane) for i, t in enumerate(targets_raw)
    )
    ids = [t.id for t in targets]
    for i, tid in enumerate(ids):
        if tid in ids[:i]:
            raise ScenarioError(file, f"targets[{i}].id", f"a unique id; {tid!r} is used twice")
    controller = _overrides(file, "controller", top.raw("controller", False) or {},
                            ControllerConfig())
    monitors = _overrides(file, "monitors", top.raw("monitors", False) or {}, MonitorConfig())
    planner_raw = top.table("planner")
    planner_overrides = {}
    for kind in ("proposed", "baseline"):
        sub = planner_raw.raw(kind, False)
        if sub is not None:
            if not isinstance(sub, dict):
                raise planner_raw.error(kind, "expected a table of planner config fields")
            planner_overrides[kind] = MappingProxyType(sub)
    planner_raw.finish()
    top.finish()
    scenario = Scenario(
        name=name, path=path, description=description, seed=seed, duration=duration,
        rates=rates, segments=segments, n_lanes=n_lanes, lane_width=lane_width, ego=ego,
        targets=targets, controller=controller, monitors=monitors,
        planner_overrides=MappingProxyType(planner_overrides),
    )
    _check_start_overlap(scenario)
    _check_planner_overrides(scenario)
    return scenario


def _rates(t: _Table) -> Rates:
    planner = t.number("planner_hz", 10.0, _positive, "a rate > 0 Hz")
    controller = t.number("controller_hz", 100.0, _positive, "a rate > 0 Hz")
    vehicle = t.number("vehicle_hz", 1000.0, _positive, "a rate > 0 Hz")
    for key, fast, slow in (("controller_hz", controller, planner),
                            ("vehicle_hz", vehicle, controller)):
        ratio = fast / slow
        if abs(ratio - round(ratio)) > 1e-9 or ratio < 1.0:
            raise t.error(key, f"an integer multiple of {slow:g} Hz, got {fast:g} Hz")
    t.finish()
    return Rates(planner, controller, vehicle)


def _segments(road: _Table) -> tuple[Segment, ...]:
    raw = road.array("segments")
    assert raw is not None
    if not raw:
        raise road.error("segments", "at least one segment")
    out = []
    curvature_check = (lambda v: abs(v) <= 0.2, "a curvature |k| <= 0.2 1/m (negative = right)")
    for i, item in enumerate(raw):
        t = _Table(road.file, f"{road.key('segments')}[{i}]", item)
        kind = t.string("type")
        length = t.number("length", None, _positive, "a length > 0 m")
        if kind == "straight":
            out.append(Segment.straight(length))
        elif kind == "arc":
            out.append(Segment.arc(length, t.number("curvature", None, *curvature_check)))
        elif kind == "clothoid":
            out.append(Segment.clothoid(length,
                                        t.number("curvature_start", None, *curvature_check),
                                        t.number("curvature_end", None, *curvature_check)))
        else:
            raise t.error("type", f"one of straight, arc, clothoid, got {kind!r}")
        t.finish()
    return tuple(out)


def _target(t: _Table, lane: Callable[[_Table, str], int]) -> TargetSpec:
    tid = t.string("id")
    target_lane = lane(t, "lane")
    s0 = t.number("s0", None, _non_negative, "a station >= 0 m")
    speed = t.number("speed_kmh", None, lambda v: 0.0 <= v <= 250.0,
                     "a speed in [0, 250] km/h") * KMH
    length = t.number("length", 4.9, lambda v: 1.0 <= v <= 25.0, "a length in [1, 25] m")
    width = t.number("width", 1.9, lambda v: 0.5 <= v <= 3.5, "a width in [0.5, 3.5] m")
    profile = None
    profile_raw = t.raw("speed_profile", False)
    if profile_raw is not None:
        p = _Table(t.file, t.key("speed_profile"), profile_raw)
        times = _numbers(p, "times")
        speeds = _numbers(p, "speeds_kmh")
        if len(times) != len(speeds) or not times:
            raise p.error("speeds_kmh", f"as many entries as times ({len(times)}), non-empty")
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise p.error("times", "strictly increasing times")
        if any(v < 0.0 for v in speeds):
            raise p.error("speeds_kmh", "speeds >= 0 km/h")
        p.finish()
        profile = SpeedProfile(tuple(times), tuple(v * KMH for v in speeds))
    changes = []
    for j, item in enumerate(t.array("lane_changes", required=False) or []):
        c = _Table(t.file, f"{t.key('lane_changes')}[{j}]", item)
        to_lane = lane(c, "to_lane")
        duration = c.number("duration", 4.0, _positive, "a duration > 0 s")
        at_time = c.raw("at_time", False)
        gap = c.raw("gap_below", False)
        if (at_time is None) == (gap is None):
            raise c.error("at_time", "exactly one trigger: at_time [s] or gap_below [m]")
        trigger = Trigger(
            at_time=c.number("at_time", None, _non_negative, "a time >= 0 s")
            if at_time is not None else None,
            gap_below=c.number("gap_below") if gap is not None else None,
        )
        new_speed = c.raw("speed_kmh", False)
        changes.append(LaneChange(
            to_lane=to_lane, duration=duration, trigger=trigger,
            speed=c.number("speed_kmh", None, lambda v: 0.0 <= v <= 250.0,
                           "a speed in [0, 250] km/h") * KMH if new_speed is not None else None,
            accel=c.number("accel", 2.0, _positive, "an acceleration > 0 m/s²"),
        ))
        c.finish()
    t.finish()
    return TargetSpec(tid, target_lane, s0, speed, length, width, profile, tuple(changes))


def _numbers(t: _Table, name: str) -> list[float]:
    values = t.array(name)
    assert values is not None
    for k, v in enumerate(values):
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ScenarioError(t.file, f"{t.key(name)}[{k}]", f"a finite number, got {v!r}")
    return [float(v) for v in values]


def _overrides(file: str, prefix: str, table: object, default: Any) -> Any:
    if not isinstance(table, dict):
        raise ScenarioError(file, prefix, "expected a table")
    try:
        return apply_overrides(default, table)
    except OverrideError as exc:
        raise ScenarioError(file, f"{prefix}.{exc.key}", exc.expectation) from None


# Ego footprint used for the start-overlap check (BMW 5 G30 size, centred on the station).
_EGO_LENGTH, _EGO_WIDTH = 4.94, 1.87


def _check_start_overlap(sc: Scenario) -> None:
    """No two vehicles (ego included) may overlap at t = 0 (boxes in Frenet coordinates)."""
    boxes = [("ego", sc.ego.lane, sc.ego.s0, _EGO_LENGTH, _EGO_WIDTH)] + [
        (f"targets[{i}]", t.lane, t.s0, t.length, t.width) for i, t in enumerate(sc.targets)
    ]
    centres = np.array([[b[2], b[1] * sc.lane_width] for b in boxes]).reshape(-1, 2)
    for i in range(len(boxes)):
        for j in range(i):
            ds = abs(centres[i, 0] - centres[j, 0])
            dl = abs(centres[i, 1] - centres[j, 1])
            if ds < 0.5 * (boxes[i][3] + boxes[j][3]) and dl < 0.5 * (boxes[i][4] + boxes[j][4]):
                raise ScenarioError(
                    str(sc.path), f"{boxes[i][0]}.s0",
                    f"a start position clear of {boxes[j][0]} (the footprints overlap at t = 0)",
                )


def _check_planner_overrides(sc: Scenario) -> None:
    """Apply the planner overrides to the default configs now, so bad keys fail at load."""
    from testbench.planners import PLANNERS  # the planner registry (lazy: heavy imports)

    for kind in sc.planner_overrides:
        sc.planner_config(kind, PLANNERS[kind].default_config())
