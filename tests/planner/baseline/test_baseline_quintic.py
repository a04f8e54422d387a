"""Quintic connections of the DP path: end conditions, coefficients, exact integrals."""

import numpy as np
import pytest
from scipy.integrate import quad

from planner.baseline.quintic import (
    evaluate,
    evaluate_each,
    quintic_coefficients,
    squared_derivative_integral,
)


def test_rest_to_rest_coefficients_by_hand():
    # l = D (10 τ³ - 15 τ⁴ + 6 τ⁵), τ = σ / L, D = 3.5 m, L = 40 m
    c = quintic_coefficients((0.0, 0.0, 0.0), (3.5, 0.0, 0.0), 40.0)
    expected = [0.0, 0.0, 0.0, 35.0 / 40**3, -52.5 / 40**4, 21.0 / 40**5]
    np.testing.assert_allclose(c, expected, rtol=1e-14, atol=0.0)
    assert c[3] == pytest.approx(5.46875e-4, rel=1e-14)


def test_end_conditions_met_for_a_batch_of_general_states():
    rng = np.random.default_rng(7)
    n = 50
    start = (rng.normal(0, 2, n), rng.normal(0, 0.1, n), rng.normal(0, 0.01, n))
    end = (rng.normal(0, 2, n), rng.normal(0, 0.1, n), rng.normal(0, 0.01, n))
    length = 37.5
    c = quintic_coefficients(start, end, length)
    assert c.shape == (n, 6)
    for order in range(3):
        at = evaluate(c, np.array([0.0, length]), order)
        np.testing.assert_allclose(at[:, 0], start[order], atol=1e-9, rtol=0)
        np.testing.assert_allclose(at[:, 1], end[order], atol=1e-9, rtol=0)


def test_evaluate_each_matches_evaluate_per_curve():
    c = quintic_coefficients((0.2, 0.05, -0.01), (np.array([1.0, -2.0, 3.0]), 0.0, 0.0), 20.0)
    sigma = np.array([3.0, 11.0, 19.5])
    for order in range(4):
        np.testing.assert_allclose(
            evaluate_each(c, sigma, order), np.diag(evaluate(c, sigma, order)), rtol=1e-13
        )


def test_squared_derivative_integrals_exact():
    d, L = 3.5, 40.0
    c = quintic_coefficients((0.0, 0.0, 0.0), (d, 0.0, 0.0), L)
    # ∫ l'² = 10/7 D²/L, ∫ l''² = 120/7 D²/L³, ∫ l'''² = 720 D²/L⁵ for the rest-to-rest quintic
    assert squared_derivative_integral(c, L, 1) == pytest.approx(10 / 7 * d**2 / L, rel=1e-12)
    assert squared_derivative_integral(c, L, 2) == pytest.approx(120 / 7 * d**2 / L**3, rel=1e-12)
    assert squared_derivative_integral(c, L, 3) == pytest.approx(720 * d**2 / L**5, rel=1e-12)
    general = quintic_coefficients((0.4, -0.08, 0.003), (-1.2, 0.02, -0.001), 25.0)
    for order in range(4):
        ref, _ = quad(lambda x, k=order: evaluate(general, np.array([x]), k)[0] ** 2, 0.0, 25.0)
        assert squared_derivative_integral(general, 25.0, order) == pytest.approx(ref, rel=1e-9)


def test_bad_length_rejected():
    with pytest.raises(ValueError, match="quintic length"):
        quintic_coefficients((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.0)
