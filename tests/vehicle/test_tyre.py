"""Magic Formula tyre: stiffness, load-dependent peak, combined slip, slope."""

import math

import numpy as np
import pytest

from vehicle.params import BMW5
from vehicle.twotrack_equations import (
    TyreCoefficients,
    lateral_stiffness,
    tyre_coefficients,
    tyre_forces,
)

FZ0 = BMW5.nominal_load_front()


@pytest.fixture
def tyre() -> TyreCoefficients:
    return tyre_coefficients(BMW5.front_tyre, FZ0)


def test_cornering_stiffness_at_nominal_load_is_35_kn_per_rad(tyre):
    a = 1e-5
    ky = tyre_forces(tyre, 0.0, a, FZ0)[1] / a
    assert ky == pytest.approx(35000.0, rel=1e-4)  # 2 x 35 = 70 kN/rad per axle
    assert lateral_stiffness(tyre, FZ0) == pytest.approx(35000.0, rel=1e-12)


def test_lateral_peak_is_load_dependent(tyre):
    p = BMW5.front_tyre
    alphas = np.linspace(0.0, 0.5, 5001)
    for fz in (0.5 * FZ0, FZ0, 1.5 * FZ0):
        peak = max(tyre_forces(tyre, 0.0, float(a), fz)[1] for a in alphas)
        dfz = (fz - FZ0) / FZ0
        assert peak == pytest.approx((p.p_dy1 + p.p_dy2 * dfz) * fz, rel=1e-5)
    # friction coefficient falls with load (p_dy2 < 0)
    mu_low = max(tyre_forces(tyre, 0.0, float(a), 0.5 * FZ0)[1] for a in alphas) / (0.5 * FZ0)
    mu_high = max(tyre_forces(tyre, 0.0, float(a), 1.5 * FZ0)[1] for a in alphas) / (1.5 * FZ0)
    assert mu_low > mu_high


def test_longitudinal_peak_and_slope(tyre):
    p = BMW5.front_tyre
    kappas = np.linspace(0.0, 0.5, 5001)
    peak = max(tyre_forces(tyre, float(k), 0.0, FZ0)[0] for k in kappas)
    assert peak == pytest.approx(p.p_dx1 * FZ0, rel=1e-5)
    for k in (0.0, 0.02, 0.05):
        h = 1e-7
        up, down = tyre_forces(tyre, k + h, 0.0, FZ0)[0], tyre_forces(tyre, k - h, 0.0, FZ0)[0]
        numeric = (up - down) / (2 * h)
        assert tyre_forces(tyre, k, 0.0, FZ0)[2] == pytest.approx(numeric, rel=1e-5)
    assert tyre_forces(tyre, 0.0, 0.0, FZ0)[2] == pytest.approx(p.p_kx1 * FZ0, rel=1e-12)


def test_combined_slip_reduces_both_forces_and_stays_in_friction_ellipse(tyre):
    p = BMW5.front_tyre
    fx_pure, _, _ = tyre_forces(tyre, 0.1, 0.0, FZ0)
    _, fy_pure, _ = tyre_forces(tyre, 0.0, 0.08, FZ0)
    fx, fy, _ = tyre_forces(tyre, 0.1, 0.08, FZ0)
    assert 0.0 < fx < fx_pure
    assert 0.0 < fy < fy_pure
    for k in np.linspace(-0.3, 0.3, 13):
        for a in np.linspace(-0.3, 0.3, 13):
            fx, fy, _ = tyre_forces(tyre, float(k), float(a), FZ0)
            assert (fx / (p.p_dx1 * FZ0)) ** 2 + (fy / (p.p_dy1 * FZ0)) ** 2 <= 1.0 + 1e-9


def test_odd_symmetry_and_zero_load(tyre):
    fx, fy, _ = tyre_forces(tyre, 0.05, 0.03, FZ0)
    fxm, fym, _ = tyre_forces(tyre, -0.05, -0.03, FZ0)
    assert fxm == pytest.approx(-fx, rel=1e-12)
    assert fym == pytest.approx(-fy, rel=1e-12)
    assert tyre_forces(tyre, 0.05, 0.03, -10.0) == (0.0, 0.0, 0.0)


def test_bad_nominal_load_is_rejected():
    with pytest.raises(ValueError, match="fz0"):
        tyre_coefficients(BMW5.front_tyre, math.nan)
