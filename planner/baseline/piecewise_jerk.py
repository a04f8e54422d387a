"""The piecewise-jerk path QP (Apollo ``PiecewiseJerkPathProblem``), solved with OSQP.

Variables x = (l_0..l_{N-1}, l'_0..l'_{N-1}, l''_0..l''_{N-1}) at stations Δs apart, with the
third derivative constant on each interval, l'''_k = (l''_{k+1} - l''_k) / Δs. Cost

    Σ w_l (l_k - r_k)² + w_l' l'_k² + w_l'' l''_k² + w_l''' Σ ((l''_{k+1} - l''_k) / Δs)²
      + w_end_l (l_{N-1} - l_end)² + w_end_l' l'_{N-1}² + w_end_l'' l''_{N-1}²

subject to the bounds lower_k <= l_k <= upper_k, |l'_k| <= l'_max, |l''_k| <= κ_max,
|l''_{k+1} - l''_k| <= j_max Δs, the exact integration of a constant jerk over each interval

    l'_{k+1} = l'_k + Δs/2 (l''_k + l''_{k+1})
    l_{k+1}  = l_k + Δs l'_k + Δs²/3 l''_k + Δs²/6 l''_{k+1}

and the initial state (l_0, l'_0, l''_0) = the ego's. P and A depend only on N (for fixed Δs
and weights), so one OSQP workspace is set up per N and every later solve only updates q, l
and u. Every solve starts cold, at the configured rho (:mod:`planner.osqp_workspace`), as
Apollo's, which sets OSQP up afresh each cycle: a plan depends on its own problem only, never
on the QPs solved before it.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, replace

import numpy as np
import osqp
from scipy import sparse

from planner.baseline.config import PiecewiseJerkConfig
from planner.osqp_workspace import OsqpWorkspace
from planner.records import FloatArray

# as Apollo, an inaccurate solution is still used
_ACCEPTED = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)


@dataclass(frozen=True, eq=False)
class JerkProblem:
    """One QP instance: bounds on l at N stations, the l reference, the end target and limits."""

    lower: FloatArray
    upper: FloatArray
    reference: FloatArray
    end_l: float
    initial: tuple[float, float, float]
    dl_bound: float
    ddl_bound: float
    jerk_bound: float


@dataclass(frozen=True, eq=False)
class JerkSolution:
    """QP result: the path (N,) arrays, whether it was solved, the OSQP status, the number of
    OSQP solves run (0 when the bounds already cross) and their iterations."""

    l: FloatArray
    dl: FloatArray
    ddl: FloatArray
    dddl: FloatArray
    solved: bool
    status: str
    solves: int
    iterations: int


def banded_problem(problem: JerkProblem, centre: FloatArray, half_width: float) -> JerkProblem:
    """``problem`` with l at stations 1..m also kept within ``half_width`` of ``centre``
    (m,), the previous plan's l there (:func:`planner.stitching.consistency_band`, which
    gives a band only where the previous plan is inside this problem's bounds)."""
    rows = slice(1, 1 + centre.size)
    lower, upper = problem.lower.copy(), problem.upper.copy()
    lower[rows] = np.maximum(lower[rows], centre - half_width)
    upper[rows] = np.minimum(upper[rows], centre + half_width)
    return replace(problem, lower=lower, upper=upper)


def _difference(n: int) -> sparse.csc_matrix:
    """(n-1, n) forward difference: row k is x_{k+1} - x_k."""
    return sparse.diags([-np.ones(n - 1), np.ones(n - 1)], [0, 1], shape=(n - 1, n), format="csc")


def _select(n: int, offset: int) -> sparse.csc_matrix:
    """(n-1, n) selector of x_{k+offset} for k = 0..n-2."""
    return sparse.eye(n - 1, n, k=offset, format="csc")


def hessian(n: int, config: PiecewiseJerkConfig) -> sparse.csc_matrix:
    """OSQP's P (upper triangle) for N = ``n`` stations: twice the cost's quadratic form."""
    end = np.zeros(n)
    end[-1] = 1.0
    d = _difference(n)
    h_l = sparse.diags(config.l_weight + config.end_l_weight * end)
    h_dl = sparse.diags(config.dl_weight + config.end_dl_weight * end)
    h_ddl = sparse.diags(config.ddl_weight + config.end_ddl_weight * end) + (
        config.dddl_weight / config.ds**2
    ) * (d.T @ d)
    return sparse.triu(2.0 * sparse.block_diag((h_l, h_dl, h_ddl)), format="csc")


