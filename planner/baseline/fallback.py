"""What the baseline returns when it cannot make a fresh plan.

* ``fallback`` (QP infeasible or failed): the previous plan's path resampled at this cycle's
  stations when it still reaches ``min_cover`` ahead of the ego (the proposed planner's
  :func:`planner.fallback.resample_previous`), else a keep-lane path.
* ``blocked`` (no collision-free DP path): the keep-lane path and a stop point
  ``stop_buffer`` before its first conflict with a target.

The keep-lane path is a quintic from the ego's (l, l', l'') to the centre of the lane the ego
is in (the nearest centre) with l' = l'' = 0, reached after
``max(v · keep_lane_time, keep_lane_min_length)``, then straight.
"""

from __future__ import annotations

import numpy as np

from planner.baseline.clearance import clearance, ego_half_extents
from planner.baseline.config import BaselineConfig
from planner.baseline.quintic import evaluate, quintic_coefficients
from planner.obstacles import Prediction
from planner.records import FloatArray, PlanningInput, RefinedPath


def keep_lane_path(s: FloatArray, inp: PlanningInput, config: BaselineConfig) -> RefinedPath:
    """The keep-lane path at stations ``s``, from the ego's (l, l', l'') at ``s[0]``."""
    ego, lanes, fb = inp.ego, inp.lanes, config.fallback
    length = max(ego.speed * fb.keep_lane_time, fb.keep_lane_min_length)
    centres = np.asarray(lanes.lane_centers or (lanes.reference_l,), dtype=float)
    target = float(centres[np.argmin(np.abs(centres - ego.l))])
    coeffs = quintic_coefficients((ego.l, ego.dl, ego.ddl), (target, 0.0, 0.0), length)
    sigma = np.clip(np.asarray(s, dtype=float) - s[0], 0.0, length)
    inside = sigma < length
    l, dl, ddl, dddl = (evaluate(coeffs, sigma, k) for k in range(4))
    return RefinedPath(
        s=s, l=np.where(inside, l, target), dl=dl * inside, ddl=ddl * inside, dddl=dddl * inside
    )


def first_conflict_s(
    s: FloatArray, l: FloatArray, dl: FloatArray, inp: PlanningInput, config: BaselineConfig
) -> float | None:
    """The first station at which the ego on (l, l') collides with a target, or None."""
    extents = ego_half_extents(dl, config.ego)
    prediction = Prediction.of(inp.obstacles, inp.lanes, config.prediction)
    hit = clearance(s, l, extents, inp.ego, prediction, config.buffers).collision
    index = np.flatnonzero(hit)
    return float(s[index[0]]) if index.size else None
