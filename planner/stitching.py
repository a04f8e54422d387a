"""Consistency between planning cycles: where the next plan starts (Apollo-style stitching).

The planner replans every cycle. Starting each plan from the measured ego state feeds the
car's cycle-to-cycle wobble of l' and l'' (side slip, yaw-rate noise) straight back into the
plan's start, so consecutive plans jitter. The rule used instead:

* if the ego is close to the previous plan at its own ``s`` (lateral offset within
  ``StitchConfig.lateral_tolerance`` and l' within ``heading_tolerance``), the new plan starts
  from the previous plan's state (l, l', l'') at that ``s``: the plans join without a jump and
  the driver keeps correcting the small deviation it already had;
* otherwise (first cycle, a fallback the ego did not follow, a deviation larger than the
  tolerance) it starts from the measured state.

The previous plan's state between its stations is exact: the MPC path is a triple integrator
with constant l''' on each step (eq. 23 with the partial step σ).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.config import StitchConfig
from planner.mpc import system_matrices
from planner.records import EgoFrenetState, FloatArray, Plan, RefinedPath


@dataclass(frozen=True, eq=False)
class StartState:
    """The MPC start state x_start = (l, l', l'') and whether it came from the previous plan."""

    x: FloatArray
    stitched: bool


def path_state(path: RefinedPath, s: float) -> FloatArray | None:
    """``(l, l', l'')`` of ``path`` at station ``s`` (eq. 23 over the partial step from the
    station before ``s``), or None when ``s`` lies outside the path."""
    if path.s.size < 2 or not path.s[0] <= s <= path.s[-1]:
        return None
    k = min(int(np.searchsorted(path.s, s, side="right")) - 1, path.s.size - 2)
    A, B = system_matrices(s - float(path.s[k]))
    x = np.array([path.l[k], path.dl[k], path.ddl[k]])
    return A @ x + B * float(path.dddl[k])


def start_state(ego: EgoFrenetState, previous: Plan | None, config: StitchConfig) -> StartState:
    """The stitching rule of the module docstring."""
    measured = np.array([ego.l, ego.dl, ego.ddl])
    if previous is None or not config.enabled:
        return StartState(measured, stitched=False)
    planned = path_state(previous.path, ego.s)
    if (
        planned is None
        or abs(planned[0] - ego.l) > config.lateral_tolerance
        or abs(planned[1] - ego.dl) > config.heading_tolerance
    ):
        return StartState(measured, stitched=False)
    return StartState(planned, stitched=True)
