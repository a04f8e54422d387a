"""The baseline refuses a QP path that needs more lateral acceleration than the car can give,
even braking as hard as it can (EgoGeometry.max_acceleration): the cycle is blocked instead."""

from dataclasses import replace

import numpy as np
import pytest
import scipy.optimize

from planner.baseline.config import BaselineConfig, EgoGeometry
from planner.baseline.planner import BaselinePlanner, implied_lateral_acceleration
from planner.records import (
    EgoFrenetState,
    LaneLayout,
    ObstacleTrack,
    PlanningInput,
    PlanStatus,
    ReferenceCurvature,
)

V = 110 / 3.6
LANES = LaneLayout.uniform(2, 3.5, 0)


def test_implied_lateral_acceleration_by_hand():
    distance = np.array([-1.0, 0.0, 25.0, 56.25])
    ddl = np.array([0.0, 0.001, -0.003, 0.1])
    kappa = np.full(4, 0.0005)
    # v(d)² = 900 - 16 d: 900 (behind the ego: as at it), 900, 500, 0
    # |l'' + k|: 0.0005, 0.0015, 0.0025, 0.1005 -> 0.45, 1.35, 1.25, 0
    assert implied_lateral_acceleration(distance, ddl, kappa, 30.0, 8.0) == pytest.approx(
        1.35, abs=1e-12)
    # without braking the bend 56 m ahead counts in full: 900 * 0.1005
    assert implied_lateral_acceleration(distance, ddl, kappa, 30.0, 0.0) == pytest.approx(
        90.45, abs=1e-9)
    # the reference's curvature adds with its sign: |-0.003 - 0.0005| * 500
    assert implied_lateral_acceleration(distance[:3], ddl[:3], -kappa[:3], 30.0, 8.0) == (
        pytest.approx(1.75, abs=1e-12))


def _planner(limit: float) -> BaselinePlanner:
    config = BaselineConfig()
    return BaselinePlanner(replace(config, ego=replace(config.ego, max_acceleration=limit)))


def _swerve_input(curved: bool) -> PlanningInput:
    """A 72 km/h target 45 m ahead in the ego lane at 110 km/h: the plan changes lanes."""
    slow = ObstacleTrack("slow", s=145.0, l=0.0, length=4.7, width=1.85, vs=20.0)
    offsets = np.array([-10.0, 0.0, 100.0, 300.0])
    curvature = ReferenceCurvature(100.0 + offsets, np.full(4, 0.001)) if curved else None
    return PlanningInput(ego=EgoFrenetState(s=100.0, l=0.0, dl=0.0, ddl=0.0, speed=V),
                         obstacles=(slow,), lanes=LANES, curvature=curvature)


@pytest.mark.parametrize("curved", [False, True], ids=["straight", "curve"])
def test_a_path_is_refused_just_above_what_it_needs(curved):
    inp = _swerve_input(curved)
    free = _planner(1e9).plan(inp)
    assert free.status is PlanStatus.OK
    assert np.max(free.path.l) > 2.0  # it swerves into the other lane
    kappa = np.full(free.path.s.size, 0.001 if curved else 0.0)
    distance = free.path.s - inp.ego.s
    default = EgoGeometry().max_acceleration
    assert 0.3 < implied_lateral_acceleration(distance, free.path.ddl, kappa, V, default) < default
    # a tyre limit a just above / below what the path needs braking at a
    need = scipy.optimize.brentq(
        lambda a: implied_lateral_acceleration(distance, free.path.ddl, kappa, V, a) - a,
        0.01, 100.0, xtol=1e-12)
    above = _planner(1.001 * need).plan(inp)
    assert above.status is PlanStatus.OK
    np.testing.assert_array_equal(above.path.l, free.path.l)
    below = _planner(0.999 * need).plan(inp)
    assert below.status is PlanStatus.BLOCKED
    assert "lateral acceleration" in below.message
    assert below.stop_request and below.stop_s is not None  # asks to stop before the conflict
    assert np.all(np.abs(below.path.l) < 0.1)  # and keeps its lane
