"""QP back ends for the condensed MPC: ``min 1/2 U'HU + f'U`` s.t. ``|U| <= u_max`` and
``lower - shift <= M U <= upper - shift``.

H, M and the input bound are fixed per MPC structure (set up once); each solve passes only
the vectors f, lower, upper and shift (the start state's part of the rows, ``Mx x_0``, which
the back end subtracts into its own bound arrays: a receding step makes no temporaries). Both
back ends return the same minimiser to solver accuracy.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np

from planner.daqp_workspace import make_workspace
from planner.receding_kernel import Matrices, RecedingKernel, make_kernel
from planner.records import FloatArray, PlannerInputError

_OSQP_RHO = 0.1  # OSQP's default step size, where every solve starts


class QpResult(NamedTuple):
    """Minimiser (None when the solver failed or the problem is infeasible) and iterations.
    (A named tuple: one is made per receding step, and it is cheaper to make than a frozen
    dataclass.)"""

    x: FloatArray | None
    iterations: int


class QpBackend(Protocol):
    """A QP solver prepared for one structure (H, M, u_max)."""

    def solve(self, f: FloatArray, lower: FloatArray, upper: FloatArray,
              shift: FloatArray) -> QpResult:
        """Solve with new linear term and row bounds ``lower - shift``, ``upper - shift``."""
        ...

    def kernel(self, mats: Matrices) -> RecedingKernel | None:
        """The compiled receding steps (:mod:`planner.receding_kernel`) for the condensed
        MPC's (A, B, Fx, Mx) on this back end, or None (the steps run in Python)."""
        ...

    def set_up(self) -> None:
        """Start from a fresh solver state (after a failed solve in a kernel)."""
        ...


class DaqpBackend:
    """DAQP (dense dual active set) with one workspace, set up once: H is factorised and M
    stored at construction (and again only after a failed solve), so a solve only updates f
    and the bounds (:func:`planner.daqp_workspace.make_workspace`). Simple bounds come
    first, then the rows of M. Every solve resets the sense flags to 0 (ordinary inactive
    inequalities), so it starts from an empty active set whatever was solved before: the
    result depends only on its own data, never on the previous solve."""

    def __init__(self, H: FloatArray, M: FloatArray, u_max: float) -> None:
        n = H.shape[0]
        self._n = n
        upper, lower = np.empty(n + M.shape[0]), np.empty(n + M.shape[0])
        upper[:n], lower[:n] = u_max, -u_max
        self.workspace = make_workspace(H, M, upper, lower)
        self._row_upper, self._row_lower = upper[n:], lower[n:]  # views
        self._crossed = np.empty(M.shape[0], dtype=bool)
        self._kernel: tuple[FloatArray, RecedingKernel | None] | None = None
        self.set_up()

    def set_up(self) -> None:
        """A fresh workspace: factorises H and stores M (the expensive part of a DAQP
        solve); after a failed solve, whose state the next update would not clear."""
        # set up with the rows unbounded: the bounds of the solve that failed may be crossed,
        # which DAQP's set-up would reject as an overdetermined initial active set
        self._row_upper[:] = np.inf
        self._row_lower[:] = -np.inf
        flag = self.workspace.set_up()
        if flag < 0:
            raise PlannerInputError(
                f"DAQP set-up failed (exit flag {flag}); expected a positive definite H"
            )

    def solve(self, f: FloatArray, lower: FloatArray, upper: FloatArray,
              shift: FloatArray) -> QpResult:
        """One DAQP solve (exit flag 1 = optimal, 2 = optimal but soft constraints violated).

        Crossed bounds (an empty corridor) are reported infeasible without calling DAQP.
        """
        np.subtract(upper, shift, out=self._row_upper)
        np.subtract(lower, shift, out=self._row_lower)
        if np.count_nonzero(np.greater(self._row_lower, self._row_upper, out=self._crossed)):
            return QpResult(None, 0)
        workspace = self.workspace
        workspace.f[:] = f
        flag, iterations = workspace.solve()
        if flag == 1:
            return QpResult(workspace.x.copy(), iterations)
        self.set_up()
        return QpResult(None, iterations)

    def kernel(self, mats: Matrices) -> RecedingKernel | None:
        """The compiled steps on this workspace, made on first use for these matrices (the
        planner keeps one back end per condensed MPC)."""
        if self._kernel is None or self._kernel[0] is not mats[3]:
            self._kernel = (mats[3], make_kernel(self.workspace, mats))
        return self._kernel[1]


