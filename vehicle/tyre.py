"""Pacejka Magic Formula tyre (PAC2002 form without shifts and camber) with combined slip.

Pure slip (Pacejka, "Tyre and Vehicle Dynamics", eqs. 4.E1-4.E30 simplified):

    F = D sin(C atan(B s - E (B s - atan(B s))))

with a load-dependent peak ``D = mu_scale (pD1 + pD2 dfz) Fz``, ``dfz = (Fz - Fz0) / Fz0``;
lateral stiffness ``Ky(Fz) = Ky0 sin(2 atan(Fz / (p_ky2 Fz0))) / sin(2 atan(1 / p_ky2))``
(PAC2002 shape, normalised so that ``Ky(Fz0) = Ky0``), longitudinal slip stiffness
``Kx = p_kx1 Fz``, and ``B = K / (C D)``.

Combined slip uses the PAC2002 cosine weighting functions (their eqs. 4.E50 / 4.E58 without
shifts): ``Fx = Gxa Fx0`` with ``Gxa = cos(r_cx1 atan(Bxa alpha))``,
``Bxa = r_bx1 cos(atan(r_bx2 kappa))``, and ``Fy = Gyk Fy0`` with
``Gyk = cos(r_cy1 atan(Byk kappa))``, ``Byk = r_by1 cos(atan(r_by2 alpha))``.

Written with the math module on plain floats: it is called four times per 1 ms substep.
"""

from __future__ import annotations

import math

from vehicle.params import TyreParams

_atan = math.atan
_sin = math.sin
_cos = math.cos
_sqrt = math.sqrt


class MagicFormulaTyre:
    """One tyre of given coefficients and nominal load ``fz0`` [N]."""

    __slots__ = (
        "_ky_norm",
        "cx",
        "cy",
        "dx1",
        "dx2",
        "dy1",
        "dy2",
        "ex",
        "ey",
        "fz0",
        "kx1",
        "ky0",
        "ky2",
        "mu",
        "rbx1",
        "rbx2",
        "rby1",
        "rby2",
        "rcx1",
        "rcy1",
    )

    def __init__(self, p: TyreParams, fz0: float) -> None:
        if not fz0 > 0.0:
            raise ValueError(f"tyre nominal load fz0 is {fz0!r}; expected > 0 N")
        self.fz0 = fz0
        self.ky0 = p.cornering_stiffness
        self.ky2 = p.p_ky2
        self._ky_norm = p.cornering_stiffness / _sin(2.0 * _atan(1.0 / p.p_ky2))
        self.cy, self.dy1, self.dy2, self.ey = p.p_cy1, p.p_dy1, p.p_dy2, p.p_ey1
        self.cx, self.dx1, self.dx2, self.ex = p.p_cx1, p.p_dx1, p.p_dx2, p.p_ex1
        self.kx1 = p.p_kx1
        self.rbx1, self.rbx2, self.rcx1 = p.r_bx1, p.r_bx2, p.r_cx1
        self.rby1, self.rby2, self.rcy1 = p.r_by1, p.r_by2, p.r_cy1
        self.mu = p.mu_scale

    def lateral_stiffness(self, fz: float) -> float:
        """Cornering stiffness dFy/dalpha at zero slip [N/rad] for load ``fz`` [N]."""
        return self._ky_norm * _sin(2.0 * _atan(fz / (self.ky2 * self.fz0)))

    def forces(self, kappa: float, alpha: float, fz: float) -> tuple[float, float, float]:
        """Combined-slip forces for longitudinal slip ``kappa`` [-], slip angle ``alpha``
        [rad] (positive alpha gives positive Fy) and load ``fz`` [N].

        Returns ``(fx, fy, dfx_dkappa)`` [N, N, N]: the last is the slope of ``fx`` with
        respect to ``kappa`` (clamped at >= 0), used by the semi-implicit wheel update.
        """
        if fz <= 0.0:
            return 0.0, 0.0, 0.0
        dfz = (fz - self.fz0) / self.fz0
        # pure longitudinal slip
        cx = self.cx
        dx = self.mu * (self.dx1 + self.dx2 * dfz) * fz
        bx = self.kx1 * fz / (cx * dx)
        bk = bx * kappa
        phx = bk - self.ex * (bk - _atan(bk))
        thx = cx * _atan(phx)
        fx0 = dx * _sin(thx)
        dphx = bx - self.ex * (bx - bx / (1.0 + bk * bk))
        dfx0 = dx * _cos(thx) * cx / (1.0 + phx * phx) * dphx
        # pure lateral slip
        cy = self.cy
        dy = self.mu * (self.dy1 + self.dy2 * dfz) * fz
        ky = self._ky_norm * _sin(2.0 * _atan(fz / (self.ky2 * self.fz0)))
        by = ky / (cy * dy)
        ba = by * alpha
        fy0 = dy * _sin(cy * _atan(ba - self.ey * (ba - _atan(ba))))
        # combined slip: cosine weighting, cos(atan(x)) = 1 / sqrt(1 + x^2)
        bxa = self.rbx1 / _sqrt(1.0 + (self.rbx2 * kappa) ** 2)
        gxa = _cos(self.rcx1 * _atan(bxa * alpha))
        byk = self.rby1 / _sqrt(1.0 + (self.rby2 * alpha) ** 2)
        gyk = _cos(self.rcy1 * _atan(byk * kappa))
        slope = gxa * dfx0
        return gxa * fx0, gyk * fy0, slope if slope > 0.0 else 0.0
