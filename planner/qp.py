"""QP back ends for the condensed MPC: ``min 1/2 U'HU + f'U`` s.t. ``|U| <= u_max`` and
``lower - shift <= M U <= upper - shift``.

H, M and the input bound are fixed per MPC structure (set up once); each solve passes only
the vectors f, lower, upper and shift (the start state's part of the rows, ``Mx x_0``, which
the back end subtracts into its own bound arrays: a receding step makes no temporaries). Both
back ends return the same minimiser to solver accuracy.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import daqp
import numpy as np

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


class DaqpBackend:
    """DAQP (dense dual active set) with one workspace, set up once: H is factorised and M
    stored at construction (and again only after a failed solve), so a solve only updates f
    and the bounds. Simple bounds come
    first, then the rows of M. Every solve resets the sense flags to 0 (ordinary inactive
    inequalities), so it starts from an empty active set whatever was solved before: the
    result depends only on its own data, never on the previous solve."""

    def __init__(self, H: FloatArray, M: FloatArray, u_max: float) -> None:
        n = H.shape[0]
        self._n = n
        self._upper = np.empty(n + M.shape[0])
        self._lower = np.empty(n + M.shape[0])
        self._upper[:n] = u_max
        self._lower[:n] = -u_max
        self._upper[n:] = np.inf
        self._lower[n:] = -np.inf
        self._sense = np.zeros(n + M.shape[0], dtype=np.int32)
        self._row_upper, self._row_lower = self._upper[n:], self._lower[n:]  # views
        self._crossed = np.empty(M.shape[0], dtype=bool)
        self._H = np.ascontiguousarray(H, dtype=float)
        self._M = np.ascontiguousarray(M, dtype=float)
        self._model = self._set_up()

    def _set_up(self) -> daqp.Model:
        """A fresh workspace: factorises H and stores M (the expensive part of a DAQP solve)."""
        # set up with the rows unbounded: the bounds of the solve that failed may be crossed,
        # which DAQP's set-up would reject as an overdetermined initial active set
        self._upper[self._n :] = np.inf
        self._lower[self._n :] = -np.inf
        self._sense[:] = 0
        model = daqp.Model()
        flag, _ = model.setup(
            self._H, np.zeros(self._n), self._M, self._upper, self._lower, self._sense
        )
        if flag < 0:
            raise PlannerInputError(
                f"DAQP set-up failed (exit flag {flag}); expected a positive definite H"
            )
        return model

    def solve(self, f: FloatArray, lower: FloatArray, upper: FloatArray,
              shift: FloatArray) -> QpResult:
        """One DAQP solve (exit flag 1 = optimal, 2 = optimal but soft constraints violated).

        Crossed bounds (an empty corridor) are reported infeasible without calling DAQP.
        """
        np.subtract(upper, shift, out=self._row_upper)
        np.subtract(lower, shift, out=self._row_lower)
        # (count_nonzero and update's positional form: a third of ``any`` and of the
        # keyword call's overhead, which count at 20 solves a cycle)
        if np.count_nonzero(np.greater(self._row_lower, self._row_upper, out=self._crossed)):
            return QpResult(None, 0)
        self._model.update(None, f, None, self._upper, self._lower, self._sense)  # H, f, A, ...
        x, _, flag, info = self._model.solve()
        if flag == 1 and x is not None:
            return QpResult(x, info["iterations"])
        # an infeasible solve leaves state in the workspace that the next update does not
        # clear (the next solve would then differ from a solve from scratch): start anew
        self._model = self._set_up()
        return QpResult(None, info["iterations"])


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


def make_backend(name: str, H: FloatArray, M: FloatArray, u_max: float, eps: float) -> QpBackend:
    """The back end named in :class:`planner.config.MpcConfig` (``"daqp"`` or ``"osqp"``)."""
    if name == "daqp":
        return DaqpBackend(H, M, u_max)
    if name == "osqp":
        return OsqpBackend(H, M, u_max, eps)
    raise PlannerInputError(f"unknown QP solver {name!r}; expected 'daqp' or 'osqp'")
