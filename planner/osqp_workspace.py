"""One OSQP workspace whose every solve depends only on its data and the start it is given.

OSQP is set up once per problem structure and then only its vectors are updated, but it
keeps state from one solve to the next: the iterates it warm starts from and the step size
rho its adaptive rule last chose. A solve's result then depends on every solve before it on
that workspace, and on anything that cut one of them short. One thing does, whatever the
machine: OSQP's Ctrl-C support installs its own SIGINT handler for the duration of every
solve, in place of whatever the process had, even in a process that ignores SIGINT (a
sweep's Dask workers do), and a SIGINT that arrives then ends the solve with status
``interrupted``. A Ctrl-C in a sweep (sent to the whole process group) so turned the
baseline's QP of whichever cycle was solving into a fallback plan, in one run of the sweep,
and everything after it differed.

:class:`OsqpWorkspace` therefore starts every solve from a state it sets itself: rho back at
its set-up value (when the last solve moved it) and the iterates at the warm start passed in
(zero when none). A solve OSQP reports ``interrupted`` is handed back to the process, by
raising SIGINT again for the process's own handler (a ``KeyboardInterrupt`` in an
interactive run, nothing where SIGINT is ignored), and then solved again from the same
start, which gives exactly the result the uninterrupted solve gives. It is solved again as
often as it is interrupted: a process that ignores SIGINT has asked for SIGINT to change
nothing. (A SIGINT that lands after OSQP's last check of it, while it polishes, is still
swallowed: the result is whole, but the process does not learn of that Ctrl-C. OSQP's handler
is also process-global: two threads solving at once could leave it installed.)
"""

from __future__ import annotations

import signal
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any

import numpy as np
import osqp

from planner.records import FloatArray

if TYPE_CHECKING:
    import scipy.sparse as sp

_INTERRUPTED = osqp.SolverStatus.OSQP_SIGINT


class OsqpWorkspace:
    """``min 1/2 x'Px + q'x`` s.t. ``l <= Ax <= u``: P and A set up once, then
    :meth:`solve` with new q, l, u (module docstring). ``settings`` are OSQP's; ``rho`` is
    the step size every solve starts from."""

    def __init__(
        self, P: sp.csc_matrix, A: sp.csc_matrix, q: FloatArray, lower: FloatArray,
        upper: FloatArray, rho: float, **settings: Any,
    ) -> None:
        self._rho = rho
        self._rho_moved = False
        self._zeros = (np.zeros(P.shape[0]), np.zeros(A.shape[0]))
        self._solver = osqp.OSQP()
        self._solver.setup(P, q, A, lower, upper, rho=rho, warm_starting=True, verbose=False,
                           **settings)

    def solve(
        self, q: FloatArray, lower: FloatArray, upper: FloatArray,
        start: tuple[FloatArray, FloatArray] | None = None,
    ) -> SimpleNamespace:
        """OSQP's result for the new vectors, started from the primal / dual ``start``
        (zeros when None) at the set-up rho; never ``interrupted`` (module docstring)."""
        self._solver.update(q=q, l=lower, u=upper)
        x, y = start if start is not None else self._zeros
        while True:
            if self._rho_moved:
                self._solver.update_settings(rho=self._rho)
            self._solver.warm_start(x=x, y=y)
            result = self._solver.solve(raise_error=False)
            interrupted = result.info.status_val == _INTERRUPTED
            self._rho_moved = interrupted or result.info.rho_updates > 0
            if not interrupted:
                return result
            signal.raise_signal(signal.SIGINT)  # the Ctrl-C OSQP took, to its owner
