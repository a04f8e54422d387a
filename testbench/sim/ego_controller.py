"""The ego's side of the closed loop: planning cycle, minimal risk, leaders, steering, pedals.

:class:`EgoController` is everything between the vehicle's outputs and its inputs. The
built-in loop (:mod:`testbench.sim.cosim`) calls :meth:`EgoController.step` once a controller
period with the vehicle's outputs and the targets in the scene; so does the planner FMU
(:mod:`testbench.fmi.planner_slave`), which sees the targets as an FMI master hands them
over (:class:`testbench.scenario.traffic.SeenTarget`). The world (vehicle, traffic,
collision, monitors, logs) stays in the loop.

Each step, at time ``t``:

* the ego's Frenet state ``s, l`` by projecting the centre of gravity on the reference line;
* every ``controller_hz / planner_hz`` steps a planning cycle, which sees the state at its
  start: ``l' = (1 - k_r l) tan(dtheta)`` with ``dtheta`` the course angle (yaw + side-slip
  angle) minus the road heading; ``l''`` from the driven-path curvature ``yaw_rate / vx``
  (:func:`testbench.scenario.road.frenet_derivatives`); ``speed = |v|``; targets as
  :class:`~planner.records.ObstacleTrack` with their Frenet velocities. The planner's
  computing time is measured with ``perf_counter``. The refined path is resampled (cubic
  Hermite on l, l'), extended 60 m at its end lateral offset, converted to x, y, heading and
  curvature through the road and handed to the lateral controller;
* the speed controller (:mod:`testbench.driver.speed_control`) follows the set speed, keeps a
  gap to every target in or entering the planned path within its stopping distance and stops
  before ``stop_s`` when the planner requests it (:mod:`testbench.driver.gap_keeping`), and
  brakes comfortably while the planner is blocked or falls back
  (:mod:`testbench.driver.minimal_risk`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np

from planner.fallback import joined_to_ego
from planner.interface import Planner
from planner.obstacles import obstacle_rows
from planner.records import (
    CURVATURE_OFFSETS,
    EgoFrenetState,
    LaneLayout,
    ObstacleTrack,
    Plan,
    PlanningInput,
    ReferenceCurvature,
    RefinedPath,
)
from testbench.driver.gap_keeping import EgoLongitudinal, LeaderSelector, closing_from_behind
from testbench.driver.lateral import DriverGeometry, TrackedPath, make_controller
from testbench.driver.minimal_risk import MinimalRisk
from testbench.driver.speed_control import SpeedController
from testbench.driver.tracked_path import tracked_path
from testbench.scenario import Scenario
from testbench.scenario.goal import goal_region
from testbench.scenario.road import Road, frenet_derivatives
from testbench.scenario.traffic import PosedTarget, Target
from testbench.sim.runfolder import PlanSnapshot
from vehicle.interface import VehicleGeometry, VehicleInputs, VehicleOutputs


@dataclass(frozen=True, eq=False)
class PlanCycle:
    """Measured time of one planning cycle and the plan's own stage times."""

    t: float
    wall: float
    plan: Plan


def lane_path(ego: EgoFrenetState, lane_l: float, resolution: float) -> RefinedPath:
    """The centre line of the lane at offset ``lane_l`` from just behind the ego to 8 s of
    travel (at least 100 m) ahead, joined to the ego's (l, l') over 3 s of travel (at least
    30 m; :func:`planner.fallback.joined_to_ego`): what the driver follows during
    minimal-risk braking."""
    stations = np.arange(ego.s - 5.0, ego.s + max(100.0, 8.0 * ego.speed), resolution)
    zeros = np.zeros_like(stations)
    lane = RefinedPath(stations, np.full_like(stations, lane_l), zeros, zeros.copy(),
                       zeros.copy())
    return joined_to_ego(lane, ego, max(30.0, 3.0 * ego.speed))


