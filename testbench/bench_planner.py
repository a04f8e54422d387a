"""Planner timing benchmark (measured, not asserted): scenario-1 situations and a generic
per-stage timer usable for any :class:`planner.interface.Planner`."""

from __future__ import annotations

import time

import numpy as np

from planner.interface import Planner
from planner.records import EgoFrenetState, LaneLayout, ObstacleTrack, PlanningInput

_EGO_SPEED = 110.0 / 3.6
_TARGET_SPEED = 90.0 / 3.6


def scenario1_situations(n: int, seed: int = 0) -> list[PlanningInput]:
    """``n`` deterministic scenario-1 situations: straight road of 3 or 2 lanes (3.5 m), ego at
    110 km/h in the right lane, one target 40-80 m ahead in the ego lane at 90 km/h."""
    if n < 1:
        raise ValueError(f"n is {n}; expected >= 1")
    rng = np.random.default_rng(seed)
    inputs = []
    for k in range(n):
        lanes = LaneLayout.uniform(3 if k % 2 == 0 else 2, 3.5, 0)
        s0 = float(rng.uniform(0.0, 1000.0))
        ego = EgoFrenetState(
            s=s0,
            l=float(rng.uniform(-0.2, 0.2)),
            dl=float(rng.uniform(-0.005, 0.005)),
            ddl=0.0,
            speed=_EGO_SPEED,
        )
        target = ObstacleTrack(
            id="target",
            s=s0 + float(rng.uniform(40.0, 80.0)),
            l=0.0,
            length=4.7,
            width=1.85,
            vs=_TARGET_SPEED,
        )
        inputs.append(PlanningInput(ego=ego, obstacles=(target,), lanes=lanes))
    return inputs


def measure_planner(
    planner: Planner, inputs: list[PlanningInput], repeats: int
) -> dict[str, float]:
    """Cycle median / p95 and per-stage medians [s] over ``repeats`` passes over ``inputs``.

    ``mpc_solve_median_s`` is the median over cycles of (mpc stage time / qp_solves).
    """
    if repeats < 1 or not inputs:
        raise ValueError("measure_planner needs at least one input and repeats >= 1")
    cycles, grid, search, corridor, mpc, per_solve = [], [], [], [], [], []
    for _ in range(repeats):
        for inp in inputs:
            t0 = time.perf_counter()
            plan = planner.plan(inp)
            cycles.append(time.perf_counter() - t0)
            grid.append(plan.times.grid)
            search.append(plan.times.search)
            corridor.append(plan.times.corridor)
            mpc.append(plan.times.mpc)
            if plan.qp_solves > 0:
                per_solve.append(plan.times.mpc / plan.qp_solves)
    return {
        "cycle_median_s": float(np.median(cycles)),
        "cycle_p95_s": float(np.percentile(cycles, 95)),
        "grid": float(np.median(grid)),
        "search": float(np.median(search)),
        "corridor": float(np.median(corridor)),
        "mpc": float(np.median(mpc)),
        "mpc_solve_median_s": float(np.median(per_solve)) if per_solve else float("nan"),
    }
