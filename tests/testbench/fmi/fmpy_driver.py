"""An FMU instance driven through FMPy's FMI 2.0 calls, its log messages collected."""

from __future__ import annotations

from ctypes import byref
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    calloc,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    free,
)
from fmpy.logging import addLoggerProxy


class Driven:
    """One FMU instance driven through FMPy, its log messages collected."""

    def __init__(self, path: Path, name: str = "instance") -> None:
        self.md = read_model_description(str(path))
        self.refs = {v.name: v.valueReference for v in self.md.modelVariables}
        self.log: list[str] = []
        self.unzipped = extract(str(path))
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipped,
                               modelIdentifier=self.md.coSimulation.modelIdentifier,
                               instanceName=name)

        def logger(_env, _instance, status, _category, message) -> None:
            self.log.append(f"{status}: {message.decode()}")

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(callbacks))
        self.callbacks = callbacks  # kept alive while the instance lives
        self.slave.instantiate(callbacks=callbacks, loggingOn=True)

    def set(self, values: dict[str, float]) -> None:
        self.slave.setReal([self.refs[n] for n in values], list(values.values()))

    def get(self, names: list[str]) -> list[float]:
        return self.slave.getReal([self.refs[n] for n in names])

    def close(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()
