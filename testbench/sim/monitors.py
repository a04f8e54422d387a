"""End-of-run checks consulted by the co-simulation loop every controller step.

A run that looks fine but is not must never report ``completed``. Each monitor sees the ego
each step (:class:`EgoSample`) and either lets the run go on (``None``) or ends it with an
:class:`EndOfRun` (a status and a message). The loop asks every monitor in order after the
collision check and stops at the first verdict; a further end condition is one more class
with the same :meth:`Monitor.check` method, added to the list :func:`make_monitors` returns,
as :class:`GoalReached` is for scenarios with a goal region (CommonRoad), ending
``completed``.

Shipped monitors and their limits (:class:`MonitorConfig`, the scenario's ``[monitors]``
table overrides them):

* :class:`RoadDeparture`, status ``off_road``: a corner of the ego's footprint lies more
  than ``off_road_margin`` (0.5 m) past the outer edge of the outermost lane. Where the road's
  radius at the ego is ``exact_corner_radius`` (400 m) or more, corners are placed with the
  heading relative to the road on a locally straight road (the error of that on a curve of
  radius R is about (4.9 m)² / 2R, below 0.03 m for R >= 400 m); on a tighter curve each
  corner is projected on the road (a town corner of 4 m radius would otherwise put a car
  that keeps its lane a metre past the edge).
* :class:`LossOfControl`, status ``loss_of_control``: the heading relative to the road
  exceeds ``heading_limit`` (0.5 rad, 29 deg), or the body side-slip angle atan(vy / vx)
  exceeds ``slip_limit`` (0.15 rad, 8.6 deg; only above ``slip_min_speed`` = 5 m/s, where it
  is defined), for longer than ``hold_time`` (0.2 s); or the ego moves backwards faster than
  ``reverse_speed`` (0.5 m/s). A lane change at 100 km/h turns the ego by about 0.05 rad
  relative to the road, and a car at the limit of adhesion on dry road slides at 0.05-0.1
  rad: past these limits it is spinning.

Each monitor also keeps the extreme value it saw (:meth:`Monitor.peaks`), which the run
reports in ``run.json`` metrics: ``road_edge_excess_max_m`` (how far the footprint got past
the edge, negative while inside), ``heading_error_max_rad``, ``side_slip_max_rad`` and
``vx_min_mps``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Protocol

from testbench.config.monitor import MonitorConfig
from testbench.scenario.goal import Goal
from testbench.scenario.road import Road
from vehicle.interface import VehicleGeometry, VehicleOutputs

COMPLETED, OFF_ROAD, LOSS_OF_CONTROL = "completed", "off_road", "loss_of_control"


class EgoSample(NamedTuple):
    """The ego at one controller step: time, vehicle outputs, Frenet pose and the road's
    heading and curvature at ``s``. (A named tuple: one is made every step.)"""

    t: float
    out: VehicleOutputs
    s: float
    l: float
    road_heading: float
    road_curvature: float


@dataclass(frozen=True)
class EndOfRun:
    """A monitor's verdict: the run ends with ``status`` and ``message``."""

    status: str
    message: str


class Monitor(Protocol):
    """An end-of-run check."""

    def check(self, sample: EgoSample) -> EndOfRun | None:
        """The verdict for this step, or None to go on."""
        ...

    def peaks(self) -> dict[str, float]:
        """Extreme values seen so far, for the run's metrics."""
        ...


def heading_error(sample: EgoSample) -> float:
    """Ego yaw minus the road heading, wrapped to (-pi, pi]."""
    d = sample.out.yaw - sample.road_heading
    return math.atan2(math.sin(d), math.cos(d))


