"""The closed loop under libcosim against the built-in loop: same trajectory, same Table 2,
and the real-time factor of each, measured side by side in one run.

For scenario 1 and scenario 3, proposed and baseline planners, Stanley, the shipped vehicle
FMU, three runs each (``testbench run`` in a fresh process, as a user runs it):

* ``builtin``: the built-in loop, its default step ordering;
* ``jacobi``: the built-in loop with ``--exchange jacobi`` (each command applied one step
  later, as an FMI master applies a planner FMU's);
* ``libcosim``: ``--engine libcosim``, the vehicle, planner and traffic FMUs in libcosim.

It prints, per scenario and planner, the largest distance between the ego's positions
(libcosim against each built-in ordering) and the largest relative difference of the driven
Table 2 metrics; then the real-time factor of scenario 1 (proposed) over ``--repeats``
interleaved runs of each engine: medians and the ratio. Exit status 1 when libcosim and
``jacobi`` differ by more than rounding (1e-9: the planner FMU finds the targets' Frenet
coordinates from their world poses, the built-in loop has them), or the ego's positions
under libcosim and ``builtin`` by more than 1 cm. The Table 2 differences against
``builtin`` (the step ordering's own effect) are reported, and marked where above 1 %.

    .venv/bin/python benchmarks/bench_libcosim.py [--repeats 5] [--out DIR]
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from reports.table2 import FEATURES

ENGINES = {"builtin": (), "jacobi": ("--exchange", "jacobi"),
           "libcosim": ("--engine", "libcosim")}
DRIVEN = [metric for feature in FEATURES[:4] for _, metric in feature.statistics]
ROUNDING = 1e-9  # [m], relative: libcosim against jacobi
POSITION_LIMIT = 0.01  # [m]
METRIC_LIMIT = 0.01  # relative, reported


def run(scenario: str, planner: str, engine: str, out: Path) -> tuple[dict, np.ndarray]:
    """One ``testbench run``; its run.json and the ego's (x, y) per step."""
    subprocess.run([sys.executable, "-m", "testbench.cli", "run", scenario, "--planner",
                    planner, "--vehicle", "twotrack-fmu", "--out", str(out),
                    *ENGINES[engine]], check=True, capture_output=True)
    with (out / "timeseries.csv").open() as f:
        xy = np.array([(float(r["x"]), float(r["y"])) for r in csv.DictReader(f)])
    return json.loads((out / "run.json").read_text()), xy


def relative(a: float, b: float) -> float:
    return abs(a - b) / abs(b) if b else abs(a - b)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3,
                        help="interleaved runs of each engine for the real-time factor")
    parser.add_argument("--out", type=Path, default=None, help="keep the run folders here")
    args = parser.parse_args()
    failed = False
    with tempfile.TemporaryDirectory(prefix="bench-libcosim-") as tmp:
        root = args.out or Path(tmp)
        print(f"{'scenario':10s} {'planner':9s} {'vs':9s} {'max |dx| [m]':>13s} "
              f"{'max Table 2 diff':>17s}  worst metric")
        for scenario in ("scenario1", "scenario3"):
            for planner in ("proposed", "baseline"):
                done = {engine: run(scenario, planner, engine,
                                    root / f"{scenario}-{planner}-{engine}")
                        for engine in ENGINES}
                lc_json, lc_xy = done["libcosim"]
                for engine in ("jacobi", "builtin"):
                    js, xy = done[engine]
                    n = min(len(xy), len(lc_xy))
                    gap = float(np.hypot(*(lc_xy[:n] - xy[:n]).T).max()) if n else np.inf
                    diffs = {m: relative(lc_json["metrics"][m], js["metrics"][m])
                             for m in DRIVEN}
                    worst = max(diffs, key=diffs.get)
                    mark = " (> 1 %)" if diffs[worst] > METRIC_LIMIT else ""
                    print(f"{scenario:10s} {planner:9s} {engine:9s} {gap:13.2e} "
                          f"{diffs[worst]:17.2e}  {worst}{mark}")
                    same_length = len(xy) == len(lc_xy)
                    if engine == "jacobi":  # the same to rounding (targets seen from poses)
                        failed |= not same_length or gap > ROUNDING or diffs[worst] > ROUNDING
                    else:
                        failed |= not same_length or gap > POSITION_LIMIT
        factors: dict[str, list[float]] = {engine: [] for engine in ("builtin", "libcosim")}
        for k in range(args.repeats):
            for engine in factors:
                js, _ = run("scenario1", "proposed", engine, root / f"rtf-{engine}-{k}")
                factors[engine].append(js["metrics"]["real_time_factor"])
        medians = {engine: statistics.median(v) for engine, v in factors.items()}
        print(f"\nreal-time factor, scenario 1, proposed, Stanley, {args.repeats} interleaved "
              "runs each (median, all):")
        for engine, values in factors.items():
            print(f"  {engine:9s} {medians[engine]:6.2f}  "
                  f"({', '.join(f'{v:.2f}' for v in values)})")
        print(f"  built-in / libcosim: {medians['builtin'] / medians['libcosim']:.2f}x")
    print("\nmet" if not failed else "\nNOT MET: libcosim differs from the built-in loop")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
