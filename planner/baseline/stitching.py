"""Trajectory stitching for the baseline: the proposed planner's rule, applied to the input.

Apollo does not replan from the measured vehicle state every cycle: while the vehicle stays
close to the last trajectory (its ``FLAGS_replan_lateral_distance_threshold``, 0.5 m) the new
plan starts from the last trajectory's state at the matched point. The baseline uses the
proposed planner's rule for this (:func:`planner.stitching.start_state`, 0.3 m and 0.03 in
l'), so that both planners are compared with the same replanning; here it replaces the ego's
(l, l', l'') in the input the DP and the QP start from.
"""

from __future__ import annotations

from dataclasses import replace

from planner.config import StitchConfig
from planner.records import PlanningInput
from planner.stitching import start_state


def stitched_input(inp: PlanningInput, config: StitchConfig) -> tuple[PlanningInput, bool]:
    """``inp`` with the ego's (l, l', l'') replaced by the previous plan's at the ego's station
    when :func:`planner.stitching.start_state` says so; and whether it did."""
    start = start_state(inp.ego, inp.previous, config)
    if not start.stitched:
        return inp, False
    l, dl, ddl = (float(v) for v in start.x)
    return replace(inp, ego=replace(inp.ego, l=l, dl=dl, ddl=ddl)), True
