"""One DAQP workspace, reached through DAQP's C API.

DAQP's Python module (``daqp.Model``) wraps the same C functions this module calls,
``setup_daqp``, ``daqp_update_ldp`` and ``daqp_solve``, but at about 14 µs per update and
solve, against about 6-7 µs of solver work for the MPC's QPs, twenty times a planning cycle:
it converts every array it is given and returns a copy of the solution and a dict. The
extension module exports DAQP's C API (it is the C library, compiled in), so this module
calls it with :mod:`ctypes` on arrays it holds, and the compiled receding loop
(``planner/csrc/receding.c``) calls the same functions on the same workspace.

The structures below are DAQP's public ``DAQPProblem`` and ``DAQPResult`` of the pinned
version (:data:`DAQP_VERSION`, as ``pyproject.toml`` pins it); the workspace itself is opaque
here: a zeroed block larger than DAQP's ``DAQPWorkspace`` (328 bytes in 0.11.0), so that
``setup_daqp`` finds no settings and allocates its defaults, as ``daqp.Model.setup`` makes
it do. Calls are the ones ``daqp.Model`` makes (update mask f | bounds | sense), so a solve
gives the same minimiser, exit flag and iteration count to the last bit; the tests hold the
two side by side.

Where the C API cannot be reached (another daqp version, whose structures may differ, or a
platform whose extension modules export no C symbols), :func:`make_workspace` warns once
and returns a :class:`ModelWorkspace`, the same solves through ``daqp.Model``: same results,
slower, and no compiled receding steps.
"""

from __future__ import annotations

import ctypes
import functools
import importlib.metadata
import warnings
import weakref

import daqp
import numpy as np

from planner.records import FloatArray

DAQP_VERSION = "0.11.0"
WORKSPACE_BYTES = 4096  # > sizeof(DAQPWorkspace) of DAQP_VERSION (328 bytes)
UPDATE_F_BOUNDS_SENSE = 4 | 8 | 16  # DAQP_UPDATE_v | DAQP_UPDATE_d | DAQP_UPDATE_sense

_int, _ptr, _double = ctypes.c_int, ctypes.c_void_p, ctypes.c_double


class Problem(ctypes.Structure):
    """DAQP's ``DAQPProblem``: ``blower <= [I; A] x <= bupper``, the first ``ms`` rows simple
    bounds."""

    _fields_ = (("n", _int), ("m", _int), ("ms", _int), ("H", _ptr), ("f", _ptr), ("A", _ptr),
                ("bupper", _ptr), ("blower", _ptr), ("sense", _ptr), ("break_points", _ptr),
                ("nh", _int), ("problem_type", _int))


class Result(ctypes.Structure):
    """DAQP's ``DAQPResult`` (``x`` and ``lam`` point to arrays the caller holds)."""

    _fields_ = (("x", _ptr), ("lam", _ptr), ("fval", _double), ("soft_slack", _double),
                ("exitflag", _int), ("iter", _int), ("nodes", _int), ("solve_time", _double),
                ("setup_time", _double))


def _library() -> tuple[ctypes.CDLL | None, str]:
    """DAQP's C API in its extension module, declared; or None and why not."""
    installed = importlib.metadata.version("daqp")
    if installed != DAQP_VERSION:
        return None, (f"daqp {installed} is installed; its C structures are declared here "
                      f"for daqp {DAQP_VERSION}, which pyproject.toml pins")
    try:
        lib = ctypes.CDLL(daqp.__file__)
        lib.setup_daqp.argtypes = (ctypes.POINTER(Problem), _ptr, ctypes.POINTER(_double))
        lib.setup_daqp.restype = _int
        lib.daqp_update_ldp.argtypes = (_int, _ptr, ctypes.POINTER(Problem))
        lib.daqp_update_ldp.restype = _int
        lib.daqp_solve.argtypes = (ctypes.POINTER(Result), _ptr)
        lib.daqp_solve.restype = None
        for name in ("free_daqp_workspace", "free_daqp_ldp"):
            getattr(lib, name).argtypes = (_ptr,)
            getattr(lib, name).restype = None
    except (OSError, AttributeError) as exc:
        return None, f"DAQP's C API is not reachable in {daqp.__file__} ({exc})"
    return lib, ""


LIBRARY, UNAVAILABLE = _library()


def _release(work: ctypes.Array[ctypes.c_char], held: list[bool]) -> None:
    """Free what DAQP allocated in a workspace that was set up (``held[0]``)."""
    if held[0] and LIBRARY is not None:
        LIBRARY.free_daqp_workspace(ctypes.addressof(work))
        LIBRARY.free_daqp_ldp(ctypes.addressof(work))
        held[0] = False


