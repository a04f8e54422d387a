"""The paper's planner (Algorithm 1): grid -> Dijkstra -> corridor -> receding-horizon MPC.

Infeasibility is an outcome, never an exception:

* no collision-free rough path, or (``CostConfig.block_right_pass``) only paths that pass
  right of the reference lane -> ``blocked``: keep-lane path, ``stop_request`` and ``stop_s``
  = the grid station before the first station that cannot be passed;
* a QP that fails -> ``fallback``: the previous plan resampled from the ego's new ``s`` if it
  still reaches ``FallbackConfig.min_cover`` metres ahead, else keep lane.
"""

from __future__ import annotations

import time

import numpy as np

from planner.config import ProposedConfig
from planner.corridor import build_corridor, lane_index
from planner.dijkstra import SearchResult, search_layered
from planner.grid import build_grid
from planner.mpc import condense, receding_horizon
from planner.qp import make_backend
from planner.records import (
    Grid,
    Plan,
    PlanningInput,
    PlanStatus,
    RefinedPath,
    RoughPath,
    StageTimes,
)


def keep_lane_path(inp: PlanningInput, ds: float, n: int) -> RefinedPath:
    """Straight path on the centre of the lane the ego is in, N + 1 points Δs apart."""
    centre = inp.lanes.lane_centers[int(lane_index(np.array(inp.ego.l), inp.lanes))]
    s = inp.ego.s + ds * np.arange(n + 1)
    zeros = np.zeros(n + 1)
    return RefinedPath(s=s, l=np.full(n + 1, centre), dl=zeros, ddl=zeros.copy(), dddl=zeros.copy())


def shifted_previous(inp: PlanningInput, ds: float, n: int, min_cover: float) -> RefinedPath | None:
    """The previous plan resampled at the ego's new stations, if it reaches ``min_cover``
    metres ahead; past its end the path holds its last offset with zero derivatives."""
    if inp.previous is None:
        return None
    old = inp.previous.path
    if old.s.size < 2 or old.s[0] > inp.ego.s or old.s[-1] - inp.ego.s < min_cover:
        return None
    s = inp.ego.s + ds * np.arange(n + 1)
    inside = s <= old.s[-1]

    def resample(values: np.ndarray) -> np.ndarray:
        return np.where(inside, np.interp(s, old.s, values), 0.0)

    return RefinedPath(
        s=s,
        l=np.interp(s, old.s, old.l),
        dl=resample(old.dl),
        ddl=resample(old.ddl),
        dddl=resample(old.dddl),
    )


def blocking_station(grid: Grid, search: SearchResult, right_penalty: float) -> float:
    """Grid station before the first one the ego cannot pass (no reachable cell, or the rough
    path's first right-of-reference cell when right passing is refused)."""
    reachable = np.isfinite(search.dist).any(axis=1)
    if not reachable.all():
        first = int(np.argmin(reachable))
    else:
        assert search.cells is not None
        dist_on_path = search.dist[np.arange(grid.s.size), search.cells]
        first = int(np.argmax(dist_on_path >= right_penalty))
    return float(grid.s[max(first - 1, 0)])


class ProposedPlanner:
    """Algorithm 1 of the paper; satisfies :class:`planner.interface.Planner`.

    The condensed MPC matrices and the QP solver workspace are built once here; each cycle
    only updates vectors.
    """

    name = "proposed"

    def __init__(self, config: ProposedConfig | None = None) -> None:
        self.config = config if config is not None else ProposedConfig()
        mpc = self.config.mpc
        self._mpc = condense(mpc, self.config.ego)
        self._backend = make_backend(mpc.solver, self._mpc.H, self._mpc.M, mpc.u_max, mpc.osqp_eps)

    def _fallback(
        self, inp: PlanningInput, status: PlanStatus, message: str, **parts: object
    ) -> Plan:
        cfg = self.config
        n, ds = cfg.mpc.horizon, cfg.mpc.ds
        path = (
            None
            if status is PlanStatus.BLOCKED
            else shifted_previous(inp, ds, n, cfg.fallback.min_cover)
        )
        if path is None:
            path = keep_lane_path(inp, ds, n)
            message += "; keeping lane"
        else:
            message += "; previous plan shifted"
        return Plan(planner=self.name, status=status, message=message, path=path, **parts)  # type: ignore[arg-type]

    def plan(self, inp: PlanningInput) -> Plan:
        """One planning cycle (see the module docstring for the outcomes)."""
        cfg = self.config
        n, ds = cfg.mpc.horizon, cfg.mpc.ds
        t0 = time.perf_counter()
        grid = build_grid(
            inp.ego, inp.obstacles, inp.lanes, cfg.look_ahead, cfg.grid, cfg.safety, cfg.ego
        )
        t1 = time.perf_counter()
        start = int(np.abs(grid.l - inp.ego.l).argmin())
        search = search_layered(
            grid.occupied,
            grid.l,
            start,
            inp.lanes.reference_l,
            cfg.cost,
            cfg.grid.max_lateral_cells,
        )
        t2 = time.perf_counter()
        starts_right = grid.l[start] < inp.lanes.reference_l - cfg.cost.center_band
        right_pass = (
            cfg.cost.block_right_pass and not starts_right and search.cost >= cfg.cost.penalty_right
        )
        if search.cells is None or right_pass:
            rough = None if search.cells is None else RoughPath(s=grid.s, l=grid.l[search.cells])
            why = (
                "no collision-free rough path"
                if search.cells is None
                else ("only paths passing right of the reference lane")
            )
            times = StageTimes(grid=t1 - t0, search=t2 - t0, total=time.perf_counter() - t0)
            return self._fallback(
                inp,
                PlanStatus.BLOCKED,
                why,
                grid=grid,
                rough=rough,
                corridor=None,
                times=times,
                stop_request=True,
                stop_s=blocking_station(grid, search, cfg.cost.penalty_right),
            )
        rough = RoughPath(s=grid.s, l=grid.l[search.cells])
        stations = inp.ego.s + ds * np.arange(2 * n + 1)
        corridor = build_corridor(
            stations, rough, inp.ego, inp.obstacles, inp.lanes, cfg.corridor, cfg.safety
        )
        t3 = time.perf_counter()
        x_start = np.array([inp.ego.l, inp.ego.dl, inp.ego.ddl])
        result = receding_horizon(self._mpc, self._backend, x_start, corridor)
        t4 = time.perf_counter()
        times = StageTimes(
            grid=t1 - t0, search=t2 - t0, corridor=t3 - t2, mpc=t4 - t3, total=t4 - t0
        )
        if result.path is None:
            return self._fallback(
                inp,
                PlanStatus.FALLBACK,
                f"QP failed at receding step {result.solves}",
                grid=grid,
                rough=rough,
                corridor=corridor,
                times=times,
                qp_solves=result.solves,
                qp_iterations=result.iterations,
            )
        return Plan(
            planner=self.name,
            status=PlanStatus.OK,
            message=f"{grid.mode} grid",
            grid=grid,
            rough=rough,
            corridor=corridor,
            path=result.path,
            times=times,
            qp_solves=result.solves,
            qp_iterations=result.iterations,
        )
