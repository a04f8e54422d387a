"""Goal-directed lane choice, shared by both planners (not in the paper).

The paper keeps the ego on its reference lane: C_p of eq. 7 charges every cell by its offset
to the reference lane centre ``l_0`` (``penalty_center`` on it, ``penalty_left`` left of it,
``penalty_right`` right of it), so the rough path leaves that lane only to pass a target and
returns to it afterwards; the baseline's DP (``l_cost``, ``end_l_cost``) and its no-passing-
on-the-right rule pull towards the same ``reference_l``. A run with a goal in another lane
(a CommonRoad planning problem) then drives past the goal.

With a goal (:class:`planner.records.GoalRegion`, ``PlanningInput.goal``), while the goal is
ahead within :attr:`planner.config.GoalConfig.lane_distance`, :func:`goal_layout` makes the
goal's lane the reference lane of the cycle: in eq. 7 ``l_0`` becomes that lane's centre, so
every station outside it costs ``penalty_left`` (or ``penalty_right``, below) instead of
``penalty_center``, and the cheapest rough path changes into it wherever the
occupancy leaves a gap; a slower car in the goal's lane is passed on its left and the path
returns to the goal's lane after it, as eq. 7 makes it do for the reference lane. Passing
on the right stays refused right of the lower of the goal's lane and the ego's own reference
lane: the proposed planner charges ``penalty_right`` only there
(:func:`planner.dijkstra.cell_penalty`'s ``right_l0``), the baseline's right-pass rule
starts there (:func:`planner.baseline.dp_path.right_pass_limit`'s ``reference``), so a goal
to the left is no licence to pass on the right. Without a goal, or with the goal's lane the
reference lane, the layout is the caller's, unchanged.
"""

from __future__ import annotations

import functools
from dataclasses import replace

from planner.config import GoalConfig
from planner.records import EgoFrenetState, GoalRegion, LaneLayout, PlanningInput


def goal_lane(lanes: LaneLayout, l_min: float, l_max: float) -> float:
    """The centre of the lane a goal at offsets ``[l_min, l_max]`` lies in: the reference
    lane when its centre is within them, else the lane centre within them nearest to the
    reference lane, else (no centre within them) the lane centre nearest to their middle."""
    centres = lanes.lane_centers or (lanes.reference_l,)
    inside = [c for c in centres if l_min <= c <= l_max]
    if lanes.reference_l in inside:
        return lanes.reference_l
    if inside:
        return min(inside, key=lambda c: abs(c - lanes.reference_l))
    middle = 0.5 * (l_min + l_max)
    return min(centres, key=lambda c: abs(c - middle))


@functools.lru_cache(maxsize=64)
def goal_lanes(lanes: LaneLayout, l_min: float, l_max: float) -> LaneLayout:
    """``lanes`` with the lane of a goal at offsets ``[l_min, l_max]`` (:func:`goal_lane`) as
    the reference lane; ``lanes`` itself where that is its reference lane already. Cached:
    the layout and the goal's offsets stay the same from cycle to cycle."""
    centre = goal_lane(lanes, l_min, l_max)
    return lanes if centre == lanes.reference_l else replace(lanes, reference_l=centre)


def goal_active(ego: EgoFrenetState, goal: GoalRegion, config: GoalConfig) -> bool:
    """Whether the goal steers the lane choice this cycle: its first station within
    ``lane_distance`` ahead of the ego (or behind it), its last one not yet passed, and its
    time window not yet closed."""
    return (
        config.lane_distance > 0.0
        and goal.s_min - ego.s <= config.lane_distance
        and ego.s <= goal.s_max
        and goal.t_close >= 0.0
    )


def goal_layout(inp: PlanningInput, config: GoalConfig) -> LaneLayout:
    """The lane layout the planner plans on: ``inp.lanes`` with the goal's lane as its
    reference lane while the goal is active (:func:`goal_active`, :func:`goal_lanes`), else
    ``inp.lanes`` itself."""
    goal = inp.goal
    if goal is None or not goal_active(inp.ego, goal, config):
        return inp.lanes
    return goal_lanes(inp.lanes, goal.l_min, goal.l_max)


def goal_input(inp: PlanningInput, config: GoalConfig) -> PlanningInput:
    """``inp`` on :func:`goal_layout`'s lanes (``inp`` itself where they are its own)."""
    lanes = goal_layout(inp, config)
    return inp if lanes is inp.lanes else replace(inp, lanes=lanes)
