"""A closed-loop run into a run folder as ``testbench run`` makes it: a vehicle of the
given kind made for the run and closed after it (shared by the tests that need run
folders)."""

from __future__ import annotations

from pathlib import Path

from testbench.run import RunOutcome, execute
from testbench.scenario import Scenario
from vehicle.factory import make_vehicle


def run_into(out: Path, scenario: Scenario, planner: str = "proposed",
             vehicle_kind: str = "twotrack-fmu", controller: str = "stanley") -> RunOutcome:
    """Execute ``scenario`` with a fresh vehicle of ``vehicle_kind`` into ``out``."""
    vehicle = make_vehicle(vehicle_kind)
    try:
        return execute(scenario, planner, vehicle, vehicle_kind, controller, out)
    finally:
        vehicle.close()
