"""The scenario record: what one closed-loop run is made of, whatever file it came from.

A TOML file (:mod:`testbench.scenario.toml_file`) and a CommonRoad file
(:mod:`testbench.commonroad.reader`) both become a :class:`Scenario`; nothing downstream knows
which. Every problem found in a scenario is a :class:`ScenarioError` whose message names the
file, the dotted key (``targets[1].speed_kmh``) and what was expected.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from testbench.config.controller import ControllerConfig
from testbench.config.monitor import MonitorConfig
from testbench.config.overrides import OverrideError, apply_overrides
from testbench.scenario.goal import Goal
from testbench.scenario.road import Lane, Road, Segment
from testbench.scenario.traffic import ReplaySpec, TargetSpec
from vehicle.interface import InitialState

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
    """The ego's start lane and station, set speed and start speed [m/s]; it starts
    ``l_offset`` [m] left of the lane centre, heading ``heading`` [rad] left of the road."""

    lane: int
    s0: float
    set_speed: float
    start_speed: float
    l_offset: float = 0.0
    heading: float = 0.0


VEHICLE_KINDS = ("twotrack", "twotrack-fmu")
DEFAULT_VEHICLE = "twotrack-fmu"


@dataclass(frozen=True)
class VehicleSpec:
    """The scenario's ``[vehicle]`` table: which vehicle to drive and its parameters.

    ``kind`` is ``twotrack``, ``twotrack-fmu`` or the path of a user FMU (resolved against the
    scenario file's folder); ``fmu_map`` is that FMU's mapping file. ``parameters`` are the
    shipped models' tunables (``mass``, ``steering_ratio``, ``mu``) or a user FMU's variables,
    passed to :func:`vehicle.factory.make_vehicle`.
    """

    kind: str = DEFAULT_VEHICLE
    fmu_map: Path | None = None
    parameters: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))

    def overridden(self, kind: str | None, fmu_map: Path | None) -> VehicleSpec:
        """This spec with the command line's ``--vehicle`` / ``--fmu-map`` applied (None keeps
        the scenario's); the parameters are kept."""
        if kind is None:
            return self if fmu_map is None else VehicleSpec(self.kind, fmu_map, self.parameters)
        return VehicleSpec(kind, fmu_map, self.parameters)


@dataclass(frozen=True)
class Scenario:
    """A parsed, validated scenario (from a TOML file or a CommonRoad file alike).

    ``origin`` is the reference line's start pose (x, y, heading), ``lane_list`` the lanes when
    they are not ``n_lanes`` lanes of ``lane_width`` all along (a recorded road), ``goal`` the
    region whose reaching ends the run early, ``traffic`` the replayed targets' mode
    (:data:`testbench.scenario.traffic.TRAFFIC_MODES`), ``oncoming_lanes`` whether the lanes
    beside a recorded route that run the other way are lanes of ``lane_list`` (a CommonRoad
    file read with ``--oncoming-lanes``: the planners may pass through them).
    """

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
    targets: tuple[TargetSpec | ReplaySpec, ...]
    controller: ControllerConfig
    monitors: MonitorConfig = field(default_factory=MonitorConfig)
    planner_overrides: Mapping[str, Mapping[str, Any]] = field(
        default_factory=lambda: MappingProxyType({})
    )
    vehicle: VehicleSpec = field(default_factory=VehicleSpec)
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    lane_list: tuple[Lane, ...] | None = None
    goal: Goal | None = None
    traffic: str = "replay"  # how replayed targets move: TRAFFIC_MODES (replay, reactive)
    oncoming_lanes: bool = False  # the lane layout holds the adjacent oncoming lanes

    def road(self) -> Road:
        """The scenario's road."""
        return Road(self.segments, self.n_lanes, self.lane_width, self.origin, self.lane_list)

    def initial_state(self, road: Road) -> InitialState:
        """The ego's start on ``road`` (this scenario's :meth:`road`): on its lane at ``s0``,
        ``l_offset`` beside the lane's centre, turned ``heading`` from the road, rolling at
        ``start_speed``."""
        ego = self.ego
        rx, ry, th, _, _ = road.pose_at(ego.s0)
        l0 = road.lane_center(ego.lane) + ego.l_offset
        return InitialState(rx - l0 * math.sin(th), ry + l0 * math.cos(th), th + ego.heading,
                            ego.start_speed)

    def planner_config(self, kind: str, default: Any) -> Any:
        """``default`` (a planner config) with this scenario's ``[planner.<kind>]`` applied."""
        try:
            return apply_overrides(default, dict(self.planner_overrides.get(kind, {})))
        except OverrideError as exc:
            raise ScenarioError(str(self.path), f"planner.{kind}.{exc.key}",
                                exc.expectation) from None
