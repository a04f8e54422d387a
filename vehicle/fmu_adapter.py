"""Drive an FMI 2.0 co-simulation FMU as the testbench vehicle through FMPy's FMU2Slave.

The model description is read once, value references are resolved once, and each
:meth:`FmuVehicle.step` makes one ``fmi2SetReal`` (all inputs), one ``fmi2DoStep`` (the FMU
takes its own internal substeps) and one ``fmi2GetReal`` (all outputs). FMPy loads,
instantiates, initialises and frees the FMU; the three calls of a step go straight to the C
functions FMPy has loaded and typed (``FMU2Slave.dll``, the instance never has an FMI call
logger), with the status checked here as FMPy's wrapper checks it and ctypes arrays made
once, not per step, as FMPy's list-based ``setReal`` / ``getReal`` convenience methods do.
Signal names and units are converted by an :class:`vehicle.fmu_map.FmuMapping`.
"""

from __future__ import annotations

import math
import operator
import shutil
from ctypes import Array, byref
from pathlib import Path

from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Real,
    fmi2True,
    fmi2ValueReference,
    fmi2Warning,
)
from fmpy.logging import addLoggerProxy

from vehicle.fmu_check import check_fmu
from vehicle.fmu_map import DEFAULT_MAPPING, FmuMapping, VehicleConfigError
from vehicle.interface import (
    InitialState,
    VehicleGeometry,
    VehicleInputs,
    VehicleModelError,
    VehicleOutputs,
)
from vehicle.params import BMW5

_STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")
_LOG_KEEP = 20


