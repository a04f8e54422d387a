"""The multi-rate co-simulation loop: traffic, planner, driver and vehicle.

One controller period ``dt = 1 / controller_hz`` is one ``vehicle.step`` (the vehicle
integrates internally at its own rate, e.g. 1 kHz inside an FMU), so the Python model and any
FMU run through the same code. Each period the ego's planner and driver
(:class:`testbench.sim.ego_controller.EgoController`: planning cycle, minimal risk, leaders,
steering and pedals) turn the vehicle's outputs and the targets into the vehicle's inputs;
the loop holds the world: vehicle, traffic, collision, monitors and logs.

Collisions are checked each step with oriented footprints (SAT); the run stops at the first,
judged there: which of the ego's faces the contact came through, with which target, and
whether the ego is at fault (:func:`testbench.sim.collision.classify_contact`).
Then each monitor of :mod:`testbench.sim.monitors` (road departure, loss of control) may end the
run with its own status.

During the loop the garbage collector sees only the objects the run makes: everything alive
when it starts (the imported modules, Numba's alone some 85,000 objects, and whatever the
process holds from earlier runs) is moved to its permanent generation (``gc.freeze``) and
given back at the end. Otherwise each full collection traverses all of them: 0.01 s a run in
a fresh process, 0.1 s in a run of about 1.5 s once Numba is loaded (both on a busy
machine). Results are unaffected: the collector never frees a reachable object, and a run
leaves almost no reference cycles (some 400 unreachable objects, from loading the FMU),
which are collected after it.
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from itertools import chain

import numpy as np

from planner.interface import Planner
from planner.records import FloatArray
from testbench.scenario import Scenario
from testbench.scenario.traffic import MovingBox, PosedTarget, Target, Traffic
from testbench.sim.collision import (
    CollisionVerdict,
    Footprint,
    centre_bound,
    circumradius,
    classify_contact,
    collision_verdict,
    separation,
    within_one_lane,
)
from testbench.sim.ego_controller import EgoController, PlanCycle
from testbench.sim.monitors import EgoSample, make_monitors
from testbench.sim.runfolder import PlanSnapshot
from vehicle.interface import InitialState, Vehicle, VehicleOutputs

LOG_COLUMNS: tuple[str, ...] = (
    "t", "x", "y", "yaw", "vx", "vy", "yaw_rate", "ax", "ay", "steering_wheel_angle",
    "road_wheel_angle", "s", "l", "accel_pedal", "brake_pedal", "tracking_error", "gap_mode",
    "accel_command", "minimal_risk",
)
TARGET_LOG_FIELDS: tuple[str, ...] = ("x", "y", "yaw", "s", "l")

Progress = Callable[[float, float], None]  # (simulated time, duration)


@dataclass(frozen=True, eq=False)
class SimResult:
    """Everything a run produced, trimmed to the steps actually simulated."""

    status: str
    message: str
    log: dict[str, FloatArray]
    target_ids: tuple[str, ...]
    target_sizes: FloatArray  # (n_targets, 2) length, width
    target_log: FloatArray  # (n_steps, n_targets, len(TARGET_LOG_FIELDS))
    snapshots: list[PlanSnapshot]
    cycles: list[PlanCycle]
    collisions: int
    min_gap: float
    sim_time: float
    wall_time: float
    cpu_time: float  # [s] this process's CPU time during the loop (steadier on a busy machine)
    monitor_metrics: dict[str, float]
    collision: CollisionVerdict | None = None  # who hit whom at the first contact, if any


class CoSimulation:
    """One closed-loop run of ``scenario`` with ``planner``, ``vehicle`` and a driver."""

    def __init__(self, scenario: Scenario, planner: Planner, vehicle: Vehicle,
                 controller: str) -> None:
        self.scenario = scenario
        self.planner = planner
        self.vehicle = vehicle
        self.controller = controller
        self.road = scenario.road()

    def run(self, progress: Progress | None = None) -> SimResult:
        """Simulate until the scenario's duration, a collision or an error."""
        sc, road, vehicle = self.scenario, self.road, self.vehicle
        geo = vehicle.geometry
        dt = 1.0 / sc.rates.controller_hz
        n_steps = round(sc.duration * sc.rates.controller_hz)
        traffic = Traffic(sc.targets, road, sc.traffic)
        ego = EgoController(sc, self.planner, geo, self.controller, road)
        monitors = make_monitors(road, geo, sc.monitors, sc.goal)
        n_t = len(traffic.targets)
        # one tuple per step (a list append costs a fraction of an array row's assignment)
        log: list[tuple[float, ...]] = []
        target_log: list[tuple[float, float, float, float, float]] = []  # n_t rows per step
        centre_offset = 0.5 * (geo.cg_to_front - geo.cg_to_rear)
        ego_length = geo.cg_to_front + geo.cg_to_rear
        ego_width = geo.width
        targets = traffic.targets
        ego_radius = circumradius(ego_length, geo.width)
        target_shapes = [(target.spec.length, target.spec.width,
                          circumradius(target.spec.length, target.spec.width))
                         for target in targets]
        speed_ctl, minimal_risk = ego.speed, ego.minimal_risk
        min_gap = math.inf
        collisions = 0
        collision: CollisionVerdict | None = None
        status, message = "completed", f"simulated {sc.duration:g} s"
        rows = 0
        wall0, cpu0 = time.perf_counter(), time.process_time()
        gc.freeze()  # the collector sees the run's own objects only (module docstring)
        try:
            rx, ry, rth, _, _ = road.pose_at(sc.ego.s0)
            l0 = road.lane_center(sc.ego.lane) + sc.ego.l_offset
            out = vehicle.reset(InitialState(rx - l0 * math.sin(rth), ry + l0 * math.cos(rth),
                                             rth + sc.ego.heading, sc.ego.start_speed))
            for k in range(n_steps + 1):
                t = k * dt
                bad = out.first_non_finite()
                if bad is not None:
                    raise FloatingPointError(f"vehicle output {bad} is not finite at t = {t:.2f} s")
                if progress is not None and ego.cycle_starts:
                    progress(t, sc.duration)
                inputs = ego.step(t, out, targets)
                x, y, yaw, vx = out.x, out.y, out.yaw, out.vx
                s, l = ego.s, ego.l
                ex, ey = x + centre_offset * math.cos(yaw), y + centre_offset * math.sin(yaw)
                hit: int | None = None  # the first target touching the ego
                for j, (target, (length, width, radius)) in enumerate(
                        zip(targets, target_shapes, strict=True)):
                    tx, ty, tyaw = target.x, target.y, target.yaw
                    if centre_bound(ex, ey, ego_radius, tx, ty, radius) < min_gap:
                        gap, touching = separation(Footprint(ex, ey, yaw, ego_length, ego_width),
                                                   Footprint(tx, ty, tyaw, length, width))
                        min_gap = min(min_gap, gap)
                        if touching and hit is None:
                            hit = j
                    target_log.append((tx, ty, tyaw, target.s, target.l))
                log.append((t, x, y, yaw, vx, out.vy, out.yaw_rate, out.ax, out.ay,
                            inputs.steering_wheel_angle, out.road_wheel_angle, s, l,
                            inputs.accel_pedal, inputs.brake_pedal, ego.error,
                            float(speed_ctl.gap_active), speed_ctl.command,
                            float(minimal_risk.active)))
                rows = k + 1
                if hit is not None:
                    collisions = 1
                    collision = self._judge_collision(
                        t, Footprint(ex, ey, yaw, ego_length, ego_width), out, s,
                        centre_offset, targets[hit], target_shapes[hit][:2])
                    status, message = "collision", collision.message()
                    break
                sample = EgoSample(t, out, s, l, ego.pose[2])
                verdict = None
                for monitor in monitors:
                    verdict = monitor.check(sample)
                    if verdict is not None:
                        break
                if verdict is not None:
                    status, message = verdict.status, verdict.message
                    break
                if k == n_steps:
                    break
                out = vehicle.step(t + dt, inputs)
                traffic.step(t, dt, s, MovingBox(ex, ey, yaw, ego_length, ego_width, vx))
        except KeyboardInterrupt:
            status, message = "aborted", f"interrupted by the user at t = {rows * dt:.2f} s"
        except Exception as exc:  # any failure midway still yields a run folder
            status = "aborted"
            message = f"{type(exc).__name__} at t = {rows * dt:.2f} s: {exc}"
        finally:
            gc.unfreeze()
        # the logs as arrays, inside the loop's time (they replace per-step row writes); a
        # run stopped between a step's log entries keeps its complete steps only
        n_log, n_target = len(LOG_COLUMNS), len(TARGET_LOG_FIELDS)
        table = np.fromiter(chain.from_iterable(log[:rows]), float, rows * n_log)
        targets_table = np.fromiter(chain.from_iterable(target_log[:rows * n_t]), float,
                                    rows * n_t * n_target)
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        table, targets_table = table.reshape(rows, n_log), targets_table.reshape(
            rows, n_t, n_target)
        return SimResult(
            status=status, message=message,
            log={name: table[:, i].copy() for i, name in enumerate(LOG_COLUMNS)},
            target_ids=tuple(t.spec.id for t in traffic.targets),
            target_sizes=np.array([[t.spec.length, t.spec.width] for t in traffic.targets],
                                  dtype=float).reshape(-1, 2),
            target_log=targets_table, snapshots=ego.snapshots, cycles=ego.cycles,
            collisions=collisions, collision=collision, min_gap=min_gap,
            sim_time=max(rows - 1, 0) * dt,
            wall_time=wall, cpu_time=cpu,
            monitor_metrics={k: v for m in monitors for k, v in m.peaks().items()},
        )

    def _judge_collision(self, t: float, ego: Footprint, out: VehicleOutputs, s: float,
                         centre_offset: float, target: Target | PosedTarget,
                         size: tuple[float, float]) -> CollisionVerdict:
        """The verdict on the first contact, at time ``t``, of the ego (footprint ``ego``,
        its centre ``centre_offset`` ahead of the centre of gravity at station ``s``) with
        ``target`` of ``size`` (length, width): the contact's face from both footprints and
        world velocities (the ego's at its footprint's centre, the target's along its
        heading), and whether the ego's four corners lie within one lane that exists at
        ``s``."""
        road, c, sn, w = self.road, math.cos(out.yaw), math.sin(out.yaw), out.yaw_rate
        ego_velocity = (out.vx * c - out.vy * sn - w * centre_offset * sn,
                        out.vx * sn + out.vy * c + w * centre_offset * c)
        k = road.pose_at(target.s)[3]
        speed = math.hypot(target.vs * (1.0 - k * target.l), target.vl)
        target_velocity = (speed * math.cos(target.yaw), speed * math.sin(target.yaw))
        footprint = Footprint(target.x, target.y, target.yaw, *size)
        contact = classify_contact(ego, ego_velocity, footprint, target_velocity)
        assert contact is not None  # the footprints overlap: the loop found them touching
        offsets = [road.locate(x, y, s)[1] for x, y in ego.corners()]
        lanes = [lane.edges for lane in road.lane_list if lane.exists(s, s)]
        return collision_verdict(t, target.spec.id, contact, within_one_lane(offsets, lanes))
