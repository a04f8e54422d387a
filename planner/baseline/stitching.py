"""Apollo's trajectory stitching, in the station domain.

Apollo does not replan from the measured vehicle state every cycle: while the vehicle stays
close to the last trajectory (``FLAGS_replan_lateral_distance_threshold``, 0.5 m) the new plan
starts from the last trajectory's state at the matched point, so consecutive plans continue
one another instead of restarting from a state that tracking errors keep perturbing. Here the
matched point is the ego's station on the previous plan's path, whose state is evaluated
exactly for a piecewise-constant l''' (the QP's path) by the proposed planner's
:func:`planner.stitching.path_state`.
"""

from __future__ import annotations

from dataclasses import replace

from planner.baseline.config import StitchingConfig
from planner.records import PlanningInput
from planner.stitching import path_state


def stitched_input(inp: PlanningInput, config: StitchingConfig) -> tuple[PlanningInput, bool]:
    """``inp`` with the ego's (l, l', l'') replaced by the previous plan's at the ego's station
    when that plan covers it and lies within ``lateral_threshold``; and whether it did."""
    previous = inp.previous
    if not config.enabled or previous is None:
        return inp, False
    state = path_state(previous.path, inp.ego.s)
    if state is None:
        return inp, False
    l, dl, ddl = (float(v) for v in state)
    if abs(l - inp.ego.l) > config.lateral_threshold:
        return inp, False
    return replace(inp, ego=replace(inp.ego, l=l, dl=dl, ddl=ddl)), True
