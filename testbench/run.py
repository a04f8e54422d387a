"""One ``testbench run``: build planner, vehicle and driver, simulate, write the run folder."""

from __future__ import annotations

import dataclasses
import importlib.metadata
import platform
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from planner.interface import Planner
from planner.records import PlanStatus
from testbench.config.planners import default_config, load_factory
from testbench.measures import metrics as run_metrics
from testbench.scenario import Scenario
from testbench.sim.cosim import (
    LOG_COLUMNS,
    TARGET_LOG_FIELDS,
    CoSimulation,
    Progress,
    SimResult,
)
from testbench.sim.planner_guard import GuardConfig, GuardedPlanner
from testbench.sim.runfolder import (
    PLAN_TIMES_COLUMNS,
    PLAN_TIMES_CSV,
    PLANS_NPZ,
    RUN_JSON,
    TARGET_COLUMNS,
    TARGETS_CSV,
    TIMESERIES_COLUMNS,
    TIMESERIES_CSV,
    write_csv,
    write_json,
    write_plans,
)
from vehicle.interface import Vehicle, VehicleGeometry

_VERSIONED = ("frenet-mpc-testbench", "numpy", "scipy", "osqp", "daqp", "fmpy")


@dataclass(frozen=True)
class RunOutcome:
    """Where a run was written, how it ended and its metrics."""

    run_dir: Path
    status: str
    message: str
    metrics: dict[str, float | int]


def package_versions() -> dict[str, str]:
    """Versions of Python and the packages a run depends on."""
    versions = {"python": platform.python_version()}
    for name in _VERSIONED:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def make_planner(
    kind: str, scenario: Scenario, geometry: VehicleGeometry | None = None
) -> tuple[Planner, Any]:
    """The planner ``kind`` (a registered name or ``package.module:Factory``) fitted to the
    vehicle's ``geometry`` (when given), configured with the scenario's overrides and wrapped
    in the planner guard, and its config."""
    config = planner_config(kind, scenario, geometry)
    return GuardedPlanner(load_factory(kind).make(config), GuardConfig()), config


def planner_config(kind: str, scenario: Scenario, geometry: VehicleGeometry | None = None
                   ) -> Any:
    """The config of planner ``kind``: its default fitted to ``geometry`` (when given), with
    the scenario's overrides applied."""
    return scenario.planner_config(kind, default_config(kind, geometry))


def goal_outcome(scenario: Scenario, result: SimResult) -> tuple[bool | None, float | None]:
    """Whether the run reached the scenario's goal and when (None, None without a goal).

    The loop stops at the first step that reaches the goal, so only the last logged step can.
    """
    if scenario.goal is None:
        return None, None
    log = result.log
    if log["t"].size == 0:
        return False, None
    t, x, y, yaw = (float(log[k][-1]) for k in ("t", "x", "y", "yaw"))
    speed = float(np.hypot(log["vx"][-1], log["vy"][-1]))
    reached = scenario.goal.reached(t, x, y, yaw, speed)
    return reached, t if reached else None


def guard_summary(result: SimResult) -> tuple[int, str | None]:
    """Cycles whose plan the guard replaced, and the first such cycle's time and message."""
    errors = [c for c in result.cycles if c.plan.status is PlanStatus.ERROR]
    first = f"t = {errors[0].t:.2f} s: {errors[0].plan.message}" if errors else None
    return len(errors), first


def collision_fields(result: SimResult) -> dict[str, str | bool | None]:
    """run.json's verdict on the run's collision: ``collision_kind``, ``collision_target``
    and ``at_fault`` (each null without a collision)."""
    verdict = result.collision
    if verdict is None:
        return {"collision_kind": None, "collision_target": None, "at_fault": None}
    return {"collision_kind": str(verdict.kind), "collision_target": verdict.target,
            "at_fault": verdict.at_fault}


def _scenario_config(scenario: Scenario) -> dict[str, Any]:
    return {
        "name": scenario.name, "file": str(scenario.path),
        "description": scenario.description, "seed": scenario.seed,
        "duration": scenario.duration, "rates": dataclasses.asdict(scenario.rates),
        "road": {"lanes": scenario.n_lanes, "lane_width": scenario.lane_width,
                 "oncoming_lanes": scenario.oncoming_lanes,
                 "segments": [dataclasses.asdict(s) for s in scenario.segments]},
        "ego": dataclasses.asdict(scenario.ego),
        "targets": [dataclasses.asdict(t) for t in scenario.targets],
        "vehicle": {"kind": scenario.vehicle.kind,
                    "map": str(scenario.vehicle.fmu_map) if scenario.vehicle.fmu_map else None,
                    "parameters": dict(scenario.vehicle.parameters)},
        **_recorded_road(scenario),
    }


def _recorded_road(scenario: Scenario) -> dict[str, Any]:
    """A recorded (CommonRoad) road's start pose, lanes (null: no end) and goal."""
    if scenario.lane_list is None and scenario.goal is None:
        return {}

    def finite(v: float) -> float | None:
        return v if np.isfinite(v) else None

    lanes = [{"center": lane.center, "width": lane.width,
              "spans": [[finite(a), finite(b)] for a, b in lane.spans]}
             for lane in scenario.lane_list or ()]
    return {"origin": list(scenario.origin), "lane_list": lanes,
            "goal": dataclasses.asdict(scenario.goal) if scenario.goal is not None else None}


