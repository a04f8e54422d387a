"""An example planner plug-in for frenet-mpc-testbench (planner API version 1).

The entry point ``my-planner`` (group ``frenet_mpc_testbench.planners``) names
:data:`FACTORY`; ``--planner my_planner:FACTORY`` reaches the same object without installing.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

from my_planner.lattice import LatticeConfig, LatticePlanner

if TYPE_CHECKING:
    from vehicle.interface import VehicleGeometry


class LatticeFactory:
    """How the testbench configures and builds :class:`LatticePlanner`."""

    api_version = 1

    def default_config(self, geometry: VehicleGeometry | None = None) -> LatticeConfig:
        """The default configuration, with the vehicle's footprint when given."""
        config = LatticeConfig()
        if geometry is None:
            return config
        return replace(config, ego_length=geometry.length, ego_width=geometry.width)

    def make(self, config: LatticeConfig) -> LatticePlanner:
        """The planner built with ``config``."""
        return LatticePlanner(config)


FACTORY = LatticeFactory()

__all__ = ["FACTORY", "LatticeConfig", "LatticeFactory", "LatticePlanner"]