class OsqpBackend:
    """OSQP, set up once; each solve updates q, l, u and starts from the last solution this
    back end accepted, at the set-up rho (:class:`planner.osqp_workspace.OsqpWorkspace`).

    The condensed MPC Hessian is badly conditioned (about 5e7: early inputs act through the
    triple integrator for the whole horizon), which slows ADMM to thousands of iterations.
    OSQP therefore works in whitened variables ``z = L' U`` with ``H = L L'`` (Cholesky):
    the cost becomes ``1/2 z'z + (L^-1 f)' z`` and every row, the input bounds included, is
    expressed through ``U = L'^-1 z``. The minimiser is the same; convergence takes tens of
    iterations.
    """

    def __init__(self, H: FloatArray, M: FloatArray, u_max: float, eps: float) -> None:
        # OSQP (with jinja2) and SciPy's sparse matrices load only when this back end is used
        import scipy.sparse as sp

        from planner.osqp_workspace import OsqpWorkspace

        n = H.shape[0]
        self._n = n
        self._lower = np.full(n + M.shape[0], -np.inf)
        self._upper = np.full(n + M.shape[0], np.inf)
        self._lower[:n] = -u_max
        self._upper[:n] = u_max
        self._l_inv = np.linalg.inv(np.linalg.cholesky(H))
        self._unwhiten = np.ascontiguousarray(self._l_inv.T)
        A = sp.csc_matrix(np.vstack([self._unwhiten, M @ self._unwhiten]))
        self._workspace = OsqpWorkspace(
            sp.identity(n, format="csc"),
            A,
            np.zeros(n),
            self._lower.copy(),
            self._upper.copy(),
            _OSQP_RHO,
            eps_abs=eps,
            eps_rel=eps,
            polishing=False,
            max_iter=20000,
        )
        self._start: tuple[FloatArray, FloatArray] | None = None

    def solve(self, f: FloatArray, lower: FloatArray, upper: FloatArray,
              shift: FloatArray) -> QpResult:
        """One OSQP solve; anything but status ``solved`` counts as a failure.

        Crossed bounds (an empty corridor) are reported infeasible without calling OSQP, whose
        update would reject them and keep the previous data.
        """
        np.subtract(lower, shift, out=self._lower[self._n :])
        np.subtract(upper, shift, out=self._upper[self._n :])
        if np.any(self._lower[self._n :] > self._upper[self._n :]):
            return QpResult(x=None, iterations=0)
        result = self._workspace.solve(self._l_inv @ f, self._lower, self._upper, self._start)
        ok = result.info.status == "solved"
        if ok:
            self._start = (result.x, result.y)
        return QpResult(
            x=self._unwhiten @ result.x if ok else None, iterations=int(result.info.iter)
        )

    def kernel(self, mats: Matrices) -> None:
        """No compiled steps: the receding horizon calls :meth:`solve` step by step."""
        return None

    def set_up(self) -> None:
        """Nothing to reset: a failed OSQP solve leaves the accepted start as it was."""


def make_backend(name: str, H: FloatArray, M: FloatArray, u_max: float, eps: float) -> QpBackend:
    """The back end named in :class:`planner.config.MpcConfig` (``"daqp"`` or ``"osqp"``)."""
    if name == "daqp":
        return DaqpBackend(H, M, u_max)
    if name == "osqp":
        return OsqpBackend(H, M, u_max, eps)
    raise PlannerInputError(f"unknown QP solver {name!r}; expected 'daqp' or 'osqp'")