class RoadDeparture:
    """``off_road`` once the footprint is more than ``margin`` past an outer road edge."""

    def __init__(self, road: Road, geometry: VehicleGeometry, margin: float,
                 exact_corner_radius: float = MonitorConfig.exact_corner_radius) -> None:
        self.road = road
        self.exact_curvature = 1.0 / exact_corner_radius if exact_corner_radius > 0 \
            else math.inf
        lanes = road.lane_list
        self.l_right = min(lane.edges[0] for lane in lanes)
        self.l_left = max(lane.edges[1] for lane in lanes)
        self.uniform = all(lane.exists(-math.inf, math.inf) for lane in lanes)
        self.front, self.rear, self.half_width = (geometry.cg_to_front, geometry.cg_to_rear,
                                                  0.5 * geometry.width)
        self.margin = margin
        self.excess_max = -math.inf

    def edges(self, s: float, l: float) -> tuple[float, float]:
        """The outer road edges (right, left) beside the ego at station ``s``: the whole
        road's on a road whose lanes all run its full length, else the lanes that exist at
        ``s`` and join the one the ego is in (all of the road's where the ego is in none)."""
        if self.uniform:
            return self.l_right, self.l_left
        return self.road.drivable(s, l) or (self.l_right, self.l_left)

    def edge_excess(self, sample: EgoSample) -> float:
        """How far the footprint reaches past the nearer outer edge [m] (negative inside)."""
        l_right, l_left = self.edges(sample.s, sample.l)
        if abs(sample.road_curvature) > self.exact_curvature:
            offsets = self.corner_offsets(sample)
            return max(max(offsets) - l_left, l_right - min(offsets))
        de = heading_error(sample)
        c, sn = math.cos(de), math.sin(de)
        side = self.half_width * abs(c)
        left = max(self.front * sn, -self.rear * sn) + side
        right = max(-self.front * sn, self.rear * sn) + side
        return max(sample.l + left - l_left, l_right - (sample.l - right))

    def corner_offsets(self, sample: EgoSample) -> list[float]:
        """The lateral offsets of the footprint's four corners, each projected on the road."""
        out = sample.out
        c, sn = math.cos(out.yaw), math.sin(out.yaw)
        hw, locate = self.half_width, self.road.locate
        return [locate(out.x + a * c - b * sn, out.y + a * sn + b * c, sample.s)[1]
                for a in (self.front, -self.rear) for b in (hw, -hw)]

    def check(self, sample: EgoSample) -> EndOfRun | None:
        excess = self.edge_excess(sample)
        self.excess_max = max(self.excess_max, excess)
        if excess > self.margin:
            side = "left" if sample.l > 0.5 * (self.l_left + self.l_right) else "right"
            return EndOfRun(OFF_ROAD, f"left the road at t = {sample.t:.2f} s: footprint "
                                      f"{excess:.2f} m past the {side} edge (limit "
                                      f"{self.margin:g} m)")
        return None

    def peaks(self) -> dict[str, float]:
        return {"road_edge_excess_max_m": self.excess_max}


class LossOfControl:
    """``loss_of_control`` on a spin, a slide or reversing (limits in :class:`MonitorConfig`)."""

    def __init__(self, config: MonitorConfig) -> None:
        self.config = config
        self.since: float | None = None  # first time of the current exceedance
        self.heading_max = 0.0
        self.slip_max = 0.0
        self.vx_min = math.inf

    def check(self, sample: EgoSample) -> EndOfRun | None:
        c, out = self.config, sample.out
        de = abs(heading_error(sample))
        slip = abs(math.atan2(out.vy, out.vx)) if out.vx > c.slip_min_speed else 0.0
        self.heading_max = max(self.heading_max, de)
        self.slip_max = max(self.slip_max, slip)
        self.vx_min = min(self.vx_min, out.vx)
        if out.vx < -c.reverse_speed:
            return EndOfRun(LOSS_OF_CONTROL, f"moving backwards at t = {sample.t:.2f} s "
                                             f"(vx = {out.vx:.2f} m/s)")
        if de <= c.heading_limit and slip <= c.slip_limit:
            self.since = None
            return None
        if self.since is None:
            self.since = sample.t
        if sample.t - self.since < c.hold_time:
            return None
        return EndOfRun(LOSS_OF_CONTROL, f"lost control at t = {sample.t:.2f} s: heading "
                                         f"{de:.2f} rad to the road (limit {c.heading_limit:g}),"
                                         f" side slip {slip:.2f} rad (limit {c.slip_limit:g}) "
                                         f"for {c.hold_time:g} s")

    def peaks(self) -> dict[str, float]:
        return {"heading_error_max_rad": self.heading_max, "side_slip_max_rad": self.slip_max,
                "vx_min_mps": self.vx_min}


class GoalReached:
    """``completed`` once the ego state reaches the scenario's goal region (a CommonRoad
    planning problem's goal, :class:`testbench.scenario.goal.Goal`)."""

    def __init__(self, goal: Goal) -> None:
        self.goal = goal

    def check(self, sample: EgoSample) -> EndOfRun | None:
        out = sample.out
        if self.goal.reached(sample.t, out.x, out.y, out.yaw, math.hypot(out.vx, out.vy)):
            return EndOfRun(COMPLETED, f"goal reached at t = {sample.t:.2f} s")
        return None

    def peaks(self) -> dict[str, float]:
        return {}


def make_monitors(road: Road, geometry: VehicleGeometry, config: MonitorConfig,
                  goal: Goal | None = None) -> list[Monitor]:
    """The monitors the loop consults each step, in order; a goal's last (an ego that
    reaches its goal while leaving the road has left the road)."""
    monitors: list[Monitor] = [RoadDeparture(road, geometry, config.off_road_margin,
                                             config.exact_corner_radius),
                               LossOfControl(config)]
    if goal is not None:
        monitors.append(GoalReached(goal))
    return monitors
