"""Run a system of FMUs on libcosim (through libcosimpy 0.0.6): the one module that talks
to libcosimpy.

:func:`run_ssp` loads an ``.ssp`` archive (:mod:`testbench.fmi.ssp`) with libcosim's own SSP
loader (``CosimExecution.from_ssp_file``), steps it with the fixed step and records the
requested variables after every step; :func:`run_system` does the same for a
:class:`~testbench.fmi.ssp.System` record by writing its archive first, so both paths run
the same loader. libcosim's loader reads what :mod:`testbench.fmi.ssp` writes: the
components and their FMUs, the inline parameter values (applied as start values, also to
inputs, which is how a constant input is given), the connections and their
``ssc:LinearTransformation`` (applied: the input receives ``factor * output + offset``) and
the fixed step of the ``osp:FixedStepAlgorithm`` annotation. (Building the execution from
the records instead, with ``add_local_slave`` and ``connect_real_variables``, would lose the
transformations: libcosimpy 0.0.6 has no call for libcosim's functions, through which the
SSP loader applies them.)

Failures: a failing ``doStep`` ends the run; the samples before it are kept, and
:attr:`Observed.error` holds libcosim's message (the FMU's own log lines go to libcosim's
log, on stdout). A system libcosim cannot load raises :class:`CosimError`. An FMU that fails its
*initialisation* aborts the whole process: libcosim 0.0.6 initialises on its thread pool,
which does not catch the error (``std::terminate``); check what an FMU will read (a
scenario file, ...) before running it here.

Step ordering (libcosim's fixed-step algorithm): initialisation sets every start value, then
iterates ``do_iteration`` and a transfer of every connection as many times as there are
FMUs (and functions), so the inputs hold the outputs after initialisation; each macro step
then calls every FMU's ``doStep(t_k, h)`` (in parallel, on a thread pool: Python FMUs take
turns on the GIL), waits for all, and only then transfers every connection (outputs at
``t_k+1`` to inputs; a linear transformation in the same transfer, without a further delay).
So during step ``k`` every FMU holds the others' outputs at ``t_k``: a Jacobi scheme, one
macro step between an output's change and its effect through each connection.

Samples: sample ``k`` (``k = 1 .. n``, time ``t_k``) is read after macro step ``k``: an
output's value at ``t_k``; an input's value as the FMU held it during that step (the
connected output at ``t_k-1``).
"""

from __future__ import annotations

import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from testbench.fmi.ssp import System, write_ssp

NANOSECONDS = 1_000_000_000


class CosimError(RuntimeError):
    """libcosim refused the system or a step failed; the message holds libcosim's."""


@dataclass(frozen=True)
class Observed:
    """Recorded signals: ``time`` [s] of each sample, ``values["component.variable"]``
    (arrays as long as ``time``; see the module docstring for what a sample holds). A run
    whose step failed keeps the samples before it, and ``error`` says why (None: the run
    reached its end)."""

    time: np.ndarray
    values: Mapping[str, np.ndarray]
    error: str | None = None

    def __getitem__(self, key: str) -> np.ndarray:
        return self.values[key]


def _last_error() -> str:
    from libcosimpy._internal import get_last_error_message

    return get_last_error_message()


def run_ssp(ssp_path: Path, observe: Mapping[str, Sequence[str]], duration: float,
            step_size: float) -> Observed:
    """Run the ``.ssp`` archive ``ssp_path`` for ``duration`` [s] in fixed steps of
    ``step_size`` [s] (libcosim's time is in whole nanoseconds), recording after every step
    the Real variables ``observe[component]`` of each component."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    step_ns = round(step_size * NANOSECONDS)
    n_steps = round(duration / step_size)
    if step_ns <= 0 or n_steps < 1:
        raise ValueError(f"expected step_size > 0 and duration >= step_size, got {step_size}, "
                         f"{duration}")
    try:
        execution = CosimExecution.from_ssp_file(str(ssp_path), step_size=step_ns)
    except AssertionError as exc:  # libcosimpy's way of saying the loader failed
        raise CosimError(f"{ssp_path}: libcosim cannot load the system: {_last_error()}") \
            from exc
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    try:
        table, columns, error = _record(execution, observer, observe, n_steps, ssp_path,
                                        step_size)
    finally:
        # the execution before its observer, also while an error unwinds (libcosim's objects
        # must not be freed in the garbage collector's order)
        del execution
        del observer
    time = np.arange(1, len(table) + 1) * step_ns / NANOSECONDS
    return Observed(time, {key: table[:, i].copy() for i, key in enumerate(columns)}, error)


def _record(execution: Any, observer: Any, observe: Mapping[str, Sequence[str]],
            n_steps: int, ssp_path: Path, step_size: float
            ) -> tuple[np.ndarray, list[str], str | None]:
    """Step ``execution`` ``n_steps`` times, reading the ``observe`` variables through the
    last-value ``observer`` after each step: the samples, their column names and, when a
    step failed, libcosim's message (the samples end before that step)."""
    reads: list[tuple[int, list[int], list[str]]] = []
    for component, names in observe.items():
        index = execution.slave_index_from_instance_name(component)
        if index is None:
            raise CosimError(f"{ssp_path}: no component {component!r}")
        refs = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
        missing = [name for name in names if name not in refs]
        if missing:
            raise CosimError(f"{ssp_path}: component {component!r} has no variable "
                             f"{', '.join(missing)}")
        reads.append((index, [refs[name] for name in names],
                      [f"{component}.{name}" for name in names]))
    columns = [key for _, _, keys in reads for key in keys]
    table = np.empty((n_steps, len(columns)))
    for k in range(n_steps):
        if not execution.step():
            return table[:k], columns, (f"{ssp_path}: step {k + 1} (t = {k * step_size:g} s) "
                                        f"failed: {_last_error()}")
        row: list[float] = []
        for index, refs_, _ in reads:
            row.extend(observer.last_real_values(index, refs_))
        table[k] = row
    return table, columns, None


def run_system(system: System, observe: Mapping[str, Sequence[str]]) -> Observed:
    """Run ``system`` from 0 to its stop time in its fixed step (:func:`run_ssp`, on the
    archive :func:`testbench.fmi.ssp.write_ssp` writes to a temporary folder)."""
    with tempfile.TemporaryDirectory(prefix="testbench-ssp-") as tmp:
        archive = write_ssp(system, Path(tmp) / f"{system.name}.ssp")
        return run_ssp(archive, observe, system.stop_time, system.step_size)
