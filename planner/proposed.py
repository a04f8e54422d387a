"""The paper's planner (Algorithm 1): grid -> Dijkstra -> corridor -> receding-horizon MPC.

Infeasibility is an outcome, never an exception:

* no collision-free rough path, or (``CostConfig.block_right_pass``) only paths that pass
  right of the reference lane -> ``blocked``: keep-lane path, ``stop_request`` and ``stop_s``
  = the grid station before the first station that cannot be passed;
* a QP that fails -> ``fallback``: the previous plan resampled from the ego's new ``s`` if it
  still reaches ``FallbackConfig.min_cover`` metres ahead, else keep lane; either joined to the
  stitched start at the ego's station (:func:`planner.stitching.fallback_start`;
  :mod:`planner.fallback`), as the blocked keep-lane path is.

Each cycle the MPC step Δs follows the ego speed (:meth:`MpcConfig.step`), the grid covers
(2 Np + 1/2) Δs with a longitudinal step that follows Δs (:meth:`GridConfig.step`, by default
Δs / 2) and a lateral move per station scaled to keep the same maximum slope
(:meth:`GridConfig.lateral_cells`), and the MPC starts from the state given by the stitching
rule (:mod:`planner.stitching`). With a goal (``PlanningInput.goal``) the goal's lane is the
cycle's reference lane ``l_0`` of eq. 7 as the goal approaches (:mod:`planner.goal`; not in
the paper).
"""

from __future__ import annotations

import math
import time

import numpy as np

from planner.config import EgoGeometry, ProposedConfig
from planner.corridor import build_corridor
from planner.dijkstra import SearchResult, search_layered
from planner.fallback import blend_length, joined_to_ego, keep_lane_path, shifted_previous
from planner.goal import goal_layout
from planner.grid import build_grid
from planner.mpc import CondensedMpc, RecedingResult, condense, receding_horizon
from planner.obstacles import Prediction
from planner.qp import QpBackend, make_backend
from planner.records import (
    Corridor,
    Grid,
    Plan,
    PlanningInput,
    PlanStatus,
    RoughPath,
    StageTimes,
)
from planner.stitching import StartState, anchored_start, consistency_band, fallback_start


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


def row_reach(ego: EgoGeometry, ds: float) -> float:
    """How far [m] the corridor rows of one MPC step reach along s (eq. 27's f_i, b_i)."""
    return ds * math.ceil(max(ego.d_front, ego.d_rear) / ds)


def previous_step(previous: Plan | None) -> float | None:
    """The MPC step Δs of the previous plan (its station spacing), if there is one."""
    if previous is None or previous.path.s.size < 2:
        return None
    return float(previous.path.s[1] - previous.path.s[0])


def continued_corridor(previous: Plan | None, origin: StartState) -> Corridor | None:
    """The previous plan's corridor when this plan is stitched to that plan (a fresh plan
    the ego follows): the new corridor continues its shaped bounds."""
    if previous is None or previous.status is not PlanStatus.OK:
        return None
    return previous.corridor


