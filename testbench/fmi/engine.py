"""``testbench run --engine libcosim``: the closed loop as a system of FMUs that libcosim runs.

:func:`testbench_system` lays out the system: the vehicle FMU (the shipped one, or a user's
with its signal mapping), the planner FMU (:mod:`testbench.fmi.planner`) and the traffic FMU
(:mod:`testbench.fmi.traffic`), their connections and parameter values, as an SSP system
(:mod:`testbench.fmi.ssp`; ``testbench export SCENARIO --to ssp`` writes it).
:func:`run_libcosim` builds the FMUs (cached), runs the system in libcosim
(:mod:`testbench.fmi.libcosim`) and writes the normal run folder from the observed signals,
so ``report`` and ``compare`` read it unchanged.

How the signals become the run folder. libcosim steps every FMU from ``t_k`` to ``t_k+1``
with the others' outputs at ``t_k`` and exchanges them after the step (Jacobi stepping). So
the planner FMU, during the step from ``t_k``, holds the vehicle's outputs and the targets at
``t_k``, and the outputs it gives after the step are what its driver decided from them: each
sample of the planner FMU's inputs and outputs is one row of the built-in loop's log at
``t_k``. The run's end is judged over these rows by the same referee as the built-in loop
(:class:`testbench.sim.referee.Referee`: first contact, then the monitors), and the run is
cut there. The planning cycles come from the planner FMU's record (its ``record_file``).

The one difference from the built-in loop is that ordering: the vehicle applies a command one
step after the driver decided it (and zero steering and pedals in the first step). The
built-in loop does the same with ``--exchange jacobi``, and then the two agree to rounding
(tests/testbench/fmi/test_engine.py).
"""

from __future__ import annotations

import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from testbench.config.planners import folder_name
from testbench.fmi.libcosim import Observed, run_ssp
from testbench.fmi.planner import (
    COMMANDS,
    DIAGNOSTICS,
    GEOMETRY,
    TARGET_INPUTS,
    VEHICLE_OUTPUTS,
    PlannerBuild,
    Record,
    build_planner_fmu,
    read_record,
    target_input,
)
from testbench.fmi.ssp import (
    Component,
    Connection,
    Parameter,
    System,
    vehicle_initial_parameters,
    vehicle_input_connections,
    vehicle_output_connections,
    write_ssp,
)
from testbench.fmi.traffic import EGO_INPUTS, build_traffic_fmu, ego_shape
from testbench.run import RunLabels, RunOutcome, planner_config, write_run
from testbench.scenario import Scenario
from testbench.scenario.traffic import SeenSpec, SeenTarget
from testbench.sim.cosim import LOG_COLUMNS, SimResult
from testbench.sim.ego_controller import PlanCycle
from testbench.sim.referee import Referee, Verdict
from testbench.sim.runfolder import PlanSnapshot
from vehicle.fmu_map import FmuMapping
from vehicle.interface import VehicleGeometry, VehicleOutputs

VEHICLE, PLANNER, TRAFFIC = "vehicle", "planner", "traffic"
"""The system's component names."""


@dataclass(frozen=True)
class SystemSpec:
    """What the system holds: the scenario (``scenario_file`` as the FMUs read it, and its
    record), the planner, its profile and driver, the vehicle FMU with its signal mapping
    (None: the shipped FMU's), tunable parameters, geometry and names (its model's, and the
    kind asked for, as run.json records them), the FMU cache folder and the target slots."""

    scenario: Scenario
    scenario_file: str
    planner: str
    planner_profile: str
    controller: str
    vehicle_fmu: Path
    mapping: FmuMapping | None
    vehicle_parameters: tuple[tuple[str, float], ...]
    geometry: VehicleGeometry
    fmu_dir: Path
    vehicle_name: str = "vehicle FMU"
    vehicle_label: str = "twotrack-fmu"
    max_targets: int = 0

    @property
    def slots(self) -> int:
        """Target slots of the planner and traffic FMUs: ``max_targets``, at least one per
        target of the scenario (0: exactly that). Every slot is 8 connections that libcosim
        moves each step through pythonfmu's per-variable Python calls, so the engine runs
        with no spare slot; an exported system keeps spare ones for the user's traffic."""
        return max(self.max_targets, len(self.scenario.targets), 1)


