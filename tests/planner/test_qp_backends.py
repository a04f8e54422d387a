"""The QP back ends recover from infeasible solves: later solves equal solves from scratch."""

from __future__ import annotations

import numpy as np
import pytest

from planner.config import EgoGeometry, MpcConfig
from planner.mpc import condense
from planner.qp import DaqpBackend, OsqpBackend

MPC = condense(MpcConfig(), EgoGeometry(), 5.0)
ROWS = MPC.M.shape[0]
NO_SHIFT = np.zeros(ROWS)


def _feasible_vectors(seed: int):
    rng = np.random.default_rng(seed)
    f = rng.normal(scale=10.0, size=MPC.H.shape[0])
    lower = np.full(ROWS, -rng.uniform(0.5, 2.0))
    upper = np.full(ROWS, rng.uniform(0.5, 2.0))
    return f, lower, upper


@pytest.mark.parametrize("make", [
    lambda: DaqpBackend(MPC.H, MPC.M, 0.05),
    lambda: OsqpBackend(MPC.H, MPC.M, 0.05, 1e-9),
], ids=["daqp", "osqp"])
def test_crossed_and_infeasible_bounds_then_a_normal_solve(make):
    backend = make()
    f, lower, upper = _feasible_vectors(1)
    # lower > upper on every row: an empty corridor
    crossed = backend.solve(f, upper, lower, NO_SHIFT)
    assert crossed.x is None
    # rows that need |M U| >= 1e3 cannot be met with |u| <= 0.05: infeasible, not crossed
    impossible = backend.solve(f, np.full(ROWS, 1e3), np.full(ROWS, 2e3), NO_SHIFT)
    assert impossible.x is None
    after = backend.solve(f, lower, upper, NO_SHIFT)
    fresh = make().solve(f, lower, upper, NO_SHIFT)
    assert after.x is not None and fresh.x is not None
    np.testing.assert_allclose(after.x, fresh.x, atol=1e-7)
    # and the solution is a real minimiser: inside the bounds
    assert np.all(np.abs(after.x) <= 0.05 + 1e-7)
    rows = MPC.M @ after.x
    assert np.all(rows >= lower - 1e-7) and np.all(rows <= upper + 1e-7)


def test_daqp_and_osqp_agree_on_random_feasible_problems():
    daqp_backend = DaqpBackend(MPC.H, MPC.M, 0.05)
    osqp_backend = OsqpBackend(MPC.H, MPC.M, 0.05, 1e-9)
    for seed in range(5):
        f, lower, upper = _feasible_vectors(seed)
        a = daqp_backend.solve(f, lower, upper, NO_SHIFT)
        b = osqp_backend.solve(f, lower, upper, NO_SHIFT)
        assert a.x is not None and b.x is not None
        np.testing.assert_allclose(a.x, b.x, atol=1e-5)


@pytest.mark.parametrize("make", [
    lambda: DaqpBackend(MPC.H, MPC.M, 0.05),
    lambda: OsqpBackend(MPC.H, MPC.M, 0.05, 1e-9),
], ids=["daqp", "osqp"])
def test_the_shift_is_subtracted_from_both_bounds(make):
    """A solve with the start state's row shift is the solve of the shifted bounds, to the
    last bit, and crossed shifted bounds are reported infeasible."""
    f, lower, upper = _feasible_vectors(3)
    shift = MPC.Mx @ np.array([0.3, -0.01, 2e-4])
    a = make().solve(f, lower + shift, upper + shift, shift)
    b = make().solve(f, (lower + shift) - shift, (upper + shift) - shift, NO_SHIFT)
    assert a.x is not None and np.array_equal(a.x, b.x)
    assert make().solve(f, upper + shift, lower + shift, shift).x is None
