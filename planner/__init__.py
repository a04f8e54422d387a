"""Path planners: the paper's method (:mod:`planner.proposed`) and the baseline."""

from planner.config import ProposedConfig
from planner.interface import Planner
from planner.proposed import ProposedPlanner
from planner.records import Plan, PlannerInputError, PlanningInput, PlanStatus

__all__ = [
    "Plan",
    "PlanStatus",
    "Planner",
    "PlannerInputError",
    "PlanningInput",
    "ProposedConfig",
    "ProposedPlanner",
]
