"""The "previous study" baseline planner (Li et al. 2023, Apollo-parameterised).

One cycle: DP path over sampled points joined by quintics (:mod:`.dp_path`, stage
``search``) -> path bounds with the DP's pass sides (:mod:`.path_bounds`, stage
``corridor``) -> one piecewise-jerk QP over the whole horizon (:mod:`.piecewise_jerk`, stage
``mpc``). The DP levels and the QP's stations (Δs apart) span the same horizon,
``max(min_horizon, horizon_time · v)`` rounded up to ``horizon_quantum``. The l term of
the QP pulls towards the DP path (Apollo's ``path_reference_l`` mode), the end term towards
the DP path's last l. With a goal (``PlanningInput.goal``) the goal's lane is the cycle's
``reference_l`` as the goal approaches (:mod:`planner.goal`; not Apollo's, not the paper's).
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from planner.baseline.config import BaselineConfig
from planner.baseline.dp_path import EdgeShapeCache, plan_dp_path, right_pass_limit
from planner.baseline.fallback import first_conflict_s, keep_lane_path
from planner.baseline.path_bounds import PathBounds, path_bounds
from planner.baseline.piecewise_jerk import JerkProblem, PiecewiseJerkSolver, banded_problem
from planner.baseline.stitching import stitched_input
from planner.fallback import resample_previous
from planner.goal import goal_input
from planner.records import (
    FloatArray,
    Plan,
    PlannerInputError,
    PlanningInput,
    PlanStatus,
    RefinedPath,
    RoughPath,
    StageTimes,
)
from planner.stitching import consistency_band


def implied_lateral_acceleration(distance: FloatArray, ddl: FloatArray, kappa_ref: FloatArray,
                                 speed: float, deceleration: float) -> float:
    """The least lateral acceleration [m/s²] with which the ego can follow a path with l'' =
    ``ddl`` on a reference of curvature ``kappa_ref``, at stations ``distance`` metres ahead of
    it, from ``speed`` braking at ``deceleration``: the largest v(d)² |l'' + kappa_ref| with
    v(d)² = max(v² - 2 a d, 0). |l'' + kappa_ref| is the path's curvature to first order in l'
    and kappa_ref l (as in the proposed planner's bound, :class:`planner.config.CurvatureConfig`).
    Braking as hard as it can, the ego reaches a station no faster than v(d): a bend far ahead
    needs little, one just ahead of a fast ego needs v² κ."""
    reach = np.maximum(speed * speed - 2.0 * deceleration * np.maximum(distance, 0.0), 0.0)
    return float(np.max(reach * np.abs(ddl + kappa_ref)))


class BaselinePlanner:
    """Apollo-style DP + piecewise-jerk QP planner (satisfies :class:`planner.interface.Planner`).

    A QP path that the car cannot follow even braking as hard as it can (more lateral
    acceleration than :attr:`EgoGeometry.max_acceleration` at the speed it can be down to at
    each station, :func:`implied_lateral_acceleration`) is refused and the cycle is
    ``blocked`` (keep lane, stop before the first conflict): the piecewise-jerk QP bounds l''
    only by the steering angle, as Apollo's does, and in Apollo its speed optimiser, which
    keeps v² κ within a lateral-acceleration limit along the path, would find no speed profile
    for such a path.

    Like Apollo it plans from the previous plan's state at the ego's station while the ego
    stays close to it (:class:`planner.config.StitchConfig`, trajectory stitching), else from
    the measured state.

    Keeps one OSQP workspace per problem size and the DP's edge shapes between calls; plans
    depend only on the input and the configuration (every QP solve starts cold,
    :mod:`planner.osqp_workspace`), whatever was planned before and whatever Ctrl-C does.
    """

    name = "baseline"

    def __init__(self, config: BaselineConfig | None = None) -> None:
        self.config = config if config is not None else BaselineConfig()
        self._solver = PiecewiseJerkSolver(self.config.qp)
        self._shapes = EdgeShapeCache()

    def stations(self, inp: PlanningInput, s0: float) -> FloatArray:
        """QP stations for this cycle, from the plan's start ``s0`` over the speed-scaled
        horizon."""
        qp = self.config.qp
        n = round(qp.horizon(inp.ego.speed) / qp.ds) + 1
        return s0 + qp.ds * np.arange(n)

    def plan(self, inp: PlanningInput) -> Plan:
        """Plan one cycle; infeasible situations give ``fallback`` / ``blocked`` plans."""
        if not isinstance(inp, PlanningInput):
            raise PlannerInputError(
                f"BaselinePlanner.plan expected a PlanningInput, got {type(inp).__name__}"
            )
        t0 = time.perf_counter()
        own_reference = inp.lanes.reference_l
        inp = goal_input(inp, self.config.goal)
        # no pass on the right of the goal's lane nor of the ego's own reference lane
        no_right_of = min(own_reference, inp.lanes.reference_l)
        begin = stitched_input(inp, self.config.stitching, self.config.qp.ds)
        inp, stitched = begin.inp, begin.start.stitched
        start = "from the previous plan" if stitched else "from the measured state"
        s = self.stations(inp, begin.start.s)
        previous = inp.previous.rough if stitched and inp.previous is not None else None
        dp = plan_dp_path(inp, self.config, float(s[-1] - s[0]), self._shapes, begin.start.s,
                          previous, right_pass_limit(inp, s, self.config, no_right_of))

        dp_l, dp_dl, _ = dp.profile(s)
        rough = RoughPath(s=s, l=dp_l)
        t1 = time.perf_counter()
        refused = dp.lattice.refused_below
        if not dp.collision_free:
            why = f"no collision-free DP path ({dp.collisions} points in collision)"
            return self._blocked(inp, s, why, dp_dl, rough, t0, t1)
        if refused is not None and bool(np.any(dp.lattice.samples[dp.choice] < refused)):
            why = "only DP paths passing right of the reference lane"
            return self._blocked(inp, s, why, dp_dl, rough, t0, t1)
        bounds = path_bounds(s, dp_l, inp, self.config)
        stitching = self.config.stitching
        band = consistency_band(inp.previous, begin.start, s, (bounds.lower, bounds.upper),
                                inp.ego, stitching)
        t2 = time.perf_counter()
        problem = self._problem(inp, bounds, dp_l)
        solution = self._solver.solve(
            problem if band is None else banded_problem(problem, band, stitching.consistency_band)
        )
        if band is not None and not solution.solved:  # the band made it infeasible: drop it
            retry = self._solver.solve(problem)
            solution = replace(retry, solves=solution.solves + retry.solves,
                               iterations=solution.iterations + retry.iterations)
        t3 = time.perf_counter()
        times = StageTimes(search=t1 - t0, corridor=t2 - t1, mpc=t3 - t2, total=t3 - t0)
        common = {
            "planner": self.name,
            "grid": None,
            "rough": rough,
            "corridor": bounds.corridor(),
            "times": times,
            "qp_solves": solution.solves,
            "qp_iterations": solution.iterations,
        }
        if not solution.solved:
            previous = resample_previous(inp.previous, s, self.config.fallback.min_cover)
            path = previous if previous is not None else keep_lane_path(s, inp, self.config)
            what = "previous plan shifted" if previous is not None else "keep lane"
            return Plan(
                status=PlanStatus.FALLBACK,
                message=f"piecewise-jerk QP not solved ({solution.status}); {what}",
                path=path,
                **common,
            )
        limit = self.config.ego.max_acceleration
        need = implied_lateral_acceleration(s - inp.ego.s, solution.ddl,
                                            inp.reference_curvature(s), inp.ego.speed, limit)
        if need > limit:
            why = (f"the QP path needs {need:.1f} m/s² of lateral acceleration even braking "
                   f"at {limit:g} m/s² from {inp.ego.speed:.1f} m/s (limit {limit:g})")
            return self._blocked(inp, s, why, dp_dl, rough, t0, t1)
        path = RefinedPath(s=s, l=solution.l, dl=solution.dl, ddl=solution.ddl, dddl=solution.dddl)
        return Plan(status=PlanStatus.OK, message=f"ok, planned {start}", path=path, **common)

    def _problem(self, inp: PlanningInput, bounds: PathBounds, dp_l: FloatArray) -> JerkProblem:
        ego = inp.ego
        geometry = self.config.ego
        return JerkProblem(
            lower=bounds.lower,
            upper=bounds.upper,
            reference=dp_l,
            end_l=float(dp_l[-1]),
            initial=(ego.l, ego.dl, ego.ddl),
            dl_bound=self.config.qp.dl_bound,
            ddl_bound=geometry.max_curvature,
            jerk_bound=geometry.max_jerk(ego.speed),
        )

    def _blocked(
        self,
        inp: PlanningInput,
        s: FloatArray,
        why: str,
        dp_dl: FloatArray,
        rough: RoughPath,
        t0: float,
        t1: float,
    ) -> Plan:
        """Keep lane and ask to stop before the first conflict of the keep-lane path (or, if
        that path happens to be clear, of the DP's least-colliding path) with a target ahead of
        the ego; targets from behind are left out (stopping cannot avoid them), and with no
        conflict ahead the stop point is ``stop_buffer`` before the horizon end."""
        path = keep_lane_path(s, inp, self.config)
        ahead = replace(inp, obstacles=tuple(o for o in inp.obstacles if o.s > inp.ego.s))
        conflict = first_conflict_s(s, path.l, path.dl, ahead, self.config)
        if conflict is None:
            conflict = first_conflict_s(s, rough.l, dp_dl, ahead, self.config)
        conflict = float(s[-1]) if conflict is None else conflict
        stop_s = max(inp.ego.s, conflict - self.config.fallback.stop_buffer)
        return Plan(
            planner=self.name,
            status=PlanStatus.BLOCKED,
            message=f"{why}; keep lane, stop before s = {stop_s:.1f} m",
            grid=None,
            rough=rough,
            corridor=None,
            path=path,
            times=StageTimes(search=t1 - t0, total=time.perf_counter() - t0),
            stop_request=True,
            stop_s=stop_s,
        )
