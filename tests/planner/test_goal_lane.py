"""Goal-directed lane choice (planner/goal.py): the goal's lane becomes the reference lane of
eq. 7 (proposed) and of the DP (baseline) while the goal is ahead within
``GoalConfig.lane_distance``; without a goal, or switched off, the plan is the paper's."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from planner.baseline import BaselinePlanner
from planner.baseline.config import BaselineConfig
from planner.config import GoalConfig, ProposedConfig
from planner.dijkstra import cell_penalty, search_heap, search_layered
from planner.goal import goal_active, goal_input, goal_lane, goal_layout
from planner.proposed import ProposedPlanner
from planner.records import (
    EgoFrenetState,
    GoalRegion,
    LaneLayout,
    ObstacleTrack,
    PlannerInputError,
    PlanningInput,
    PlanStatus,
)

V = 25.0  # [m/s]
LANES = LaneLayout.uniform(3, 3.5, 0)  # centres 0, 3.5, 7; reference lane 0
LEFT_GOAL = GoalRegion(s_min=150.0, s_max=200.0, l_min=2.6, l_max=4.4, t_open=4.0, t_close=9.0)


def _inp(goal: GoalRegion | None, lanes: LaneLayout = LANES, ego_l: float = 0.0,
         ego_s: float = 0.0) -> PlanningInput:
    ego = EgoFrenetState(s=ego_s, l=ego_l, dl=0.0, ddl=0.0, speed=V)
    return PlanningInput(ego=ego, obstacles=(), lanes=lanes, goal=goal)


def test_goal_lane_is_the_lane_whose_centre_the_goal_holds():
    assert goal_lane(LANES, LEFT_GOAL.l_min, LEFT_GOAL.l_max) == 3.5
    # the reference lane's centre inside a goal across two lanes: no change
    assert goal_lane(LANES, -1.0, 4.0) == 0.0
    # two centres inside, neither the reference: the one nearer to the reference lane
    assert goal_lane(LANES, 3.0, 8.0) == 3.5
    # no centre inside (a goal 1.7 m wide, off-centre): the centre nearest its middle (5.55)
    assert goal_lane(LANES, 4.7, 6.4) == 7.0


def test_goal_is_active_from_lane_distance_ahead_until_passed_or_closed():
    config = GoalConfig(lane_distance=300.0)
    ego = _inp(None).ego
    assert goal_active(ego, LEFT_GOAL, config)
    assert not goal_active(replace(ego, s=-150.5), LEFT_GOAL, config)  # 300.5 m ahead
    assert goal_active(replace(ego, s=-150.0), LEFT_GOAL, config)  # exactly 300 m
    assert goal_active(replace(ego, s=200.0), LEFT_GOAL, config)  # on its last station
    assert not goal_active(replace(ego, s=200.1), LEFT_GOAL, config)  # passed
    assert not goal_active(ego, replace(LEFT_GOAL, t_open=-6.0, t_close=-0.1), config)
    assert not goal_active(ego, LEFT_GOAL, GoalConfig(lane_distance=0.0))


def test_layout_changes_only_the_reference_lane_and_only_with_an_active_goal():
    inp = _inp(LEFT_GOAL)
    layout = goal_layout(inp, GoalConfig())
    assert layout == replace(LANES, reference_l=3.5)
    assert goal_layout(_inp(None), GoalConfig()) is LANES
    assert goal_layout(inp, GoalConfig(lane_distance=0.0)) is LANES
    plain = _inp(None)
    assert goal_input(plain, GoalConfig()) is plain
    same = _inp(replace(LEFT_GOAL, l_min=-1.0, l_max=1.0))  # the goal in the ego's lane
    assert goal_input(same, GoalConfig()) is same


def test_goal_region_refuses_inverted_extents():
    with pytest.raises(PlannerInputError, match="s_min <= s_max"):
        GoalRegion(s_min=10.0, s_max=5.0, l_min=0.0, l_max=1.0)
    with pytest.raises(PlannerInputError, match="t_open <= t_close"):
        GoalRegion(s_min=0.0, s_max=5.0, l_min=0.0, l_max=1.0, t_open=3.0, t_close=2.0)
    with pytest.raises(PlannerInputError, match="l_min"):
        GoalRegion(s_min=0.0, s_max=5.0, l_min=float("nan"), l_max=1.0)


PLANNERS = [pytest.param(ProposedPlanner, ProposedConfig, id="proposed"),
            pytest.param(BaselinePlanner, BaselineConfig, id="baseline")]


@pytest.mark.parametrize(("planner", "config"), PLANNERS)
def test_goal_in_the_left_lane_ends_the_plan_in_the_left_lane(planner, config):
    # empty three-lane road, ego on lane 0 at 25 m/s; the goal in lane 1, 150 m ahead
    without = planner().plan(_inp(None))
    with_goal = planner().plan(_inp(LEFT_GOAL))
    off = planner(replace(config(), goal=GoalConfig(lane_distance=0.0))).plan(_inp(LEFT_GOAL))
    assert without.status is with_goal.status is off.status is PlanStatus.OK
    assert np.abs(without.path.l).max() < 0.05  # keeps its lane: the paper's plan
    np.testing.assert_array_equal(off.path.l, without.path.l)  # switched off: the same bits
    # the plan ends in the goal's lane (1.75 .. 5.25 m), moving left all along, never right
    assert 1.75 < with_goal.path.l[-1] < 5.25
    assert with_goal.path.l.min() > -0.05 and with_goal.path.l.max() < 5.25


@pytest.mark.parametrize(("planner", "config"), PLANNERS)
def test_goal_in_the_right_lane_is_driven_to_not_refused_as_a_right_pass(planner, config):
    # ego on the middle lane (its reference lane), goal in the right lane: without the goal
    # C_p's penalty_right (and the baseline's right-pass rule) keep it in the middle lane
    lanes = LaneLayout.uniform(3, 3.5, 1)
    goal = GoalRegion(s_min=150.0, s_max=200.0, l_min=-0.9, l_max=0.9)
    without = planner().plan(_inp(None, lanes, ego_l=3.5))
    with_goal = planner().plan(_inp(goal, lanes, ego_l=3.5))
    assert np.abs(without.path.l - 3.5).max() < 0.05
    assert with_goal.status is PlanStatus.OK
    assert -1.75 < with_goal.path.l[-1] < 1.75


def test_penalty_right_stays_right_of_the_reference_lane_with_a_goal_left_of_it():
    # l0 = the goal's lane (3.5), right_l0 = the ego's reference lane (0), band 0.1 m:
    # the cells from -0.1 to 3.4 m cost penalty_left (0.5), not penalty_right (1e5)
    l = np.array([-3.5, -0.2, 0.0, 3.0, 3.5, 3.7])
    cost = ProposedConfig().cost
    np.testing.assert_array_equal(cell_penalty(l, 3.5, cost, 0.0), [1e5, 1e5, 0.5, 0.5, 0.1, 0.5])
    np.testing.assert_array_equal(cell_penalty(l, 3.5, cost), [1e5, 1e5, 1e5, 1e5, 0.1, 0.5])
    # a right_l0 left of l0 changes nothing (the goal's lane right of the reference lane)
    np.testing.assert_array_equal(cell_penalty(l, 0.0, cost, 3.5), cell_penalty(l, 0.0, cost))


@pytest.mark.parametrize(("planner", "config"), PLANNERS)
def test_a_goal_left_of_the_ego_is_no_licence_to_pass_on_the_right(planner, config):
    # ego on the middle lane behind a standing car, the left lane blocked beside it, the goal
    # in the left lane: only a pass through the right lane is free, and it stays refused
    lanes = LaneLayout.uniform(3, 3.5, 1)
    goal = GoalRegion(s_min=250.0, s_max=300.0, l_min=6.1, l_max=7.9)
    cars = (ObstacleTrack("ahead", s=120.0, l=3.5, length=4.7, width=1.85),
            ObstacleTrack("left", s=120.0, l=7.0, length=4.7, width=1.85))
    plan = planner().plan(replace(_inp(goal, lanes, ego_l=3.5), obstacles=cars))
    assert plan.status is PlanStatus.BLOCKED and plan.stop_request
    assert "passing right" in plan.message


def test_the_ego_keeps_its_lane_while_the_goal_lane_beside_it_is_taken():
    # a recorded road's unequal lanes (US101-1): the grid is aligned to the goal's lane at
    # 3.34 m, so the ego's lane centre 0.01 m falls between cells (0.34, -0.16 m). A car
    # alongside in the goal's lane occupies the 0.34 m cell (box from 3.34 - 0.925 - 1.934 =
    # 0.48 m); the path keeps to the -0.16 m cell of the ego's own lane, not a pass on the right
    lanes = LaneLayout(l_right=-1.64, l_left=5.04, lane_width=3.33, lane_centers=(0.01, 3.34),
                       reference_l=0.01)
    goal = GoalRegion(s_min=300.0, s_max=320.0, l_min=2.5, l_max=4.2)
    beside = ObstacleTrack("beside", s=0.0, l=3.34, length=4.7, width=1.85, vs=V)
    plan = ProposedPlanner().plan(replace(_inp(goal, lanes, ego_l=0.26), obstacles=(beside,)))
    assert plan.status is PlanStatus.OK
    assert plan.rough is not None and plan.rough.l.min() == pytest.approx(-0.16)
    assert np.abs(plan.path.l - 0.01).max() < 0.5


def test_layered_and_heap_search_agree_with_a_right_l0():
    rng = np.random.default_rng(7)
    l = 3.5 - 0.5 * np.arange(12)  # cells 3.5 .. -2.0 m, leftmost first
    occupied = rng.random((40, 12)) < 0.25
    occupied[0, 7] = False
    cost = ProposedConfig().cost
    layered = search_layered(occupied, l, 7, 3.5, cost, 1, 0.0)
    heap = search_heap(occupied, l, 7, 3.5, cost, 1, 0.0)
    np.testing.assert_array_equal(layered.dist, heap.dist)
    assert layered.cells is not None
    np.testing.assert_array_equal(layered.cells, heap.cells)
    # the cheapest path stays at or left of right_l0 = 0 m: no cell of it costs 1e5
    assert layered.cost < cost.penalty_right and l[layered.cells].min() >= -0.1
