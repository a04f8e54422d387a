"""The planner's compiled kernels: C sources in ``planner/csrc``, built with gcc on first use
and loaded with :mod:`ctypes`.

Why C and not Numba (which the Python vehicle uses): every run imports the planner, and
``testbench run`` must start within 0.5 s; Numba's import alone takes about 0.4 s and its
cached compilation another few tenths, while loading this library takes about a millisecond
(built once per source version, about 0.5 s). Each kernel is the compiled form of a NumPy
function kept beside it (its docstring names it), doing the same floating-point operations in
the same order: the flags below leave out fast-math and floating-point contraction (no fused
multiply-add), so both give the same bits, which the tests check. The kernels:

* ``layered_search.c``: the rough path's search (:func:`planner.dijkstra.search_layered`);
* ``grid.c``: the grid's boxes and occupancy (:class:`planner.occupancy.GridBoxes`);
* ``corridor.c``: the corridor's lane span, rate limit and obstacle cuts
  (:mod:`planner.corridor`); ``boxes.h`` holds what the two share;
* ``receding.c``: the receding horizon's regular steps (:mod:`planner.receding_kernel`),
  which calls two libraries the process has loaded, through pointers it is given: NumPy's
  own BLAS for the matrix-vector products (the bits of ``ndarray.dot``, which uses fused
  multiply-adds) and DAQP's C API (:mod:`planner.daqp_workspace`);
* ``resample.c``: the refined path resampled for the driver
  (:func:`testbench.tracked_path.resampled_frenet`), which the closed loop does every
  planning cycle;
* ``tracked.c``: the driver's queries of that path
  (:meth:`testbench.tracked_path.TrackedPath.preview`), every controller step;
* ``road.c``: the ego's station, offset and reference pose (:meth:`testbench.road.Road.locate`),
  every controller step.

Where the library cannot be built (no gcc, not Linux), :func:`library` warns once and returns
None, and the callers use the NumPy form: same results, slower.

The library goes to ``$TESTBENCH_KERNEL_DIR`` if set, else the user cache folder
(``$XDG_CACHE_HOME`` or ``~/.cache``, then ``frenet-mpc-testbench/kernels``); its name holds a
hash of the sources and flags, so a changed source gets a library of its own, and parallel
processes never see half a file (each compiles to a file of its own and renames it into
place).
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

SOURCE_DIR = Path(__file__).parent / "csrc"
CFLAGS = ("-shared", "-fPIC", "-O2", "-std=c99", "-ffp-contract=off", "-fno-fast-math",
          "-Wall", "-Wextra", "-Werror")


class KernelBuildError(RuntimeError):
    """Compiling the kernels failed; the message holds the command and the compiler's
    output."""


def kernel_dir() -> Path:
    """Where the built library goes (module docstring)."""
    env = os.environ.get("TESTBENCH_KERNEL_DIR")
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return Path(env) if env else cache / "frenet-mpc-testbench" / "kernels"


def _sources() -> dict[str, bytes]:
    """The C sources and the headers they share."""
    return {p.name: p.read_bytes() for p in sorted([*SOURCE_DIR.glob("*.c"),
                                                   *SOURCE_DIR.glob("*.h")])}


def library_path(sources: dict[str, bytes]) -> Path:
    """The library's file for these sources and :data:`CFLAGS`."""
    digest = hashlib.sha256("\0".join(CFLAGS).encode())
    for name, text in sources.items():
        digest.update(name.encode() + b"\0" + text + b"\0")
    return kernel_dir() / f"planner_kernels-{digest.hexdigest()[:16]}.so"


