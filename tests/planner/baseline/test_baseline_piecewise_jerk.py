"""Piecewise-jerk path QP: cost matrix, constraint rows, bounds and continuity of solutions."""

import numpy as np
import pytest

from planner.baseline.config import PiecewiseJerkConfig
from planner.baseline.piecewise_jerk import (
    JerkProblem,
    PiecewiseJerkSolver,
    constraint_matrix,
    hessian,
)

DS = 0.5


def _problem(n=201, lower=None, upper=None, reference=None, jerk=0.0072, initial=(0.0, 0.0, 0.0)):
    return JerkProblem(
        lower=np.full(n, -0.6) if lower is None else lower,
        upper=np.full(n, 4.1) if upper is None else upper,
        reference=np.zeros(n) if reference is None else reference,
        end_l=0.0 if reference is None else float(reference[-1]),
        initial=initial,
        dl_bound=2.0,
        ddl_bound=0.17,
        jerk_bound=jerk,
    )


def test_hessian_is_twice_the_cost():
    config = PiecewiseJerkConfig(end_dl_weight=3.0, end_ddl_weight=7.0)
    n = 4
    upper = hessian(n, config).toarray()
    full = upper + upper.T - np.diag(np.diag(upper))
    rng = np.random.default_rng(3)
    x = rng.normal(size=3 * n)
    l, dl, ddl = x[:n], x[n : 2 * n], x[2 * n :]
    cost = (
        1.0 * np.sum(l**2)
        + 20.0 * np.sum(dl**2)
        + 1000.0 * np.sum(ddl**2)
        + 50000.0 * np.sum((np.diff(ddl) / DS) ** 2)
        + 1000.0 * l[-1] ** 2
        + 3.0 * dl[-1] ** 2
        + 7.0 * ddl[-1] ** 2
    )
    assert 0.5 * x @ full @ x == pytest.approx(cost, rel=1e-12)


def test_constraint_rows_hold_for_exact_constant_jerk_integration():
    n = 6
    jerk = np.array([0.01, -0.02, 0.0, 0.005, 0.03])
    l, dl, ddl = [0.3], [0.1], [0.02]
    for j in jerk:  # exact integration of a constant third derivative over DS
        l.append(l[-1] + dl[-1] * DS + ddl[-1] * DS**2 / 2 + j * DS**3 / 6)
        dl.append(dl[-1] + ddl[-1] * DS + j * DS**2 / 2)
        ddl.append(ddl[-1] + j * DS)
    x = np.concatenate((l, dl, ddl))
    rows = constraint_matrix(n, DS) @ x
    np.testing.assert_allclose(rows[: 3 * n], x, rtol=0, atol=1e-15)
    np.testing.assert_allclose(rows[3 * n : 4 * n - 1], jerk * DS, atol=1e-15)
    np.testing.assert_allclose(rows[4 * n - 1 :], 0.0, atol=1e-15)


def _assert_feasible(problem, sol, tol=1e-6):
    n = len(problem.lower)
    assert sol.solved
    assert np.all(sol.l[1:] >= problem.lower[1:] - tol)
    assert np.all(sol.l[1:] <= problem.upper[1:] + tol)
    assert np.all(np.abs(sol.dl) <= problem.dl_bound + tol)
    assert np.all(np.abs(sol.ddl) <= problem.ddl_bound + tol)
    assert np.all(np.abs(np.diff(sol.ddl)) <= problem.jerk_bound * DS + tol)
    np.testing.assert_allclose(np.diff(sol.dl), 0.5 * DS * (sol.ddl[:-1] + sol.ddl[1:]), atol=tol)
    np.testing.assert_allclose(
        np.diff(sol.l),
        DS * sol.dl[:-1] + DS**2 / 3 * sol.ddl[:-1] + DS**2 / 6 * sol.ddl[1:],
        atol=tol,
    )
    np.testing.assert_allclose((sol.l[0], sol.dl[0], sol.ddl[0]), problem.initial, atol=tol)
    np.testing.assert_allclose(sol.dddl[:-1], np.diff(sol.ddl) / DS, atol=1e-12)
    assert len(sol.l) == n


def test_solution_meets_bounds_and_continuity_around_a_narrowing():
    n = 301
    lower = np.full(n, -0.6)
    lower[120:200] = 2.9  # an obstacle forces the path left between s = 60 and 100 m
    reference = np.where(np.arange(n) >= 100, 3.5, 0.0)
    problem = _problem(n, lower=lower, reference=reference, initial=(0.1, 0.01, -0.001))
    solver = PiecewiseJerkSolver(PiecewiseJerkConfig())
    sol = solver.solve(problem)
    _assert_feasible(problem, sol)
    assert sol.l[150] >= 2.9 - 1e-6
    # every solve starts cold at the set-up rho: the same problem gives the same bits after
    # another problem on the stored workspace, and on a fresh one
    solver.solve(_problem(n, reference=np.full(n, 3.5), initial=(0.5, 0.0, 0.0)))
    again = solver.solve(problem)
    fresh = PiecewiseJerkSolver(PiecewiseJerkConfig()).solve(problem)
    for other in (again, fresh):
        for name in ("l", "dl", "ddl", "dddl"):
            assert np.array_equal(getattr(other, name), getattr(sol, name)), name


def test_zero_reference_from_rest_stays_at_zero():
    sol = PiecewiseJerkSolver(PiecewiseJerkConfig()).solve(_problem())
    np.testing.assert_allclose(sol.l, 0.0, atol=1e-6)


def test_crossing_bounds_and_infeasible_jerk_are_reported_not_raised():
    solver = PiecewiseJerkSolver(PiecewiseJerkConfig())
    n = 101
    lower = np.full(n, -0.6)
    upper = np.full(n, 4.1)
    lower[50] = 4.5
    crossed = solver.solve(_problem(n, lower=lower, upper=upper))
    assert not crossed.solved and crossed.solves == 0
    assert crossed.status == "l bounds cross at station 50"
    lower = np.full(n, -0.6)
    lower[10:] = 3.0  # 3 m sideways within 5 m under a tiny jerk bound: impossible
    infeasible = solver.solve(_problem(n, lower=lower, upper=upper, jerk=1e-3))
    assert not infeasible.solved and infeasible.solves == 1
    assert "infeasible" in infeasible.status
