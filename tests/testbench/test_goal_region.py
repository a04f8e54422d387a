"""The goal as the planners see it (testbench/scenario/goal.py ``goal_region``): the Frenet
box of its polygons on the road's reference line and its time window from now."""

from __future__ import annotations

import math

import pytest

from planner.records import GoalRegion
from testbench.scenario.goal import Goal, GoalState, frenet_box, goal_region
from testbench.scenario.road import Road, Segment

R = 100.0  # [m] radius of the arc road, turning left from the origin heading +x


def _on_arc(s: float, l: float) -> tuple[float, float]:
    """World point at Frenet (s, l) of the arc road, by hand: the arc's centre is (0, R); a
    point l left of the reference line at angle s / R lies R - l from that centre."""
    phi = s / R
    return (R - l) * math.sin(phi), R - (R - l) * math.cos(phi)


ARC = Road((Segment.arc(300.0, 1.0 / R),), 3, 3.5)
# the second lane (centre 3.5 m) from s = 40 to 60 m, 1 m inside both lane edges
CORNERS = ((40.0, 2.5), (60.0, 2.5), (60.0, 4.5), (40.0, 4.5))
POLYGON = tuple(_on_arc(s, l) for s, l in CORNERS)


def test_frenet_box_of_a_polygon_on_an_arc_is_its_hand_computed_stations_and_offsets():
    # corner (60, 2.5): (97.5 sin 0.6, 100 - 97.5 cos 0.6) = (55.053, 19.529)
    assert POLYGON[1] == pytest.approx((55.053, 19.529), abs=1e-3)
    box = frenet_box(GoalState(0.0, 9.0, (POLYGON,)), ARC)
    assert box == pytest.approx((40.0, 60.0, 2.5, 4.5), abs=1e-6)


def test_goal_region_takes_the_first_open_alternative_with_a_position_and_shifts_its_window():
    timed_only = GoalState(0.0, 20.0)  # no position: nothing for the lane choice
    early = GoalState(1.0, 3.0, (POLYGON,))
    late = GoalState(6.0, 9.0, (tuple(_on_arc(s, l) for s, l in
                                      ((100.0, -1.0), (120.0, -1.0), (120.0, 1.0),
                                       (100.0, 1.0))),))
    goal = Goal((timed_only, early, late))
    region = goal_region(goal, ARC, 2.0)
    assert isinstance(region, GoalRegion)
    assert (region.s_min, region.s_max, region.l_min, region.l_max) == pytest.approx(
        (40.0, 60.0, 2.5, 4.5), abs=1e-6)
    assert (region.t_open, region.t_close) == (-1.0, 1.0)
    # at 3.5 s the early window has closed: the late alternative, its window 2.5 .. 5.5 s away
    later = goal_region(goal, ARC, 3.5)
    assert later is not None
    assert (later.s_min, later.s_max, later.l_min, later.l_max) == pytest.approx(
        (100.0, 120.0, -1.0, 1.0), abs=1e-6)
    assert (later.t_open, later.t_close) == pytest.approx((2.5, 5.5))
    assert goal_region(goal, ARC, 9.5) is None  # every window closed
    assert goal_region(Goal((timed_only,)), ARC, 0.0) is None
    assert goal_region(None, ARC, 0.0) is None