def build(sources: dict[str, bytes], target: Path) -> Path:
    """Compile ``sources`` into the shared library ``target`` (atomically replaced)."""
    if not sys.platform.startswith("linux"):
        raise KernelBuildError(f"the kernels are built on Linux only; this is {sys.platform}")
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="planner-kernels-") as tmp_name:
        tmp = Path(tmp_name)
        files = []
        for name, text in sources.items():
            (tmp / name).write_bytes(text)
            if name.endswith(".c"):
                files.append(str(tmp / name))
        built = tmp / target.name
        command = [shutil.which("gcc") or "gcc", *CFLAGS, *files, "-o", str(built), "-lm"]
        try:
            result = subprocess.run(command, capture_output=True, text=True, check=False)
        except OSError as exc:
            raise KernelBuildError(f"cannot run {command[0]}: {exc}") from exc
        if result.returncode != 0:
            raise KernelBuildError(f"compiling the planner kernels failed (exit "
                                   f"{result.returncode}).\ncommand: {' '.join(command)}\n"
                                   f"compiler output:\n{result.stderr}")
        staged = target.with_name(f".{target.name}.{os.getpid()}.tmp")
        shutil.copyfile(built, staged)
        os.replace(staged, target)
    return target


def address(array: np.ndarray) -> int:
    """The address of a C-contiguous array's data, for a kernel's pointer argument: through
    the buffer protocol (about a third of the cost of ``ndarray.ctypes.data``, which counts
    at some 40 arguments a planning cycle), or ``ctypes.data`` for an array that exposes no
    writable buffer (read-only or empty)."""
    try:
        return ctypes.addressof(ctypes.c_char.from_buffer(array))
    except (TypeError, ValueError, BufferError):
        return array.ctypes.data


def row_addresses(array: np.ndarray) -> list[int]:
    """The addresses of the rows of a C-contiguous 2-D array, from one :func:`address`
    (each row's own would cost a view and an address)."""
    base, stride = address(array), array.strides[0]
    return [base + stride * k for k in range(array.shape[0])]


def _declare(lib: ctypes.CDLL) -> ctypes.CDLL:
    """Argument types of every kernel (arrays are passed as addresses)."""
    i64, ptr, dbl = ctypes.c_int64, ctypes.c_void_p, ctypes.c_double
    lib.layered_search.argtypes = (i64, i64, i64, ptr, ptr, i64, ptr, ptr, ptr)
    lib.layered_search.restype = ctypes.c_int
    lib.receding_steps.argtypes = (ptr, i64, ptr, ptr, ptr, ptr, ptr, ptr, ptr)
    lib.receding_steps.restype = i64
    lib.lane_span.argtypes = (i64, ptr, i64, ptr, ptr, ptr, dbl, dbl, i64, ptr, ptr)
    lib.lane_span.restype = None
    lib.rate_limited.argtypes = (i64, ptr, ptr, ptr, dbl, dbl, ptr, ptr)
    lib.rate_limited.restype = None
    lib.cut_by_obstacles.argtypes = (i64, ptr, ptr, dbl, i64, ptr, ptr, ptr, dbl, dbl, dbl, dbl,
                                     dbl, dbl, ptr, dbl, dbl, dbl, ptr, ptr, ptr, ptr, ptr)
    lib.cut_by_obstacles.restype = None
    lib.grid_boxes.argtypes = (i64, ptr, dbl, i64, ptr, ptr, ptr, dbl, dbl, dbl, dbl, dbl, dbl,
                               ptr, ptr, ptr)
    lib.grid_boxes.restype = None
    lib.grid_occupied.argtypes = (i64, i64, ptr, dbl, i64, ptr, ptr, ptr)
    lib.grid_occupied.restype = None
    lib.resample_path.argtypes = (i64, ptr, ptr, ptr, ptr, i64, i64, dbl, ptr, ptr, ptr, ptr)
    lib.resample_path.restype = ctypes.c_int
    lib.tracked_query.argtypes = (ptr, dbl, dbl, dbl, dbl, ptr)
    lib.tracked_query.restype = ctypes.c_int
    lib.road_locate.argtypes = (ptr, dbl, dbl, dbl, i64, ptr)
    lib.road_locate.restype = ctypes.c_int
    return lib


@functools.cache
def library() -> ctypes.CDLL | None:
    """The kernels, built on first use; None (after one warning) where they cannot be
    built or loaded."""
    sources = _sources()
    path = library_path(sources)
    try:
        if not path.is_file():
            build(sources, path)
        return _declare(ctypes.CDLL(str(path)))
    except (KernelBuildError, OSError) as exc:
        warnings.warn(f"planner kernels unavailable ({exc}); planning with their NumPy "
                      "form (same results, slower)", RuntimeWarning, stacklevel=2)
        return None