def constraint_matrix(n: int, ds: float) -> sparse.csc_matrix:
    """A for N = ``n``: identity (bounds, initial state), jerk rows, l' and l continuity."""
    d = _difference(n)
    s0, s1 = _select(n, 0), _select(n, 1)
    zero = sparse.csc_matrix((n - 1, n))
    jerk = sparse.hstack((zero, zero, d))
    dl_cont = sparse.hstack((zero, d, -0.5 * ds * (s0 + s1)))
    l_cont = sparse.hstack((d, -ds * s0, -(ds**2 / 3.0) * s0 - (ds**2 / 6.0) * s1))
    return sparse.vstack((sparse.eye(3 * n), jerk, dl_cont, l_cont), format="csc")


class PiecewiseJerkSolver:
    """OSQP workspaces for the piecewise-jerk QP, one per problem size N (least recently used
    ones beyond ``cache_size`` dropped)."""

    def __init__(self, config: PiecewiseJerkConfig, cache_size: int = 4) -> None:
        if cache_size < 1:
            raise ValueError(f"cache_size is {cache_size}; expected >= 1")
        self.config = config
        self._cache_size = cache_size
        self._workspaces: OrderedDict[int, OsqpWorkspace] = OrderedDict()

    def _vectors(self, p: JerkProblem) -> tuple[FloatArray, FloatArray, FloatArray]:
        cfg = self.config
        n = len(p.lower)
        q = np.concatenate((-2.0 * cfg.l_weight * p.reference, np.zeros(2 * n)))
        q[n - 1] -= 2.0 * cfg.end_l_weight * p.end_l
        lo = np.concatenate((p.lower, np.full(n, -p.dl_bound), np.full(n, -p.ddl_bound)))
        hi = np.concatenate((p.upper, np.full(n, p.dl_bound), np.full(n, p.ddl_bound)))
        for row, value in zip((0, n, 2 * n), p.initial, strict=True):
            lo[row] = hi[row] = value
        jerk = np.full(n - 1, p.jerk_bound * cfg.ds)
        zeros = np.zeros(2 * (n - 1))
        return q, np.concatenate((lo, -jerk, zeros)), np.concatenate((hi, jerk, zeros))

    def _workspace(self, n: int, q: FloatArray, lo: FloatArray, hi: FloatArray) -> OsqpWorkspace:
        solver = self._workspaces.get(n)
        if solver is not None:
            self._workspaces.move_to_end(n)
            return solver
        cfg = self.config
        solver = OsqpWorkspace(
            hessian(n, cfg),
            constraint_matrix(n, cfg.ds),
            q,
            lo,
            hi,
            cfg.rho,
            polishing=cfg.polish,
            eps_abs=cfg.eps_abs,
            eps_rel=cfg.eps_rel,
            scaled_termination=cfg.scaled_termination,
            max_iter=cfg.max_iter,
        )
        self._workspaces[n] = solver
        if len(self._workspaces) > self._cache_size:
            self._workspaces.popitem(last=False)
        return solver

    def solve(self, problem: JerkProblem) -> JerkSolution:
        """Solve ``problem``; an unsolvable one comes back with ``solved=False``, never raises."""
        n = len(problem.lower)
        if n < 2:
            raise ValueError(f"piecewise-jerk problem has {n} stations; expected >= 2")
        q, lo, hi = self._vectors(problem)
        empty = np.zeros(n)
        bad = np.flatnonzero(lo > hi)
        if bad.size:
            status = f"l bounds cross at station {int(bad[0])}"
            return JerkSolution(empty, empty, empty, empty, False, status, 0, 0)
        result = self._workspace(n, q, lo, hi).solve(q, lo, hi)
        status = osqp.SolverStatus(result.info.status_val)
        if status not in _ACCEPTED:
            return JerkSolution(
                empty, empty, empty, empty, False, result.info.status, 1, int(result.info.iter)
            )
        x = result.x
        ddl = x[2 * n :]
        dddl = np.append(np.diff(ddl) / self.config.ds, 0.0)
        return JerkSolution(
            x[:n], x[n : 2 * n], ddl, dddl, True, result.info.status, 1, int(result.info.iter)
        )
