"""Path planners: the paper's method (:mod:`planner.proposed`) and the baseline.

The names below are loaded on first use, so that importing a light module such as
:mod:`planner.records` does not import the planners and their solvers.
"""

from planner.lazy import lazy_attributes

_EXPORTS = {
    "Plan": "planner.records",
    "PlanStatus": "planner.records",
    "Planner": "planner.interface",
    "PlannerInputError": "planner.records",
    "PlanningInput": "planner.records",
    "ProposedConfig": "planner.config",
    "ProposedPlanner": "planner.proposed",
}
__all__ = sorted(_EXPORTS)
__getattr__ = lazy_attributes(__name__, _EXPORTS)
