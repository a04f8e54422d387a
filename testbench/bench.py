"""``testbench bench``: planner stage timings and co-simulation speed (DESIGN.md).

Both planners are measured on the same inputs in the same process
(:func:`testbench.bench_planner.measure_planner`); then scenario 1 is simulated closed loop
with each vehicle kind and its real-time factor (simulated seconds per wall second) reported,
with the vehicle's bare stepping rate beside it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from testbench import scenario as scenarios
from testbench.bench_planner import measure_planner, scenario1_situations
from testbench.cosim import CoSimulation
from testbench.planners import PLANNERS
from testbench.run import make_planner
from vehicle.factory import make_vehicle
from vehicle.throughput import steps_per_second

BENCH_SCENARIOS = ("scenario1",)
VEHICLE_KINDS = ("twotrack", "twotrack-fmu")
SITUATIONS, REPEATS = 40, 3
THROUGHPUT_SECONDS = 10.0


def run_bench(progress: Callable[[str], None] = lambda _: None) -> dict[str, Any]:
    """All measurements as the JSON object of DESIGN.md."""
    inputs = scenario1_situations(SITUATIONS, seed=0)
    results: dict[str, Any] = {}
    for kind, entry in PLANNERS.items():
        progress(f"bench: planner {kind}")
        results[f"planner.{kind}"] = measure_planner(entry.make(entry.default_config()),
                                                     inputs, REPEATS)
    results["planner.ratio_baseline_to_proposed"] = (
        results["planner.baseline"]["cycle_median_s"]
        / results["planner.proposed"]["cycle_median_s"]
    )
    for name in BENCH_SCENARIOS:
        sc = scenarios.load(name)
        entry_out: dict[str, Any] = {}
        for vehicle_kind in VEHICLE_KINDS:
            progress(f"bench: co-simulation {name} with {vehicle_kind}")
            planner, _ = make_planner("proposed", sc)
            vehicle = make_vehicle(vehicle_kind)
            try:
                result = CoSimulation(sc, planner, vehicle, "stanley").run()
                rate = steps_per_second(vehicle, THROUGHPUT_SECONDS,
                                        1.0 / sc.rates.controller_hz)
            finally:
                vehicle.close()
            entry_out[vehicle_kind] = {
                "status": result.status,
                "sim_time_s": result.sim_time,
                "wall_time_s": result.wall_time,
                "rtf": result.sim_time / result.wall_time,
                "plan_time_total_s": sum(c.wall for c in result.cycles),
                "vehicle_steps_per_s": rate,
            }
        results[f"cosim.{name}"] = entry_out
    return results


def format_table(results: dict[str, Any]) -> str:
    """A readable table of :func:`run_bench`'s results."""
    lines = ["planner      cycle median   cycle p95   search     corridor   mpc"]
    for kind in PLANNERS:
        r = results[f"planner.{kind}"]
        lines.append(
            f"{kind:12s} {r['cycle_median_s'] * 1e3:9.3f} ms {r['cycle_p95_s'] * 1e3:8.3f} ms"
            f" {r['search'] * 1e3:7.3f} ms {r['corridor'] * 1e3:7.3f} ms {r['mpc'] * 1e3:7.3f} ms"
        )
    lines.append(f"baseline / proposed cycle median: "
                 f"{results['planner.ratio_baseline_to_proposed']:.2f}")
    lines.append("")
    lines.append("co-simulation         vehicle        sim [s]  wall [s]  RTF    vehicle steps/s")
    for key, per_vehicle in results.items():
        if not key.startswith("cosim."):
            continue
        for kind, r in per_vehicle.items():
            lines.append(f"{key:21s} {kind:14s} {r['sim_time_s']:7.1f} {r['wall_time_s']:8.2f}"
                         f"  {r['rtf']:5.1f}  {r['vehicle_steps_per_s']:12.0f}")
    return "\n".join(lines)
