"""CommonRoad scenarios (through ``commonroad-io``): read one as a :class:`Scenario` record,
write a scenario and its targets' driven trajectories as one."""

from testbench.commonroad.reader import read_scenario
from testbench.commonroad.writer import export_commonroad, write_commonroad

__all__ = ["export_commonroad", "read_scenario", "write_commonroad"]