def execute(
    scenario: Scenario,
    planner_kind: str,
    vehicle: Vehicle,
    vehicle_label: str,
    controller: str,
    out_dir: Path,
    progress: Progress | None = None,
    exchange: str = "sequential",
) -> RunOutcome:
    """Simulate in the built-in loop and write the run folder ``out_dir`` (created if
    needed); ``exchange``: when the vehicle gets each command
    (:data:`testbench.sim.cosim.EXCHANGES`)."""
    planner, planner_config = make_planner(planner_kind, scenario, vehicle.geometry)
    result = CoSimulation(scenario, planner, vehicle, controller, exchange).run(progress)
    return write_run(out_dir, scenario, result, RunLabels(
        planner_kind, planner_config, vehicle.name, vehicle_label, vehicle.geometry,
        controller, "builtin", exchange))


@dataclass(frozen=True)
class RunLabels:
    """What run.json says ran: the planner (kind and config), the vehicle (its model's name,
    the kind asked for, its geometry), the driver's lateral controller, the engine that
    stepped the system and the command exchange (:data:`testbench.sim.cosim.EXCHANGES`)."""

    planner_kind: str
    planner_config: Any
    vehicle_name: str
    vehicle_label: str
    geometry: VehicleGeometry
    controller: str
    engine: str
    exchange: str


def write_run(out_dir: Path, scenario: Scenario, result: SimResult,
              labels: RunLabels) -> RunOutcome:
    """Compute the metrics of ``result`` and write the run folder ``out_dir``."""
    metrics = run_metrics.compute(result, scenario.road(), labels.geometry)
    metrics["planner_error_cycles"], first_error = guard_summary(result)
    goal_reached, goal_time = goal_outcome(scenario, result)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_json(out_dir / RUN_JSON, {
        "scenario": scenario.name, "planner": labels.planner_kind,
        "vehicle": labels.vehicle_label, "controller": labels.controller,
        "engine": labels.engine, "exchange": labels.exchange,
        "status": result.status, "traffic": scenario.traffic,
        "message": result.message,
        "planner_error": first_error, "goal_reached": goal_reached, "goal_time_s": goal_time,
        **collision_fields(result),
        "config": {
            "scenario": _scenario_config(scenario),
            "planner": dataclasses.asdict(labels.planner_config),
            "controller": dataclasses.asdict(scenario.controller),
            "vehicle": {"name": labels.vehicle_name,
                        "geometry": dataclasses.asdict(labels.geometry)},
        },
        "versions": package_versions(),
        "timing_metrics": list(run_metrics.TIMING_METRICS),
        "metrics": metrics,
    })
    write_timeseries(out_dir / TIMESERIES_CSV, result)
    write_targets(out_dir / TARGETS_CSV, result)
    write_plan_times(out_dir / PLAN_TIMES_CSV, result)
    write_plans(out_dir / PLANS_NPZ, result.snapshots)
    return RunOutcome(out_dir, result.status, result.message, metrics)


def write_timeseries(path: Path, result: SimResult) -> None:
    """``timeseries.csv``: the required columns first, then the loop's extra signals."""
    columns = dict(result.log)
    columns.update(run_metrics.derived_columns(result))
    extra = tuple(c for c in LOG_COLUMNS if c not in TIMESERIES_COLUMNS)
    write_csv(path, TIMESERIES_COLUMNS + extra, columns)


def write_targets(path: Path, result: SimResult) -> None:
    """``targets.csv``: one row per target in the scene per logged step (a replayed target
    that is not in the scene at a step, NaN in the log, has no row for it)."""
    n_steps, n_targets = result.target_log.shape[:2]
    present = np.isfinite(result.target_log[:, :, 0]).reshape(-1)
    rows: dict[str, np.ndarray | list] = {
        "t": np.repeat(result.log["t"], n_targets)[present],
        "id": list(np.array(list(result.target_ids) * n_steps, dtype=object)[present]),
        "length": np.tile(result.target_sizes[:, 0], n_steps)[present],
        "width": np.tile(result.target_sizes[:, 1], n_steps)[present],
    }
    for i, name in enumerate(TARGET_LOG_FIELDS):
        rows[name] = result.target_log[:, :, i].reshape(-1)[present]
    write_csv(path, TARGET_COLUMNS, rows)


def write_plan_times(path: Path, result: SimResult) -> None:
    """``plan_times.csv``: measured cycle time and the planner's stage times per cycle."""
    cycles = result.cycles
    rows: dict[str, np.ndarray | list] = {
        "t": np.array([c.t for c in cycles]),
        "total": np.array([c.wall for c in cycles]),
        "status": [str(c.plan.status) for c in cycles],
    }
    for stage in ("grid", "search", "corridor", "mpc"):
        rows[stage] = np.array([getattr(c.plan.times, stage) for c in cycles])
    write_csv(path, PLAN_TIMES_COLUMNS, rows)
