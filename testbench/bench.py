"""``testbench bench``: planner stage timings and co-simulation speed (DESIGN.md).

The JSON object (``testbench bench --json``) is nested along DESIGN.md's dotted names::

    {"planner": {"proposed": {...}, "baseline": {...},
                 "ratio_baseline_to_proposed": {"cycle_median": ..., ...}},
     "cosim": {"scenario1": {"twotrack": {...}, "twotrack-fmu": {...}}, ...},
     "settings": {...}}

Both planners are measured on the same inputs in the same process, interleaved cycle by
cycle (:func:`testbench.bench_planner.measure_planners`), so the ratio is meaningful on a
noisy machine. Then every shipped scenario is simulated closed loop (proposed planner,
Stanley) with each vehicle kind and its real-time factor (simulated seconds per wall second)
reported, with the vehicle's bare stepping rate beside it. Timings are medians; nothing here
is asserted.
"""

from __future__ import annotations

import os
import platform
from collections.abc import Callable
from typing import Any

from testbench import scenario as scenarios
from testbench.bench_planner import measure_planners, scenario1_situations
from testbench.cosim import CoSimulation
from testbench.planners import SHIPPED as PLANNERS
from testbench.run import make_planner
from vehicle.factory import make_vehicle
from vehicle.throughput import steps_per_second

VEHICLE_KINDS = ("twotrack", "twotrack-fmu")
SITUATIONS, REPEATS = 40, 5
THROUGHPUT_SECONDS = 10.0
_RATIO_KEYS = ("cycle_median_s", "cycle_p95_s", "search", "corridor", "mpc")


def _ratios(baseline: dict[str, Any], proposed: dict[str, Any]) -> dict[str, float | None]:
    return {
        key.removesuffix("_s"): (baseline[key] / proposed[key] if proposed[key] else None)
        for key in _RATIO_KEYS
    }


def _cosim(name: str, vehicle_kind: str) -> dict[str, Any]:
    sc = scenarios.load(name)
    vehicle = make_vehicle(vehicle_kind)
    planner, _ = make_planner("proposed", sc, vehicle.geometry)
    try:
        result = CoSimulation(sc, planner, vehicle, "stanley").run()
        rate = steps_per_second(vehicle, THROUGHPUT_SECONDS, 1.0 / sc.rates.controller_hz)
    finally:
        vehicle.close()
    return {
        "status": result.status,
        "sim_time_s": result.sim_time,
        "wall_time_s": result.wall_time,
        "rtf": result.sim_time / result.wall_time,
        "plan_time_total_s": sum(c.wall for c in result.cycles),
        "vehicle_steps_per_s": rate,
    }


def run_bench(progress: Callable[[str], None] = lambda _: None) -> dict[str, Any]:
    """All measurements as the JSON object described in the module docstring."""
    progress("bench: planners (interleaved, same inputs)")
    planners = {kind: entry.make(entry.default_config()) for kind, entry in PLANNERS.items()}
    timing: dict[str, Any] = measure_planners(
        planners, scenario1_situations(SITUATIONS, seed=0), REPEATS
    )
    timing["ratio_baseline_to_proposed"] = _ratios(timing["baseline"], timing["proposed"])
    cosim: dict[str, Any] = {}
    for name in scenarios.shipped():
        cosim[name] = {}
        for kind in VEHICLE_KINDS:
            progress(f"bench: co-simulation {name} with {kind}")
            cosim[name][kind] = _cosim(name, kind)
    return {
        "planner": timing,
        "cosim": cosim,
        "settings": {
            "situations": SITUATIONS, "repeats": REPEATS, "cpu_count": os.cpu_count(),
            "python": platform.python_version(), "machine": platform.machine(),
        },
    }


def format_table(results: dict[str, Any]) -> str:
    """A readable table of :func:`run_bench`'s results."""
    timing = results["planner"]
    lines = ["planner      cycle median   cycle p95   search     corridor   mpc"]
    for kind in PLANNERS:
        r = timing[kind]
        lines.append(
            f"{kind:12s} {r['cycle_median_s'] * 1e3:9.3f} ms {r['cycle_p95_s'] * 1e3:8.3f} ms"
            f" {r['search'] * 1e3:7.3f} ms {r['corridor'] * 1e3:7.3f} ms {r['mpc'] * 1e3:7.3f} ms"
        )
    solve = timing["proposed"]["mpc_solve_median_s"]
    if solve is not None:
        lines.append(f"proposed: one MPC solve median {solve * 1e6:.1f} us")
    ratio = timing["ratio_baseline_to_proposed"]["cycle_median"]
    lines.append(f"baseline / proposed cycle median: {ratio:.2f}")
    lines.append("")
    lines.append("co-simulation  vehicle        sim [s]  wall [s]  RTF    vehicle steps/s")
    for name, per_vehicle in results["cosim"].items():
        for kind, r in per_vehicle.items():
            lines.append(f"{name:14s} {kind:14s} {r['sim_time_s']:7.1f} {r['wall_time_s']:8.2f}"
                         f"  {r['rtf']:5.1f}  {r['vehicle_steps_per_s']:12.0f}")
    return "\n".join(lines)
