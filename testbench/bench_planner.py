"""Planner timing benchmark (measured, not asserted): scenario-1 situations and a generic
per-stage timer usable for any :class:`planner.interface.Planner`."""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field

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


@dataclass
class _Samples:
    """Per-cycle timings of one planner, gathered over a benchmark."""

    cycle: list[float] = field(default_factory=list)
    grid: list[float] = field(default_factory=list)
    search: list[float] = field(default_factory=list)
    corridor: list[float] = field(default_factory=list)
    mpc: list[float] = field(default_factory=list)
    per_solve: list[float] = field(default_factory=list)

    def add(self, planner: Planner, inp: PlanningInput) -> None:
        t0 = time.perf_counter()
        plan = planner.plan(inp)
        self.cycle.append(time.perf_counter() - t0)
        self.grid.append(plan.times.grid)
        self.search.append(plan.times.search)
        self.corridor.append(plan.times.corridor)
        self.mpc.append(plan.times.mpc)
        if plan.qp_solves > 0:
            self.per_solve.append(plan.times.mpc / plan.qp_solves)

    def summary(self) -> dict[str, float | None]:
        return {
            "cycle_median_s": float(np.median(self.cycle)),
            "cycle_p95_s": float(np.percentile(self.cycle, 95)),
            "grid": float(np.median(self.grid)),
            "search": float(np.median(self.search)),
            "corridor": float(np.median(self.corridor)),
            "mpc": float(np.median(self.mpc)),
            "mpc_solve_median_s": float(np.median(self.per_solve)) if self.per_solve else None,
            "cycles": len(self.cycle),
        }


def measure_planners(
    planners: Mapping[str, Planner], inputs: list[PlanningInput], repeats: int
) -> dict[str, dict[str, float | None]]:
    """Cycle median / p95 and per-stage medians [s] of each planner over ``repeats`` passes.

    The planners are interleaved: for every repeat and input each planner plans once in turn,
    so the drift of a noisy machine hits all of them alike and their ratio is meaningful.
    ``mpc_solve_median_s`` is the median over cycles of (mpc stage time / qp_solves), None
    for a planner that solved no QP.
    """
    if repeats < 1 or not inputs or not planners:
        raise ValueError("measuring needs a planner, at least one input and repeats >= 1")
    samples = {name: _Samples() for name in planners}
    for _ in range(repeats):
        for inp in inputs:
            for name, planner in planners.items():
                samples[name].add(planner, inp)
    return {name: s.summary() for name, s in samples.items()}


def measure_planner(
    planner: Planner, inputs: list[PlanningInput], repeats: int
) -> dict[str, float | None]:
    """:func:`measure_planners` for a single planner."""
    return measure_planners({planner.name: planner}, inputs, repeats)[planner.name]
