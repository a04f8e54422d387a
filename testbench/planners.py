"""The planners the testbench can run, by name, imported lazily (they pull in the solvers)."""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

from planner.interface import Planner


@dataclass(frozen=True)
class PlannerEntry:
    """Where a planner and its configuration class live."""

    module: str
    cls: str
    config_module: str
    config_cls: str

    def default_config(self) -> Any:
        """A default-constructed configuration."""
        return getattr(importlib.import_module(self.config_module), self.config_cls)()

    def make(self, config: Any) -> Planner:
        """The planner built with ``config``."""
        return getattr(importlib.import_module(self.module), self.cls)(config)


PLANNERS: dict[str, PlannerEntry] = {
    "proposed": PlannerEntry("planner.proposed", "ProposedPlanner",
                             "planner.config", "ProposedConfig"),
    "baseline": PlannerEntry("planner.baseline", "BaselinePlanner",
                             "planner.baseline.config", "BaselineConfig"),
}