class FmuVehicle:
    """A Vehicle backed by an FMU; ``parameters`` are FMU variable names and values, set
    at every :meth:`reset` before initialisation."""

    def __init__(
        self,
        path: Path,
        mapping: FmuMapping | None = None,
        parameters: dict[str, float] | None = None,
    ) -> None:
        self.path = Path(path)
        self.mapping = mapping or DEFAULT_MAPPING
        problems = check_fmu(self.path, self.mapping)
        if problems:
            raise VehicleConfigError(
                f"FMU {self.path} does not fit the mapping "
                f"{self.mapping.source}:\n  " + "\n  ".join(problems)
            )
        md = read_model_description(str(self.path))
        refs = {v.name: v.valueReference for v in md.modelVariables}
        self._param_refs: list[int] = []
        self._param_values: list[float] = []
        for name, value in (parameters or {}).items():
            if name not in refs:
                raise VehicleConfigError(f"FMU {self.path.name}: parameter '{name}' is not a "
                                         "variable of the FMU")  # fmt: skip
            self._param_refs.append(refs[name])
            self._param_values.append(float(value))
        m = self.mapping
        self._in_refs = [refs[s.name] for s in m.inputs]
        self._out_refs = [refs[s.name] for s in m.outputs]
        self._init_refs = [refs[s.name] for s in m.initial]
        self._in_vr, self._in_values = _ctypes_buffers(self._in_refs)
        self._out_vr, self._out_values = _ctypes_buffers(self._out_refs)
        # each step converts every signal: the mapping's scales and offsets read once
        self._in_scale_offset = [(m.scale, m.offset) for m in self.mapping.inputs]
        self._out_scales = [m.scale for m in self.mapping.outputs]
        self._out_offsets = [m.offset for m in self.mapping.outputs]
        self._rw_ratio = m.road_wheel_ratio
        self.name = f"fmu:{self.path.name}"
        self.geometry: VehicleGeometry = m.geometry or BMW5.geometry()
        self.log: list[str] = []
        self._callbacks = self._make_callbacks()
        self._unzipdir = extract(str(self.path))
        self._slave = FMU2Slave(
            guid=md.guid,
            unzipDirectory=self._unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="vehicle",
        )
        self._slave.instantiate(callbacks=self._callbacks)
        # a step's three FMI calls: the C functions as FMPy typed them, without its wrapper
        dll = self._slave.dll
        self._set_real, self._do_step, self._get_real = (
            dll.fmi2SetReal, dll.fmi2DoStep, dll.fmi2GetReal)
        self._initialized = False
        self.t = 0.0

    def _make_callbacks(self) -> fmi2CallbackFunctions:
        def logger(_env: object, _instance: bytes, status: int, _cat: bytes, msg: bytes) -> None:
            label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
            self.log.append(f"[{label}] {msg.decode('utf-8', 'replace')}")
            del self.log[:-_LOG_KEEP]

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(cb))
        return cb

    def _error(self, what: str, code: int) -> VehicleModelError:
        status = _STATUS[code] if 0 <= code < len(_STATUS) else str(code)
        detail = f"; FMU log: {self.log[-1]}" if self.log else ""
        return VehicleModelError(f"FMU {self.path.name}: {what} returned fmi2{status.title()} "
                                 f"at t = {self.t:.3f} s{detail}")  # fmt: skip

    def reset(self, initial: InitialState) -> VehicleOutputs:
        """Reset the FMU, set parameters and initial state, initialise at t = 0."""
        s = self._slave
        values = (initial.x0, initial.y0, initial.yaw0, initial.vx0)
        self.t = 0.0
        try:
            if self._initialized:
                s.reset()
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            refs = self._param_refs + self._init_refs
            vals = self._param_values + [
                m.apply(v) for m, v in zip(self.mapping.initial, values, strict=True)
            ]
            s.setReal(refs, vals)
            s.exitInitializationMode()
        except FMICallException as exc:
            raise self._error(f"initialisation ({exc.function})", exc.status) from exc
        self._initialized = True
        return VehicleOutputs(*self._output_values())

    def step(self, t_end: float, inputs: VehicleInputs) -> VehicleOutputs:
        """One doStep from the current time to ``t_end`` with ``inputs`` held."""
        inputs.validate()
        if not self._initialized:
            raise VehicleModelError(f"FMU {self.path.name}: step() before reset()")
        swa = inputs.steering_wheel_angle
        steer = swa / self._rw_ratio if self._rw_ratio is not None else swa
        (s0, o0), (s1, o1), (s2, o2) = self._in_scale_offset  # SignalMap.apply, inlined
        values = self._in_values
        values[0] = s0 * steer + o0
        values[1] = s1 * inputs.accel_pedal + o1
        values[2] = s2 * inputs.brake_pedal + o2
        component = self._slave.component
        status = self._set_real(component, self._in_vr, len(values), values)
        if status > fmi2Warning:
            raise self._error("fmi2SetReal", status)
        status = self._do_step(component, self.t, t_end - self.t, fmi2True)
        if status > fmi2Warning:
            raise self._error("fmi2DoStep", status)
        self.t = t_end
        values = self._output_values()
        out = VehicleOutputs(*values)
        if not all(map(math.isfinite, values)):
            bad = out.first_non_finite()
            raise VehicleModelError(f"FMU {self.path.name}: output {bad} is "
                                    f"{getattr(out, bad)!r} at t = {self.t:.3f} s")  # fmt: skip
        return out

    def _output_values(self) -> list[float]:
        """All outputs, converted to the testbench's names' units."""
        raw = self._out_values
        status = self._get_real(self._slave.component, self._out_vr, len(raw), raw)
        if status > fmi2Warning:
            raise self._error("fmi2GetReal", status)
        # SignalMap.apply (scale * value + offset), inlined
        return list(map(operator.add, map(operator.mul, self._out_scales, raw[:]),
                        self._out_offsets))

    def close(self) -> None:
        """Terminate and free the instance, unload the library, delete the unzipped files."""
        slave = getattr(self, "_slave", None)
        if slave is None:
            return
        self._slave = None
        try:
            if self._initialized:
                slave.terminate()
        except FMICallException:
            pass  # terminating an instance in the error state fails; freeing still works
        slave.freeInstance()
        shutil.rmtree(self._unzipdir, ignore_errors=True)


def _ctypes_buffers(refs: list[int]) -> tuple[Array, Array]:
    """The value references ``refs`` and a value array of the same length, as ctypes arrays
    for the FMI 2.0 get / set functions."""
    return (fmi2ValueReference * len(refs))(*refs), (fmi2Real * len(refs))()
