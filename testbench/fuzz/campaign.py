"""A fuzz campaign: scenario files, the list of runs, their execution and the outcome counts.

:func:`execute_runs` is the one place that runs the list; it calls
:func:`testbench.run.execute` once per run, in this process or in a pool of worker
processes. Its signature is what a sweep engine needs to take over::

    execute_runs(runs: Sequence[RunSpec], workers: int = 1) -> list[RunRecord]

Each run is a pure function of its :class:`RunSpec` (scenario file, planner, controller,
vehicle, run folder), so the results do not depend on the number of workers. A run that
raises (a crash: a bug, never the scenario's fault) becomes a record with status ``crash``
and the exception's last line as its message.
"""

from __future__ import annotations

import csv
import traceback
from collections import Counter
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from testbench.fuzz.generator import FuzzSettings, generate

CRASH = "crash"
RESULT_METRICS = ("min_gap_m", "road_edge_excess_max_m", "heading_error_max_rad",
                  "side_slip_max_rad", "minimal_risk_time_s", "sim_time_s")


@dataclass(frozen=True)
class RunSpec:
    """One run of the campaign."""

    scenario: Path
    planner: str
    controller: str
    vehicle: str
    out_dir: Path


@dataclass(frozen=True)
class RunRecord:
    """How one run ended."""

    spec: RunSpec
    status: str
    message: str
    metrics: dict[str, float | int] = field(default_factory=dict)


def write_scenarios(n: int, seed: int, folder: Path, settings: FuzzSettings) -> list[Path]:
    """Generate scenarios 0..n-1 of ``seed`` into ``folder``; their paths."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for index in range(n):
        generated = generate(seed, index, settings)
        path = folder / f"{generated.name}.toml"
        path.write_text(f"# {generated.kind}: accepted after {generated.attempts} attempt(s); "
                        f"reference in-lane driver's smallest gap "
                        f"{generated.reference_min_gap:.1f} m\n{generated.text}")
        paths.append(path)
    return paths


def run_list(scenarios: Sequence[Path], planners: Sequence[str], controllers: Sequence[str],
             vehicle: str, runs_dir: Path) -> list[RunSpec]:
    """Every scenario x planner x controller, each with its own run folder."""
    return [RunSpec(path, planner, controller, vehicle,
                    runs_dir / path.stem / f"{planner}-{controller}")
            for path in scenarios for planner in planners for controller in controllers]


def run_one(spec: RunSpec) -> RunRecord:
    """Execute one run through :func:`testbench.run.execute`."""
    from testbench import scenario as scenarios
    from testbench.run import execute
    from vehicle.factory import make_vehicle

    try:
        scenario = scenarios.load(str(spec.scenario))
        vehicle = make_vehicle(spec.vehicle, None)
        try:
            outcome = execute(scenario, spec.planner, vehicle, spec.vehicle, spec.controller,
                              spec.out_dir)
        finally:
            vehicle.close()
    except Exception as exc:
        last = traceback.format_exception_only(exc)[-1].strip()
        return RunRecord(spec, CRASH, last)
    return RunRecord(spec, outcome.status, outcome.message, outcome.metrics)


def execute_runs(runs: Sequence[RunSpec], workers: int = 1) -> list[RunRecord]:
    """Run every spec (sequentially, or in ``workers`` processes); records in input order."""
    if workers <= 1:
        return [run_one(spec) for spec in runs]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(run_one, runs))


def write_results(path: Path, records: Sequence[RunRecord]) -> None:
    """``results.csv``: one row per run with its status and the detection metrics."""
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["scenario", "planner", "controller", "vehicle", "status", *RESULT_METRICS,
                         "message", "run_dir"])
        for r in records:
            writer.writerow([r.spec.scenario.stem, r.spec.planner, r.spec.controller,
                             r.spec.vehicle, r.status,
                             *(r.metrics.get(m, "") for m in RESULT_METRICS), r.message,
                             str(r.spec.out_dir)])


def outcome_counts(records: Sequence[RunRecord]) -> dict[str, Counter[str]]:
    """Status counts per ``planner/controller`` and in ``all``."""
    counts: dict[str, Counter[str]] = {"all": Counter()}
    for r in records:
        key = f"{r.spec.planner}/{r.spec.controller}"
        counts.setdefault(key, Counter())[r.status] += 1
        counts["all"][r.status] += 1
    return counts
