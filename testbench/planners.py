"""The planners the testbench can run, by name, and how each takes the vehicle's geometry."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

from planner.baseline import BaselineConfig, BaselinePlanner
from planner.config import ProposedConfig
from planner.interface import Planner
from planner.proposed import ProposedPlanner
from vehicle.interface import VehicleGeometry


def _proposed_geometry(config: ProposedConfig, g: VehicleGeometry) -> ProposedConfig:
    """The paper's w, d1, d2 (eq. 27) from the vehicle: width, CoG to front / rear bumper."""
    ego = replace(config.ego, width=g.width, d_front=g.cg_to_front, d_rear=g.cg_to_rear)
    return replace(config, ego=ego)


def _baseline_geometry(config: BaselineConfig, g: VehicleGeometry) -> BaselineConfig:
    """The baseline's footprint and wheelbase (its curvature and jerk bounds) from the vehicle."""
    ego = replace(config.ego, width=g.width, length=g.length, wheelbase=g.wheelbase)
    return replace(config, ego=ego)


@dataclass(frozen=True)
class PlannerEntry:
    """A planner class, its configuration class and how the configuration takes the vehicle's
    geometry."""

    planner: Callable[[Any], Planner]
    config: Callable[[], Any]
    fit_geometry: Callable[[Any, VehicleGeometry], Any]

    def default_config(self, geometry: VehicleGeometry | None = None) -> Any:
        """A default configuration, fitted to ``geometry`` when given."""
        config = self.config()
        return config if geometry is None else self.fit_geometry(config, geometry)

    def make(self, config: Any) -> Planner:
        """The planner built with ``config``."""
        return self.planner(config)


PLANNERS: dict[str, PlannerEntry] = {
    "proposed": PlannerEntry(ProposedPlanner, ProposedConfig, _proposed_geometry),
    "baseline": PlannerEntry(BaselinePlanner, BaselineConfig, _baseline_geometry),
}
