"""What the project's pythonfmu slaves share: the count of controller periods in a
communication step (:func:`controller_steps`), and the guard that keeps a failing call of a
slave from corrupting the interpreter (:func:`guarded`).

pythonfmu 0.7.0's exported library releases its references to the slave instance, its class
and its log queue when a slave method raises, and releases them *again* when the master frees
the instance (``fmi2FreeInstance``): without more references the instance is freed twice and
the interpreter crashes later (in the garbage collector, or at exit). :func:`guarded` holds
two more references to each of the three whenever the method it wraps raises, for the life
of the process (a failed instance is leaked, never freed twice). Every slave method that may
raise (initialisation, ``do_step``) is to be wrapped.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar

_Method = TypeVar("_Method", bound=Callable[..., Any])
_FAILED: list[object] = []  # what pythonfmu will release once too often, kept alive


def guarded(method: _Method) -> _Method:
    """``method`` of a pythonfmu slave, made safe to fail (module docstring)."""

    @functools.wraps(method)
    def call(self: Any, *args: object) -> object:
        try:
            return method(self, *args)
        except BaseException:
            for kept in (self, type(self), self.log_queue):
                _FAILED.extend((kept, kept))
            raise

    return call  # type: ignore[return-value]


def controller_steps(step_size: float, dt: float) -> int:
    """The controller periods ``dt`` [s] in a communication step of ``step_size`` [s]; a
    step that is not a whole multiple of ``dt`` is refused (ValueError)."""
    n = round(step_size / dt)
    if n < 1 or abs(n * dt - step_size) > 1e-9 * max(1.0, step_size):
        raise ValueError(f"communication step {step_size!r} s: expected a whole multiple of "
                         f"the controller period {dt!r} s")
    return n