class _Arrays:
    """What both workspaces hold: H and A, and the arrays the caller fills before a solve
    (``f``, ``upper``, ``lower``) or reads after it (``x``); the sense flags, all 0."""

    def __init__(self, H: FloatArray, A: FloatArray, upper: FloatArray,
                 lower: FloatArray) -> None:
        self.H = np.ascontiguousarray(H, dtype=float)
        self.A = np.ascontiguousarray(A, dtype=float)
        self.f = np.zeros(H.shape[0])
        self.upper, self.lower = upper, lower
        self.sense = np.zeros(upper.size, dtype=np.intc)
        self.x = np.zeros(H.shape[0])


class DaqpWorkspace(_Arrays):
    """A DAQP workspace for ``min 1/2 x'Hx + f'x`` s.t. ``lower <= [I; A] x <= upper`` (the
    first ``n`` entries of the bounds simple bounds), with every constraint an ordinary
    inequality (sense 0).

    The workspace reads ``f``, ``upper`` and ``lower`` from the arrays :attr:`f`,
    :attr:`upper` and :attr:`lower`, which the caller fills before :meth:`solve`; the
    minimiser is written to :attr:`x`.
    """

    def __init__(self, H: FloatArray, A: FloatArray, upper: FloatArray,
                 lower: FloatArray) -> None:
        super().__init__(H, A, upper, lower)
        n, m = self.H.shape[0], upper.size
        self.lam = np.zeros(m)
        self.problem = Problem(n, m, m - self.A.shape[0], self.H.ctypes.data, self.f.ctypes.data,
                               self.A.ctypes.data, upper.ctypes.data, lower.ctypes.data,
                               self.sense.ctypes.data, None, 0, 0)
        self.result = Result(self.x.ctypes.data, self.lam.ctypes.data)
        self.work = ctypes.create_string_buffer(WORKSPACE_BYTES)
        self.work_address = ctypes.addressof(self.work)
        self._held = [False]
        weakref.finalize(self, _release, self.work, self._held)
        self._problem_ref = ctypes.byref(self.problem)
        self._result_ref = ctypes.byref(self.result)

    def set_up(self) -> int:
        """Factorise H and store A, from a fresh workspace (DAQP's exit flag, < 0 on
        failure). The bounds in :attr:`upper` / :attr:`lower` must not cross."""
        _release(self.work, self._held)
        ctypes.memset(self.work, 0, WORKSPACE_BYTES)
        self.f[:] = 0.0
        self.sense[:] = 0
        flag = LIBRARY.setup_daqp(self._problem_ref, self.work_address, ctypes.byref(_double()))
        self._held[0] = flag >= 0  # a failed set-up frees what it allocated itself
        return flag

    def solve(self) -> tuple[int, int]:
        """Solve with the current f and bounds, from an empty active set: (exit flag,
        iterations); the minimiser is in :attr:`x`."""
        LIBRARY.daqp_update_ldp(UPDATE_F_BOUNDS_SENSE, self.work_address, self._problem_ref)
        LIBRARY.daqp_solve(self._result_ref, self.work_address)
        return self.result.exitflag, self.result.iter


class ModelWorkspace(_Arrays):
    """:class:`DaqpWorkspace`'s solves through DAQP's Python module (``daqp.Model``), where
    the C API cannot be reached: the same arrays, set-up and solves."""

    def __init__(self, H: FloatArray, A: FloatArray, upper: FloatArray,
                 lower: FloatArray) -> None:
        super().__init__(H, A, upper, lower)
        self._model = daqp.Model()

    def set_up(self) -> int:
        """:meth:`DaqpWorkspace.set_up`."""
        self.f[:] = 0.0
        self.sense[:] = 0
        self._model = daqp.Model()
        flag, _ = self._model.setup(self.H, self.f, self.A, self.upper, self.lower, self.sense)
        return int(flag)

    def solve(self) -> tuple[int, int]:
        """:meth:`DaqpWorkspace.solve`."""
        self._model.update(None, self.f, None, self.upper, self.lower, self.sense)
        x, _, flag, info = self._model.solve()
        self.x[:] = x
        return int(flag), int(info["iterations"])


def make_workspace(H: FloatArray, A: FloatArray, upper: FloatArray,
                   lower: FloatArray) -> DaqpWorkspace | ModelWorkspace:
    """A :class:`DaqpWorkspace`, or where DAQP's C API cannot be reached a
    :class:`ModelWorkspace` (after a warning: same results, slower)."""
    if LIBRARY is not None:
        return DaqpWorkspace(H, A, upper, lower)
    _warn_unavailable()
    return ModelWorkspace(H, A, upper, lower)


@functools.cache
def _warn_unavailable() -> None:
    warnings.warn(f"{UNAVAILABLE}: solving through daqp.Model (same results, slower)",
                  RuntimeWarning, stacklevel=3)
