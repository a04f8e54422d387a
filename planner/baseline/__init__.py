"""The "previous study" baseline: Apollo-style DP path + piecewise-jerk path QP.

The names below are loaded on first use, so that importing :mod:`planner.baseline.config`
does not import OSQP.
"""

from planner.lazy import lazy_attributes

_EXPORTS = {"BaselineConfig": "planner.baseline.config",
            "BaselinePlanner": "planner.baseline.planner"}
__all__ = sorted(_EXPORTS)
__getattr__ = lazy_attributes(__name__, _EXPORTS)
