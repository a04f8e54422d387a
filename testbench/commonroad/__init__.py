"""CommonRoad scenarios (through ``commonroad-io``): read one as a :class:`Scenario` record,
write a scenario and its targets' driven trajectories as one."""

from testbench.commonroad.reader import read_scenario

__all__ = ["read_scenario"]
