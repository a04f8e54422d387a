"""The compiled regular steps of the receding horizon with the DAQP back end
(``planner/csrc/receding.c``, built with the other kernels by :mod:`planner.compiled`).

A planning cycle makes 20 receding solves. In Python each costs the DAQP calls (about 6 µs
of solver work) and as much again in NumPy and ctypes calls on arrays of 3 to 120 numbers;
the kernel runs the steps in one call. It keeps the results to the last bit:

* the matrix-vector products ``Mx x``, ``Fx x`` and ``A x`` are NumPy's own BLAS function
  (:func:`numpy_dgemv`: OpenBLAS computes them with fused multiply-adds in an order of its
  own, which plain C would not reproduce). The function is found among the libraries the
  process has loaded and accepted only if it gives ``ndarray.dot``'s bits on random
  products of every shape the kernel uses;
* DAQP is called as :class:`planner.qp.DaqpBackend` calls it, on the same workspace;
* the subtractions and the state update are the same operations in the same order.

Where the kernels cannot be built, DAQP's C API cannot be reached
(:func:`planner.daqp_workspace.make_workspace`), or NumPy's BLAS is not one this module
knows (``scipy_cblas_dgemv64_``, the ILP64 OpenBLAS of NumPy's wheels), :func:`make_kernel`
returns None and the steps run in Python: same results, slower.
"""

from __future__ import annotations

import ctypes
import functools
import warnings
from pathlib import Path
from typing import NamedTuple

import numpy as np

from planner import compiled
from planner.compiled import address
from planner.daqp_workspace import LIBRARY, DaqpWorkspace, ModelWorkspace
from planner.records import FloatArray

Matrices = tuple[FloatArray, FloatArray, FloatArray, FloatArray]  # A, B, Fx, Mx of the MPC
DONE, CROSSED, FAILED = 0, 1, 2  # why the kernel stopped (receding.c)
DGEMV_SYMBOL = "scipy_cblas_dgemv64_"
_ROW_MAJOR, _NO_TRANS = 101, 111
_i64, _ptr, _double = ctypes.c_int64, ctypes.c_void_p, ctypes.c_double
_DGEMV = ctypes.CFUNCTYPE(None, ctypes.c_int, ctypes.c_int, _i64, _i64, _double, _ptr, _i64,
                          _ptr, _i64, _double, _ptr, _i64)


class _Kernel(ctypes.Structure):
    """``receding_kernel`` of receding.c."""

    _fields_ = (("update", _ptr), ("solve", _ptr), ("dgemv", _ptr), ("work", _ptr),
                ("problem", _ptr), ("result", _ptr), ("f", _ptr), ("row_upper", _ptr),
                ("row_lower", _ptr), ("n", _i64), ("rows", _i64), ("A", _ptr), ("B", _ptr),
                ("Fx", _ptr), ("Mx", _ptr), ("shift", _ptr), ("next", _ptr))


class Steps(NamedTuple):
    """What a kernel call did: the first step not done (N when all are), the DAQP
    iterations of its solves, and why it stopped (:data:`DONE`, :data:`CROSSED`: that step's
    bounds cross, DAQP not called; :data:`FAILED`: its solve was not optimal, counted in
    ``iterations``)."""

    stop: int
    iterations: int
    why: int


def _loaded_libraries() -> list[str]:
    """Paths of the shared libraries mapped into this process (Linux)."""
    maps = Path("/proc/self/maps")
    if not maps.is_file():
        return []
    paths = {line.split(None, 5)[5].strip() for line in maps.read_text().splitlines()
             if line.count(" ") >= 5 and ".so" in line}
    return sorted(paths)


def dgemv_matches_numpy(address: int, shapes: tuple[tuple[int, int], ...],
                        cases: int = 8) -> bool:
    """Does the dgemv at ``address`` give ``ndarray.dot``'s bits for ``cases`` random
    row-major products of each shape (entries of mixed signs and magnitudes)? A product
    summed in another order or without fused multiply-adds differs in some of its rows
    almost surely in every case (the tests check one), so a few cases suffice: the check
    runs in the first planning cycle of every process (8 cases take about 1 ms, 64 about
    9 ms, besides OpenBLAS's own start-up at its first product, some 13 ms)."""
    dgemv = _DGEMV(address)
    rng = np.random.default_rng(20261220)
    for rows, cols in shapes:
        y = np.empty(rows)
        for _ in range(cases):
            a = rng.normal(size=(rows, cols)) * 10.0 ** rng.integers(-4, 5, size=(rows, cols))
            x = rng.normal(size=cols) * 10.0 ** rng.integers(-4, 5, size=cols)
            dgemv(_ROW_MAJOR, _NO_TRANS, rows, cols, 1.0, a.ctypes.data, cols, x.ctypes.data,
                  1, 0.0, y.ctypes.data, 1)
            if not np.array_equal(y, a.dot(x)):
                return False
    return True


