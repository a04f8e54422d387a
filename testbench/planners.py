"""The planners the testbench can run, by name."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from planner.baseline import BaselineConfig, BaselinePlanner
from planner.config import ProposedConfig
from planner.interface import Planner
from planner.proposed import ProposedPlanner


@dataclass(frozen=True)
class PlannerEntry:
    """A planner class and its configuration class."""

    planner: Callable[[Any], Planner]
    config: Callable[[], Any]

    def default_config(self) -> Any:
        """A default-constructed configuration."""
        return self.config()

    def make(self, config: Any) -> Planner:
        """The planner built with ``config``."""
        return self.planner(config)


PLANNERS: dict[str, PlannerEntry] = {
    "proposed": PlannerEntry(ProposedPlanner, ProposedConfig),
    "baseline": PlannerEntry(BaselinePlanner, BaselineConfig),
}
