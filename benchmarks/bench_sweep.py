"""The sweep engine's speed: the same 20 runs on an embedded LocalCluster with 2 workers vs 1
worker (throughput ratio), and the machinery's overhead per run vs the same runs executed
in-process one after the other (what ``testbench run`` does for one run).

    .venv/bin/python benchmarks/bench_sweep.py [--repeats 3] [--duration 10] [--json]

The 20 runs: the short overtake of ``sweeps/scenarios/short_overtake.toml``, 5 initial gaps
x 2 friction values x both planners, ``--duration`` simulated seconds each, the shipped FMU.
Each repeat measures, interleaved so that a noisy machine slows all alike:

* ``inprocess_s``: parse + make_vehicle + ``testbench.run.execute`` + close for every run,
  sequentially in this process, into a temporary folder (the runs' own work);
* ``sweep1_s`` / ``sweep2_s``: ``execute_runs`` of the same runs on a new LocalCluster with
  1 / 2 workers, cluster start and shutdown included;
* ``start1_s`` / ``start2_s``: ``execute_runs`` of the first 1 / 2 runs (one per worker) on
  a new cluster: its start, each worker's process start and imports, one run each, shutdown.

The difference ``sweep - start`` is what the remaining 19 / 18 runs cost once the cluster
and its workers are up. Reported (medians over repeats): the throughput ratio
``(18 / (sweep2 - start2)) / (19 / (sweep1 - start1))`` (the acceptance asks >= 1.8 on an
idle 2-core machine) and the per-run overhead ``((sweep1 - start1) / 19) / (inprocess /
20) - 1`` (asked <= 10 %); with the start included, ``sweep1 / sweep2`` and ``sweep1 /
inprocess - 1``. One unmeasured in-process run precedes the first repeat (imports).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

from testbench.run import execute
from testbench.sweep.cluster import execute_runs
from testbench.sweep.runs import RunSpec, resolve
from testbench.sweep.spec import parse_sweep
from vehicle.factory import make_vehicle

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "sweeps" / "scenarios" / "short_overtake.toml"


def bench_runs(duration: float) -> tuple[RunSpec, ...]:
    """The 20 runs of the benchmark."""
    data = {
        "name": "bench", "base": str(BASE), "planners": ["proposed", "baseline"],
        "parameters": [
            {"key": "duration", "values": [duration]},
            {"key": "targets[0].s0", "values": [30.0, 40.0, 50.0, 60.0, 70.0]},
            {"key": "vehicle.mu", "values": [1.0, 0.7]},
        ],
    }
    runs = resolve(parse_sweep(data, ROOT / "sweeps" / "bench.toml"))
    assert len(runs) == 20
    return runs


def in_process(runs: tuple[RunSpec, ...], out: Path) -> float:
    """Wall time of the runs executed one after the other in this process."""
    start = time.perf_counter()
    for run in runs:
        scenario = run.parse()
        spec = scenario.vehicle
        vehicle = make_vehicle(spec.kind, spec.fmu_map, dict(spec.parameters))
        try:
            execute(scenario, run.planner, vehicle, run.vehicle, run.controller,
                    out / run.run_id)
        finally:
            vehicle.close()
    return time.perf_counter() - start


def on_cluster(runs: tuple[RunSpec, ...], out: Path, workers: int) -> float:
    """Wall time of ``execute_runs`` on a new LocalCluster of ``workers`` (start included)."""
    start = time.perf_counter()
    execution = execute_runs(runs, out, workers=workers)
    assert len(execution.results) == len(runs)
    assert all(r.status == "completed" for r in execution.results), execution.results
    return time.perf_counter() - start


def measure(repeats: int, duration: float, progress: bool = True) -> dict[str, object]:
    """Interleaved measurements and their medians (see the module docstring)."""
    runs = bench_runs(duration)
    samples: dict[str, list[float]] = {k: [] for k in (
        "inprocess_s", "sweep1_s", "start1_s", "sweep2_s", "start2_s")}
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        root = Path(tmp)
        in_process(runs[:1], root / "warmup")
        for k in range(repeats):
            steps = (("inprocess_s", lambda d: in_process(runs, d)),
                     ("sweep1_s", lambda d: on_cluster(runs, d, 1)),
                     ("start1_s", lambda d: on_cluster(runs[:1], d, 1)),
                     ("sweep2_s", lambda d: on_cluster(runs, d, 2)),
                     ("start2_s", lambda d: on_cluster(runs[:2], d, 2)))
            for name, step in steps:
                folder = root / f"{name}-{k}"
                samples[name].append(step(folder))
                shutil.rmtree(folder, ignore_errors=True)
                if progress:
                    sys.stderr.write(f"repeat {k + 1}/{repeats} {name}: "
                                     f"{samples[name][-1]:.2f} s\n")
    m = {name: statistics.median(values) for name, values in samples.items()}
    n = len(runs)
    per_run1 = (m["sweep1_s"] - m["start1_s"]) / (n - 1)
    per_run2 = (m["sweep2_s"] - m["start2_s"]) / (n - 2)
    inprocess = m["inprocess_s"] / n
    return {
        "runs": n, "duration_s": duration, "repeats": repeats,
        "cpu_count": os.cpu_count(), "load_average": list(os.getloadavg()),
        "medians": m, "samples": samples,
        "per_run_s": {"inprocess": inprocess, "workers1": per_run1, "workers2": per_run2},
        "throughput_ratio_2_to_1": per_run1 / per_run2,
        "throughput_ratio_2_to_1_with_start": m["sweep1_s"] / m["sweep2_s"],
        "overhead_per_run": per_run1 / inprocess - 1.0,
        "overhead_per_run_with_start": m["sweep1_s"] / m["inprocess_s"] - 1.0,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--duration", type=float, default=10.0,
                        help="simulated seconds per run (default 10)")
    parser.add_argument("--json", action="store_true", help="JSON alone on stdout")
    args = parser.parse_args()
    result = measure(args.repeats, args.duration)
    if args.json:
        print(json.dumps(result, indent=2))
        return
    m = result["medians"]
    print(f"{result['runs']} runs of {args.duration:g} s, medians of {args.repeats} "
          f"(load average {result['load_average'][0]:.1f} on {result['cpu_count']} cores)")
    for name, value in m.items():  # type: ignore[union-attr]
        print(f"  {name:12s} {value:7.2f} s")
    print(f"throughput 2 workers / 1 worker: {result['throughput_ratio_2_to_1']:.2f} "
          f"({result['throughput_ratio_2_to_1_with_start']:.2f} with the cluster start)")
    print(f"overhead per run vs in-process: {100 * result['overhead_per_run']:.1f} % "
          f"({100 * result['overhead_per_run_with_start']:.1f} % with the cluster start)")


if __name__ == "__main__":
    main()