@functools.cache
def numpy_dgemv(shapes: tuple[tuple[int, int], ...]) -> int | None:
    """Address of NumPy's ``cblas_dgemv`` (:data:`DGEMV_SYMBOL`), when it gives
    ``ndarray.dot``'s bits for matrices of these shapes; else None, after a warning."""
    for path in _loaded_libraries():
        if "openblas" not in Path(path).name:
            continue
        try:
            address = ctypes.cast(getattr(ctypes.CDLL(path), DGEMV_SYMBOL), _ptr).value
        except (OSError, AttributeError):
            continue
        if address and dgemv_matches_numpy(address, shapes):
            return address
    warnings.warn(f"NumPy's BLAS has no {DGEMV_SYMBOL} that gives ndarray.dot's bits; the "
                  "receding horizon runs in Python (same results, slower)", RuntimeWarning,
                  stacklevel=2)
    return None


def _plain(arrays: tuple[FloatArray, ...]) -> bool:
    """Are all ``arrays`` C-contiguous float64 (what the kernel reads without copies, and
    what NumPy passes to its BLAS as the kernel does)?"""
    return all(a.flags.c_contiguous and a.dtype == np.float64 for a in arrays)


class RecedingKernel:
    """The compiled steps for one condensed MPC (A, B, Fx, Mx) and one DAQP workspace whose
    rows are the rows of that MPC's M."""

    def __init__(self, lib: ctypes.CDLL, dgemv: int, workspace: DaqpWorkspace,
                 mats: Matrices) -> None:
        assert LIBRARY is not None  # a DaqpWorkspace exists only where it is loaded
        A, B, Fx, Mx = mats
        n, rows = Fx.shape[0], Mx.shape[0]
        self._held = (A, B, Fx, Mx, workspace)
        self._scratch = np.empty(rows + 3)
        self._out = np.zeros(2, dtype=np.int64)  # iterations, why
        simple = workspace.upper.size - rows
        row_upper = workspace.upper.ctypes.data + 8 * simple
        row_lower = workspace.lower.ctypes.data + 8 * simple
        functions = (ctypes.cast(LIBRARY.daqp_update_ldp, _ptr).value,
                     ctypes.cast(LIBRARY.daqp_solve, _ptr).value, dgemv)
        self._kernel = _Kernel(*functions, workspace.work_address,
                               ctypes.addressof(workspace.problem),
                               ctypes.addressof(workspace.result), workspace.f.ctypes.data,
                               row_upper, row_lower, n, rows, A.ctypes.data, B.ctypes.data,
                               Fx.ctypes.data, Mx.ctypes.data, self._scratch.ctypes.data,
                               self._scratch.ctypes.data + 8 * rows)
        self._ref = ctypes.byref(self._kernel)
        self._steps = lib.receding_steps
        self._out_iterations = self._out.ctypes.data
        self._out_why = self._out_iterations + 8

    def run(self, first: int, states: FloatArray, inputs: FloatArray, lower: FloatArray,
            upper: FloatArray, f_ref: FloatArray) -> Steps:
        """Steps ``first`` .. N - 1 while they are regular (receding.c): ``states`` (N + 1, 3)
        holds x_first and gets the next states, ``inputs`` (N,) the inputs; ``lower`` /
        ``upper`` (N, rows) the bounds before the shift, ``f_ref`` (N, N)."""
        arrays = (states, inputs, lower, upper, f_ref)
        if not _plain(arrays):
            raise ValueError("the receding kernel needs C-contiguous float64 arrays")
        stop = self._steps(self._ref, first, *map(address, arrays),
                           self._out_iterations, self._out_why)
        return Steps(stop, int(self._out[0]), int(self._out[1]))


def make_kernel(workspace: DaqpWorkspace | ModelWorkspace,
                mats: Matrices) -> RecedingKernel | None:
    """The kernel for ``mats`` = (A, B, Fx, Mx) on ``workspace``, or None where the kernels
    or NumPy's BLAS are not available (module docstring), or a matrix is not C-contiguous
    float64 (NumPy might then call its BLAS another way)."""
    if not isinstance(workspace, DaqpWorkspace):  # DAQP's C API not reachable
        return None
    if not _plain(mats):
        return None
    lib = compiled.library()
    dgemv = numpy_dgemv(tuple(m.shape for m in mats if m.ndim == 2)) if lib else None
    if lib is None or dgemv is None:
        return None
    return RecedingKernel(lib, dgemv, workspace, mats)