class ProposedPlanner:
    """Algorithm 1 of the paper; satisfies :class:`planner.interface.Planner`.

    The condensed MPC matrices and the QP solver workspace are built once per quantised
    step Δs (on first use) and cached; each cycle only updates vectors.
    """

    name = "proposed"

    def __init__(self, config: ProposedConfig | None = None) -> None:
        self.config = config if config is not None else ProposedConfig()
        self._structures: dict[float, tuple[CondensedMpc, QpBackend]] = {}

    def structure(self, ds: float) -> tuple[CondensedMpc, QpBackend]:
        """The condensed MPC and its QP back end for step ``ds`` (built once, then cached)."""
        if ds not in self._structures:
            cfg = self.config.mpc
            mpc = condense(cfg, self.config.ego, ds)
            backend = make_backend(cfg.solver, mpc.H, mpc.M, cfg.u_max, cfg.osqp_eps)
            self._structures[ds] = (mpc, backend)
        return self._structures[ds]

    def _fallback(
        self, inp: PlanningInput, ds: float, status: PlanStatus, message: str, **parts: object
    ) -> Plan:
        cfg = self.config
        n = cfg.mpc.horizon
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
        room = self.curvature_limit(inp) - float(
            np.max(np.abs(path.ddl + inp.reference_curvature(path.s)))
        )
        start = fallback_start(inp.ego, inp.previous, cfg.stitch)
        length = blend_length(path, start, cfg.fallback.blend_distance, room)
        path = joined_to_ego(path, start, length)
        return Plan(planner=self.name, status=status, message=message, path=path, **parts)  # type: ignore[arg-type]

    def curvature_limit(self, inp: PlanningInput) -> float:
        """Largest |l'' + kappa_ref| of a plan at the ego's speed (:class:`CurvatureConfig`)."""
        return self.config.curvature.limit(inp.ego.speed)

    def plan(self, inp: PlanningInput) -> Plan:
        """One planning cycle (see the module docstring for the outcomes)."""
        cfg = self.config
        n, ds = cfg.mpc.horizon, cfg.mpc.step(inp.ego.speed, previous_step(inp.previous))
        t0 = time.perf_counter()
        lanes = goal_layout(inp, cfg.goal)  # the goal's lane as reference lane, if any
        origin = anchored_start(inp.ego, inp.previous, ds, cfg.stitch)
        prediction = Prediction.of(inp.obstacles, lanes, cfg.prediction)
        grid = build_grid(
            inp.ego,
            prediction,
            lanes,
            cfg.look_ahead(ds),
            cfg.grid.step(ds),
            cfg.grid,
            cfg.safety,
            cfg.ego,
            origin.s,
        )
        t1 = time.perf_counter()
        start = int(np.abs(grid.l - origin.x[0]).argmin())
        # no pass on the right of the goal's lane nor of the ego's own reference lane (its
        # grid cell: the grid is aligned to the goal's lane, eq. 1)
        lowest = min(lanes.reference_l, inp.lanes.reference_l)
        right_l0 = float(grid.l[np.abs(grid.l - lowest).argmin()])
        search = search_layered(
            grid.occupied,
            grid.l,
            start,
            lanes.reference_l,
            cfg.cost,
            cfg.grid.lateral_cells(grid.ds),
            right_l0,
        )
        t2 = time.perf_counter()
        starts_right = grid.l[start] < right_l0 - cfg.cost.center_band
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
                ds,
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
        stations = origin.s + ds * np.arange(2 * n + 1)
        corridor = build_corridor(
            stations, rough, inp.ego, prediction, lanes,
            cfg.corridor.window(inp.ego.speed), cfg.safety, cfg.ego.width, float(origin.x[0]),
            continued_corridor(inp.previous, origin), grid.seen, cfg.corridor.cut_release,
            row_reach(cfg.ego, ds),
        )
        t3 = time.perf_counter()
        mpc, backend = self.structure(ds)
        kappa = inp.reference_curvature(stations)
        comfort, steering = self.curvature_limit(inp), cfg.curvature.steering_limit()
        half = 0.5 * cfg.ego.width
        band = consistency_band(inp.previous, origin, stations,
                                (corridor.l_min + half, corridor.l_max - half), inp.ego, cfg.stitch)
        width = cfg.stitch.consistency_band
        result = receding_horizon(
            mpc, backend, origin.x, corridor, (-comfort - kappa, comfort - kappa), band, width
        )
        bound = "comfort"
        if result.path is None and steering > comfort:
            retry = receding_horizon(
                mpc, backend, origin.x, corridor, (-steering - kappa, steering - kappa), band,
                width,
            )
            result = RecedingResult(retry.path, result.solves + retry.solves,
                                    result.iterations + retry.iterations)
            bound = "steering"
        t4 = time.perf_counter()
        times = StageTimes(
            grid=t1 - t0, search=t2 - t0, corridor=t3 - t2, mpc=t4 - t3, total=t4 - t0
        )
        if result.path is None:
            return self._fallback(
                inp,
                ds,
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
            message=(
                f"{grid.mode} grid, {'stitched' if origin.stitched else 'measured'} start, "
                f"{bound} curvature bound"
            ),
            grid=grid,
            rough=rough,
            corridor=corridor,
            path=result.path,
            times=times,
            qp_solves=result.solves,
            qp_iterations=result.iterations,
        )
