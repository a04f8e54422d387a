"""The guard that keeps a failing call of a pythonfmu slave from corrupting the interpreter.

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
