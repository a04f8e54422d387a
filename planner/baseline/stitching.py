"""Apollo's trajectory stitching, in the station domain.

Apollo does not replan from the measured vehicle state every cycle: while the vehicle stays
close to the last trajectory (``FLAGS_replan_lateral_distance_threshold``, 0.5 m) the new plan
starts from the last trajectory's state at the matched point, so consecutive plans continue
one another instead of restarting from a state that tracking errors keep perturbing. Here the
matched point is the ego's station on the previous plan's path, whose state is evaluated
exactly for a piecewise-constant l''' (the QP's path): l + l'σ + l''σ²/2 + l'''σ³/6.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from planner.baseline.config import StitchingConfig
from planner.records import PlanningInput, RefinedPath


def state_on_path(path: RefinedPath, s: float) -> tuple[float, float, float]:
    """(l, l', l'') of ``path`` at station ``s`` (inside it), integrating the jerk exactly."""
    k = int(np.clip(np.searchsorted(path.s, s, side="right") - 1, 0, len(path.s) - 1))
    sigma = s - float(path.s[k])
    l, dl, ddl, dddl = (float(a[k]) for a in (path.l, path.dl, path.ddl, path.dddl))
    return (
        l + dl * sigma + ddl * sigma**2 / 2.0 + dddl * sigma**3 / 6.0,
        dl + ddl * sigma + dddl * sigma**2 / 2.0,
        ddl + dddl * sigma,
    )


def stitched_input(inp: PlanningInput, config: StitchingConfig) -> tuple[PlanningInput, bool]:
    """``inp`` with the ego's (l, l', l'') replaced by the previous plan's at the ego's station
    when that plan covers it and lies within ``lateral_threshold``; and whether it did."""
    previous = inp.previous
    if not config.enabled or previous is None or len(previous.path.s) < 2:
        return inp, False
    path = previous.path
    if not path.s[0] <= inp.ego.s <= path.s[-1]:
        return inp, False
    l, dl, ddl = state_on_path(path, inp.ego.s)
    if abs(l - inp.ego.l) > config.lateral_threshold:
        return inp, False
    return replace(inp, ego=replace(inp.ego, l=l, dl=dl, ddl=ddl)), True
