"""Quintic polynomials l(σ) joining two lateral states (l, l', l'') over a length L.

The DP path connects the sampled points of consecutive levels with these curves (Apollo's
``QuinticPolynomialCurve1d``). Coefficients are in the power basis of the local station
σ = s - s_start, ``c[..., i]`` multiplying σ**i, and every function broadcasts over leading
axes so that all candidate edges of a level are handled at once.
"""

from __future__ import annotations

from math import factorial

import numpy as np
from numpy.typing import ArrayLike

from planner.records import FloatArray

DEGREE = 5
# factor i! / (i - k)! that the k-th derivative puts on the coefficient of σ**i, i = k..5
_GAINS = tuple(
    np.array([factorial(i) // factorial(i - k) for i in range(k, DEGREE + 1)], dtype=float)
    for k in range(DEGREE + 1)
)


def quintic_coefficients(
    start: tuple[ArrayLike, ArrayLike, ArrayLike],
    end: tuple[ArrayLike, ArrayLike, ArrayLike],
    length: float,
) -> FloatArray:
    """Coefficients (..., 6) of the quintic with l, l', l'' = ``start`` at σ = 0 and ``end`` at
    σ = ``length``. The arrays in ``start`` and ``end`` broadcast against each other.

    With c0 = l0, c1 = l0', c2 = l0''/2 the remaining three follow from the end conditions; for
    the residuals a = l1 - (c0 + c1 L + c2 L²), b = l1' - (c1 + 2 c2 L), c = l1'' - 2 c2:
    c3 = (20a - 8bL + cL²) / (2L³), c4 = (-30a + 14bL - 2cL²) / (2L⁴),
    c5 = (12a - 6bL + cL²) / (2L⁵).
    """
    if not (np.isfinite(length) and length > 0.0):
        raise ValueError(f"quintic length is {length!r}; expected a finite number > 0")
    l0, dl0, ddl0 = (np.asarray(x, dtype=float) for x in start)
    l1, dl1, ddl1 = (np.asarray(x, dtype=float) for x in end)
    shape = np.broadcast_shapes(l0.shape, dl0.shape, ddl0.shape, l1.shape, dl1.shape, ddl1.shape)
    L = float(length)
    c0 = np.broadcast_to(l0, shape)
    c1 = np.broadcast_to(dl0, shape)
    c2 = np.broadcast_to(0.5 * ddl0, shape)
    a = l1 - (c0 + c1 * L + c2 * L**2)
    b = dl1 - (c1 + 2.0 * c2 * L)
    c = ddl1 - 2.0 * c2
    c3 = (20.0 * a - 8.0 * b * L + c * L**2) / (2.0 * L**3)
    c4 = (-30.0 * a + 14.0 * b * L - 2.0 * c * L**2) / (2.0 * L**4)
    c5 = (12.0 * a - 6.0 * b * L + c * L**2) / (2.0 * L**5)
    return np.stack(np.broadcast_arrays(c0, c1, c2, c3, c4, c5), axis=-1)


def derivative_coefficients(coeffs: FloatArray, order: int) -> FloatArray:
    """Power-basis coefficients (..., 6 - order) of the ``order``-th derivative."""
    if not 0 <= order <= DEGREE:
        raise ValueError(f"derivative order is {order}; expected 0..{DEGREE}")
    return coeffs[..., order:] * _GAINS[order]


def evaluate(coeffs: FloatArray, sigma: ArrayLike, order: int = 0) -> FloatArray:
    """The ``order``-th derivative at local stations ``sigma`` (P,): result shape (..., P)."""
    d = derivative_coefficients(coeffs, order)
    sig = np.asarray(sigma, dtype=float)
    basis = sig[:, None] ** np.arange(d.shape[-1])  # (P, m)
    return d @ basis.T


def squared_derivative_integral(coeffs: FloatArray, length: float, order: int) -> FloatArray:
    """Exact ∫₀ᴸ (l⁽ᵒʳᵈᵉʳ⁾(σ))² dσ for every curve (shape of ``coeffs`` without its last axis).

    For derivative coefficients d: Σᵢⱼ dᵢ dⱼ L^(i+j+1) / (i+j+1).
    """
    d = derivative_coefficients(coeffs, order)
    k = np.arange(d.shape[-1])
    exponent = k[:, None] + k[None, :] + 1
    gram = float(length) ** exponent / exponent
    return np.einsum("...i,ij,...j->...", d, gram, d)


def evaluate_each(coeffs: FloatArray, sigma: ArrayLike, order: int = 0) -> FloatArray:
    """The ``order``-th derivative of curve p at its own local station: ``coeffs`` (P, 6) and
    ``sigma`` (P,) give (P,) values (one curve per point, as when sampling a chained path)."""
    d = derivative_coefficients(coeffs, order)
    sig = np.asarray(sigma, dtype=float)
    basis = sig[:, None] ** np.arange(d.shape[-1])
    return np.einsum("pi,pi->p", d, basis)