def testbench_system(spec: SystemSpec, record_file: Path | None = None) -> System:
    """The closed loop of ``spec`` as an SSP system; the FMUs are built (or found in the
    cache). ``record_file``: where the planner FMU writes its planning cycles."""
    sc = spec.scenario
    planner_fmu = build_planner_fmu(
        PlannerBuild(spec.planner, spec.planner_profile, spec.controller, spec.slots),
        spec.fmu_dir / f"planner_{folder_name(spec.planner)}_{spec.controller}_"
                       f"{spec.slots}.fmu")
    traffic_fmu = build_traffic_fmu(spec.fmu_dir / f"traffic_{spec.slots}.fmu",
                                    spec.scenario_file, sc.traffic, spec.slots)
    geo = spec.geometry
    planner_parameters = (
        Parameter("scenario_file", spec.scenario_file),
        Parameter("planner_profile", spec.planner_profile),
        Parameter("record_file", str(record_file) if record_file is not None else ""),
        *(Parameter(name, float(getattr(geo, name))) for name in GEOMETRY))
    shape = ego_shape(geo)
    traffic_parameters = (
        Parameter("scenario_file", spec.scenario_file), Parameter("traffic", sc.traffic),
        Parameter("ego_length", shape.length), Parameter("ego_width", shape.width),
        Parameter("ego_centre_offset", shape.centre_offset))
    vehicle_parameters = (*vehicle_initial_parameters(sc.initial_state(sc.road()), spec.mapping),
                          *(Parameter(name, value) for name, value in spec.vehicle_parameters))
    targets = tuple(Connection(TRAFFIC, target_input(i, field), PLANNER, target_input(i, field))
                    for i in range(spec.slots) for field in TARGET_INPUTS)
    return System(
        name=f"{sc.name}_{spec.planner}",
        components=(Component(VEHICLE, spec.vehicle_fmu, vehicle_parameters),
                    Component(PLANNER, planner_fmu, planner_parameters),
                    Component(TRAFFIC, traffic_fmu, traffic_parameters)),
        connections=(
            *vehicle_output_connections(VEHICLE, PLANNER, VEHICLE_OUTPUTS, spec.mapping),
            *vehicle_output_connections(VEHICLE, TRAFFIC, EGO_INPUTS, spec.mapping),
            *targets,
            *vehicle_input_connections(PLANNER, {c: c for c in COMMANDS}, VEHICLE,
                                       spec.mapping)),
        step_size=1.0 / sc.rates.controller_hz,
        # one step more than the loop's: the planner's samples lag its inputs by one
        stop_time=sc.duration + 1.0 / sc.rates.controller_hz,
    )


def planner_observations(slots: int) -> tuple[str, ...]:
    """The planner FMU's variables the engine records: its inputs (the vehicle's outputs
    and the targets) and outputs (commands and the driver's state)."""
    return (*VEHICLE_OUTPUTS, *COMMANDS, *DIAGNOSTICS,
            *(target_input(i, f) for i in range(slots) for f in TARGET_INPUTS))


def run_libcosim(spec: SystemSpec, out_dir: Path) -> RunOutcome:
    """Run the closed loop of ``spec`` in libcosim and write the run folder ``out_dir``."""
    sc = spec.scenario
    with tempfile.TemporaryDirectory(prefix="testbench-libcosim-") as tmp:
        record_file = Path(tmp) / "planner.record"
        system = testbench_system(spec, record_file)
        archive = write_ssp(system, Path(tmp) / f"{system.name}.ssp")
        names = planner_observations(spec.slots)
        wall0, cpu0 = time.perf_counter(), time.process_time()  # the FMUs are built
        observed = run_ssp(archive, {PLANNER: names}, system.stop_time, system.step_size)
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        # a run whose step failed may end without the planner FMU terminating
        record = read_record(record_file) if record_file.is_file() else Record((), ())
    result = observed_result(sc, spec.geometry, observed, list(record.cycles),
                             list(record.snapshots), wall, cpu)
    labels = RunLabels(spec.planner, planner_config(spec.planner, sc, spec.geometry),
                       spec.vehicle_name, spec.vehicle_label, spec.geometry,
                       spec.controller, "libcosim", "jacobi")
    return write_run(out_dir, sc, result, labels)


