from dataclasses import replace

import numpy as np
import pytest

from planner.config import CostConfig, MpcConfig, ProposedConfig
from planner.proposed import ProposedPlanner
from planner.records import (
    EgoFrenetState,
    LaneLayout,
    ObstacleTrack,
    PlannerInputError,
    PlanningInput,
    PlanStatus,
)

V = 110 / 3.6


def _inp(obstacles, lanes, ego_l=0.0):
    ego = EgoFrenetState(s=0.0, l=ego_l, dl=0.0, ddl=0.0, speed=V)
    return PlanningInput(ego=ego, obstacles=tuple(obstacles), lanes=lanes)


def _car(id_, s, l, vs=0.0):
    return ObstacleTrack(id_, s=s, l=l, length=4.7, width=1.85, vs=vs)


def test_car_ahead_is_passed_on_the_left():
    plan = ProposedPlanner().plan(
        _inp([_car("t", 30.0, 0.0, vs=25.0)], LaneLayout.uniform(3, 3.5, 0))
    )
    assert plan.status is PlanStatus.OK and plan.grid.mode == "fine"
    # clear of the grid box (half widths 0.925 + 0.934 + margin 0.3), never right
    assert plan.rough.l.max() > 2.159 and plan.rough.l.min() >= 0.0
    # 12 m from the box at 5.6 m/s closing: no lane change within 2 m/s² (it needs 81 m at
    # l'' = ±2 / 30.6²), so the comfort-bounded solve fails at once and the steering-limited
    # one (20 solves) passes the car
    assert plan.path.l[-1] > 1.0 and plan.qp_solves == 21
    assert "steering curvature bound" in plan.message
    assert plan.path.s.size == 21 and plan.path.s[0] == 0.0


def test_right_pass_only_if_the_cost_allows():
    lanes = LaneLayout.uniform(3, 3.5, 1)  # reference = middle lane
    obstacles = [_car("ahead", 120.0, 3.5), _car("left", 120.0, 7.0)]
    blocked = ProposedPlanner().plan(_inp(obstacles, lanes, ego_l=3.5))
    assert blocked.status is PlanStatus.BLOCKED and blocked.stop_request
    assert blocked.stop_s is not None and 0.0 < blocked.stop_s < 120.0 - 2.35
    np.testing.assert_allclose(blocked.path.l, 3.5)  # keep lane
    cfg = replace(ProposedConfig(), cost=CostConfig(block_right_pass=False))
    passed = ProposedPlanner(cfg).plan(_inp(obstacles, lanes, ego_l=3.5))
    assert passed.status is PlanStatus.OK
    assert passed.rough.l.min() < 3.5 - 2.159 and passed.rough.l.max() <= 3.5


def test_fully_blocked_road_is_blocked_not_an_exception():
    lanes = LaneLayout.uniform(2, 3.5, 0)
    plan = ProposedPlanner().plan(_inp([_car("a", 50.0, 0.0), _car("b", 50.0, 3.5)], lanes))
    assert plan.status is PlanStatus.BLOCKED and plan.rough is None and plan.stop_request
    assert plan.stop_s < 50.0 - 2.35 - 1.0


def test_nan_in_ego_state_names_the_field():
    with pytest.raises(PlannerInputError, match=r"EgoFrenetState\.dl"):
        EgoFrenetState(s=0.0, l=0.0, dl=float("nan"), ddl=0.0, speed=V)


@pytest.mark.parametrize(
    "obstacles",
    [
        [_car("t", 30.0, 0.0, vs=25.0)],
        [_car("t", 40.0, 0.0, vs=20.0), _car("u", 150.0, 3.5, vs=28.0)],
        [],
    ],
)
def test_osqp_and_daqp_refined_paths_agree(obstacles):
    inp = _inp(obstacles, LaneLayout.uniform(3, 3.5, 0), ego_l=0.2)
    paths = []
    for solver in ("daqp", "osqp"):
        cfg = replace(ProposedConfig(), mpc=MpcConfig(solver=solver))
        plan = ProposedPlanner(cfg).plan(inp)
        assert plan.status is PlanStatus.OK
        paths.append(plan.path)
    np.testing.assert_allclose(paths[0].l, paths[1].l, atol=1e-4, rtol=0)
    np.testing.assert_allclose(paths[0].dl, paths[1].dl, atol=1e-5, rtol=0)
