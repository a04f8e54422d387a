"""Closed loop: a goal in the lane beside the ego's is reached by changing into it (both
planners); with the goal-directed lane choice switched off (``planner.<name>.goal.
lane_distance = 0``, the paper's reference lane) the ego keeps its lane and misses it."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from types import MappingProxyType

import pytest
from run_helpers import run_into

from testbench import scenario as scenarios
from testbench.scenario.goal import Goal, GoalState
from testbench.sim.runfolder import load_run

SCENARIO = """
name = "goal_left_lane"
duration = 10.0
[ego]
lane = 0
speed_kmh = 72.0
[road]
lanes = 2
segments = [{ type = "straight", length = 1500.0 }]
"""
# lane 1 (centre 3.5 m, edges 1.75 and 5.25 m) from 150 to 250 m, between 4 and 10 s: at
# 20 m/s the ego is there from 7.5 s on
GOAL = Goal((GoalState(4.0, 10.0, (((150.0, 2.6), (250.0, 2.6), (250.0, 4.4),
                                    (150.0, 4.4)),)),))


@pytest.mark.parametrize("planner", ["proposed", "baseline"])
def test_goal_in_the_next_lane_is_reached_and_missed_without_the_goal_lane(
        tmp_path: Path, planner: str) -> None:
    path = tmp_path / "goal_left_lane.toml"
    path.write_text(SCENARIO)
    scenario = dataclasses.replace(scenarios.load(str(path)), goal=GOAL)
    reached = load_run(run_into(tmp_path / "goal", scenario, planner, "twotrack").run_dir)
    off = dataclasses.replace(scenario, planner_overrides=MappingProxyType(
        {planner: {"goal": {"lane_distance": 0.0}}}))
    missed = load_run(run_into(tmp_path / "off", off, planner, "twotrack").run_dir)
    assert reached.info["goal_reached"] is True
    # first inside the polygon (centre at l >= 2.6 m and x >= 150 m) at 7.5 s or a little after
    assert 7.4 <= reached.info["goal_time_s"] <= 8.5
    assert reached.info["metrics"]["collisions"] == 0
    assert reached.info["metrics"]["lat_acc_max"] < 2.0
    assert missed.info["goal_reached"] is False and missed.info["status"] == "completed"