def observed_result(scenario: Scenario, geometry: VehicleGeometry, observed: Observed,
                    cycles: list[PlanCycle], snapshots: list[PlanSnapshot], wall: float,
                    cpu: float) -> SimResult:
    """The run's :class:`~testbench.sim.cosim.SimResult` from the planner FMU's samples
    (module docstring): one log row per sample, judged row by row by the referee and cut at
    its first verdict."""
    road = scenario.road()
    rows = observed.time.size
    specs = scenario.targets
    ids = [spec.id for spec in specs]
    referee = Referee(scenario, road, geometry,
                      [SeenTarget(i, road, SeenSpec(spec.id, spec.length, spec.width))
                       for i, spec in enumerate(specs)])
    dt = 1.0 / scenario.rates.controller_hz
    columns = {name: observed[f"{PLANNER}.{name}"] for name in
               (*VEHICLE_OUTPUTS, *COMMANDS, *DIAGNOSTICS)}
    target_values = np.stack([np.stack([observed[f"{PLANNER}.{target_input(i, f)}"]
                                        for f in TARGET_INPUTS], axis=1)
                              for i in range(len(ids))], axis=1) if ids \
        else np.empty((rows, 0, len(TARGET_INPUTS)))
    target_log = np.full((rows, len(ids), 5), np.nan)
    verdict: Verdict | None = None
    n = rows
    for k in range(rows):
        t = k * dt
        out = VehicleOutputs(**{name: float(columns[name][k]) for name in VEHICLE_OUTPUTS})
        for i, target in enumerate(referee.targets):
            x, y, yaw, vx, vy, length, width, valid = target_values[k, i]
            target.see(valid > 0.5, x, y, yaw, vx, vy, length, width)
            target_log[k, i] = (target.x, target.y, target.yaw, target.s, target.l)
        if out.first_non_finite() is not None:
            verdict, n = Verdict("aborted", f"vehicle output {out.first_non_finite()} is not "
                                            f"finite at t = {t:.2f} s"), k
            break
        s, l = float(columns["s"][k]), float(columns["l"][k])
        ex, ey = referee.centre(out)
        verdict = referee.step(t, out, s, l, road.pose_at(s), ex, ey)
        if verdict is not None:
            n = k + 1
            break
    log = _log(columns, n, dt)
    last = float(log["t"][-1]) if n else -math.inf  # the last step the run folder keeps
    if verdict is None and observed.error is not None:
        verdict = Verdict("aborted", f"libcosim stopped at t = {rows * dt:.2f} s: "
                                     f"{observed.error}")
    status, message = ("completed", f"simulated {scenario.duration:g} s") if verdict is None \
        else (verdict.status, verdict.message)
    return SimResult(
        status=status, message=message, log=log, target_ids=tuple(ids),
        target_sizes=np.array([[t.length, t.width] for t in scenario.targets],
                              dtype=float).reshape(-1, 2),
        target_log=target_log[:n], snapshots=[s for s in snapshots if s.t <= last],
        cycles=[c for c in cycles if c.t <= last],
        collisions=int(verdict is not None and verdict.collision is not None),
        collision=verdict.collision if verdict is not None else None,
        min_gap=referee.min_gap, sim_time=max(n - 1, 0) * dt, wall_time=wall, cpu_time=cpu,
        monitor_metrics=referee.peaks())


def _log(columns: dict[str, np.ndarray], n: int, dt: float) -> dict[str, np.ndarray]:
    """The loop's log columns of the first ``n`` rows (the planner FMU's diagnostics carry
    the loop's own names)."""
    log = {"t": np.arange(n) * dt}
    for name in LOG_COLUMNS[1:]:
        log[name] = np.asarray(columns[name][:n], dtype=float).copy()
    return log