class EgoController:
    """The ego's planner and driver for ``scenario`` on a vehicle of ``geometry``, with the
    lateral controller ``controller`` (``stanley`` or ``pure-pursuit``)."""

    def __init__(self, scenario: Scenario, planner: Planner, geometry: VehicleGeometry,
                 controller: str, road: Road | None = None) -> None:
        self.scenario = scenario
        self.planner = planner
        self.road = road if road is not None else scenario.road()
        self.config = config = scenario.controller
        rates = scenario.rates
        self.dt = 1.0 / rates.controller_hz
        self.plan_every = round(rates.controller_hz / rates.planner_hz)
        self.lateral = make_controller(
            controller, DriverGeometry(geometry.wheelbase, geometry.cg_to_front_axle), config)
        self.speed = SpeedController(config.speed, config.gap, scenario.ego.set_speed,
                                     config.emergency, config.curve, 1.0 / rates.planner_hz)
        self.selector = LeaderSelector(config.gap, config.speed.max_decel)
        self.minimal_risk = MinimalRisk(config.minimal_risk, 1.0 / rates.planner_hz)
        self.cycles: list[PlanCycle] = []
        self.snapshots: list[PlanSnapshot] = []
        self._front, self._half_width = geometry.cg_to_front, 0.5 * geometry.width
        self._half_length = 0.5 * (geometry.cg_to_front + geometry.cg_to_rear)
        self._k = 0
        self._s_hint = scenario.ego.s0
        self.plan: Plan | None = None
        self.tracked: TrackedPath | None = None
        self.held: RefinedPath | None = None  # the lane held during minimal-risk braking
        # this step's ego state and commands, for the loop's log
        self.s = self.l = self.error = 0.0
        self.pose: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)

    @property
    def cycle_starts(self) -> bool:
        """Whether the next :meth:`step` starts a planning cycle."""
        return self._k % self.plan_every == 0

    def step(self, t: float, out: VehicleOutputs,
             targets: Sequence[Target | PosedTarget]) -> VehicleInputs:
        """The vehicle's inputs at time ``t`` from its outputs ``out`` and the ``targets``."""
        x, y, yaw, vx = out.x, out.y, out.yaw, out.vx
        self.s, self.l, self.pose = s, l, _ = self.road.locate(x, y, self._s_hint)
        self._s_hint = s
        # tracking error against the plan being followed, taken before a replan replaces it
        # (a fresh plan may start at the ego; see testbench.measures.metrics)
        tracked = self.tracked
        self.error = tracked.preview(x, y)[0] if tracked is not None else 0.0
        ego_lon = EgoLongitudinal(s, vx, self._front, self._half_width, l)
        gap_config = self.config.gap
        if self.cycle_starts:
            tracked = self._plan_cycle(t, out, ego_lon, targets)
        self._k += 1
        plan = self.plan
        assert plan is not None and tracked is not None
        rear_threat = closing_from_behind(gap_config, ego_lon, l, self._half_length, targets)
        leaders = self.selector.leaders(t, plan, targets, ego_lon, rear_threat, self.held)
        steer = self.lateral.steer(tracked, x, y, yaw, vx, out.yaw_rate)
        accel, brake = self.speed.pedals(vx, out.ax, self.dt, leaders,
                                         self.minimal_risk.decel(rear_threat),
                                         self.selector.in_path,
                                         self.speed.curve_acceleration(vx, tracked, s))
        return VehicleInputs(steer, accel, brake)

    def _plan_cycle(self, t: float, out: VehicleOutputs, ego_lon: EgoLongitudinal,
                    targets: Sequence[Target | PosedTarget]) -> TrackedPath:
        """Plan (timed) at time ``t``, record the cycle, update minimal risk and return the
        path the driver follows until the next cycle."""
        s, l, pose, road = self.s, self.l, self.pose, self.road
        lanes = road.lanes(self.scenario.ego.lane, (s, l))  # lanes may begin or end
        tracks = tuple(target.track() for target in targets if target.present)
        self.plan = plan = self._plan(t, out, lanes, tracks)
        heading = out.yaw - pose[2]
        l_rate = out.vx * math.sin(heading) + out.vy * math.cos(heading)
        self.minimal_risk.update(
            plan.status, l, l_rate, lanes,
            partial(closing_from_behind, self.config.gap, ego_lon,
                    ego_half_length=self._half_length, targets=targets))
        resolution = self.config.path_resolution
        self.held = (lane_path(EgoFrenetState(s, l, l_rate / max(out.vx, 1.0), 0.0,
                                              max(out.vx, 0.0)),
                               self.minimal_risk.lane_l, resolution)
                     if self.minimal_risk.holds_lane else None)
        self.tracked = tracked = tracked_path(
            road, self.held if self.held is not None else plan.path, resolution)
        return tracked

    def _plan(self, t: float, out: VehicleOutputs, lanes: LaneLayout,
              tracks: tuple[ObstacleTrack, ...]) -> Plan:
        """Build the planner input at time ``t`` with the ego at (s, l) and the scenario's
        goal (:func:`testbench.scenario.goal.goal_region`), and plan (timed)."""
        s, l = self.s, self.l
        _, _, th, k_ref, dk_ref = self.pose
        course = out.yaw + math.atan2(out.vy, out.vx) if out.vx > 0.1 else out.yaw
        curvature = out.yaw_rate / out.vx if out.vx > 0.1 else 0.0
        dl, ddl = frenet_derivatives(l, math.atan2(math.sin(course - th), math.cos(course - th)),
                                     curvature, k_ref, dk_ref)
        stations = s + CURVATURE_OFFSETS
        inp = PlanningInput(
            ego=EgoFrenetState(s, l, dl, ddl, math.hypot(out.vx, out.vy)),
            obstacles=tracks, lanes=lanes, previous=self.plan,
            curvature=ReferenceCurvature(stations, self.road.curvature(stations)),
            goal=goal_region(self.scenario.goal, self.road, t),
        )
        t0 = time.perf_counter()
        plan = self.planner.plan(inp)
        wall = time.perf_counter() - t0
        self.cycles.append(PlanCycle(t, wall, plan))
        self.snapshots.append(PlanSnapshot.from_plan(t, s, l, plan, obstacle_rows(tracks)))
        return plan
