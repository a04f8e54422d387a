"""The multi-rate co-simulation loop: traffic, planner, driver and vehicle.

One controller period ``dt = 1 / controller_hz`` is one ``vehicle.step`` (the vehicle
integrates internally at its own rate, e.g. 1 kHz inside an FMU), so the Python model and any
FMU run through the same code. Each period the ego's planner and driver
(:class:`testbench.sim.ego_controller.EgoController`: planning cycle, minimal risk, leaders,
steering and pedals) turn the vehicle's outputs and the targets into the vehicle's inputs;
the loop holds the world: vehicle, traffic, collision, monitors and logs.

Each step the referee (:class:`testbench.sim.referee.Referee`) checks the footprints for
contact, and the run stops at the first, judged there (who hit whom, at fault or not); then
the monitors (road departure, loss of control, goal) may end the run with their own status.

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
import time
from collections.abc import Callable
from dataclasses import dataclass
from itertools import chain

import numpy as np

from planner.interface import Planner
from planner.records import FloatArray
from testbench.scenario import Scenario
from testbench.scenario.traffic import MovingBox, Traffic
from testbench.sim.collision import (
    CollisionVerdict,
)
from testbench.sim.ego_controller import EgoController, PlanCycle
from testbench.sim.referee import Referee
from testbench.sim.runfolder import PlanSnapshot
from vehicle.interface import Vehicle, VehicleInputs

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


EXCHANGES = ("sequential", "jacobi")
"""When the vehicle gets the driver's command: ``sequential``, in the step the command was
computed (the default); ``jacobi``, one step later, as an FMI master that exchanges signals
between FMUs at the end of each communication step applies a planner FMU's command
(:mod:`testbench.fmi.engine`). The first step's command is then zero steering and pedals."""


class CoSimulation:
    """One closed-loop run of ``scenario`` with ``planner``, ``vehicle`` and a driver; the
    command reaches the vehicle as ``exchange`` says (:data:`EXCHANGES`)."""

    def __init__(self, scenario: Scenario, planner: Planner, vehicle: Vehicle,
                 controller: str, exchange: str = "sequential") -> None:
        if exchange not in EXCHANGES:
            raise ValueError(f"exchange {exchange!r}: expected one of {', '.join(EXCHANGES)}")
        self.exchange = exchange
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
        targets = traffic.targets
        referee = Referee(sc, road, geo, targets)
        n_t = len(targets)
        # one tuple per step (a list append costs a fraction of an array row's assignment)
        log: list[tuple[float, ...]] = []
        target_log: list[tuple[float, float, float, float, float]] = []  # n_t rows per step
        ego_length, ego_width = referee.ego_length, referee.ego_width
        speed_ctl, minimal_risk = ego.speed, ego.minimal_risk
        collision: CollisionVerdict | None = None
        status, message = "completed", f"simulated {sc.duration:g} s"
        rows = 0
        wall0, cpu0 = time.perf_counter(), time.process_time()
        gc.freeze()  # the collector sees the run's own objects only (module docstring)
        try:
            out = vehicle.reset(sc.initial_state(road))
            applied = VehicleInputs(0.0, 0.0, 0.0)  # jacobi: the previous step's command
            jacobi = self.exchange == "jacobi"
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
                ex, ey = referee.centre(out)
                target_log.extend([(target.x, target.y, target.yaw, target.s, target.l)
                                   for target in targets])
                log.append((t, x, y, yaw, vx, out.vy, out.yaw_rate, out.ax, out.ay,
                            inputs.steering_wheel_angle, out.road_wheel_angle, s, l,
                            inputs.accel_pedal, inputs.brake_pedal, ego.error,
                            float(speed_ctl.gap_active), speed_ctl.command,
                            float(minimal_risk.active)))
                rows = k + 1
                verdict = referee.step(t, out, s, l, ego.pose, ex, ey)
                if verdict is not None:
                    status, message, collision = verdict.status, verdict.message, verdict.collision
                    break
                if k == n_steps:
                    break
                if jacobi:
                    applied, inputs = inputs, applied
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
            collisions=int(collision is not None), collision=collision,
            min_gap=referee.min_gap,
            sim_time=max(rows - 1, 0) * dt,
            wall_time=wall, cpu_time=cpu,
            monitor_metrics=referee.peaks(),
        )
