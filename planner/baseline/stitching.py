"""Trajectory stitching for the baseline: the proposed planner's rule, applied to the input.

Apollo does not replan from the measured vehicle state every cycle: while the vehicle stays
close to the last trajectory (its ``FLAGS_replan_lateral_distance_threshold``, 0.5 m) the new
plan starts from the last trajectory's state at the matched point. The baseline uses the
proposed planner's rule for this (:func:`planner.stitching.anchored_start`, 0.3 m and 0.03 in
l'), so that both planners are compared with the same replanning: the plan starts at the
station of its 0.5 m road grid at or behind the ego, from the previous plan's state there
(or the measured state carried back to it), which replaces the ego's (l, l', l'') in the
input the DP and the QP start from.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from planner.config import StitchConfig
from planner.records import PlanningInput
from planner.stitching import StartState, anchored_start


@dataclass(frozen=True)
class StitchedInput:
    """The input with the ego's (l, l', l'') replaced by the plan's ``start`` state (at
    ``start.s``; the ego's ``s`` is kept: the targets are predicted from the ego's real
    position)."""

    inp: PlanningInput
    start: StartState


def stitched_input(inp: PlanningInput, config: StitchConfig, ds: float) -> StitchedInput:
    """``inp`` with the start state of :func:`planner.stitching.anchored_start` on the road
    grid of step ``ds``."""
    start = anchored_start(inp.ego, inp.previous, ds, config)
    l, dl, ddl = (float(v) for v in start.x)
    return StitchedInput(replace(inp, ego=replace(inp.ego, l=l, dl=dl, ddl=ddl)), start)
