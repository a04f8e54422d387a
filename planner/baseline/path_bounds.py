"""Path bounds of the baseline (Apollo ``path_bounds_decider``), the QP's l constraints.

At every QP station the ego centre must stay ``half width + road_buffer`` inside the road
edges and, for each target whose box (eqs. 2-3, predicted to the ego's arrival time and
stretched by the ego's half length plus the longitudinal buffer) covers the station, ``half
width + lateral buffer`` clear of it, on the side the DP path passes that target (the sign of
the mean DP offset from the target centre over the stations it covers, Apollo's nudge
decision). Station 0 is widened to contain the ego's own l (the QP pins it there anyway).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.baseline.config import BaselineConfig
from planner.obstacles import Prediction, boxes_along_path
from planner.records import Corridor, FloatArray, PlanningInput


@dataclass(frozen=True, eq=False)
class PathBounds:
    """Bounds ``lower <= l <= upper`` on the ego centre at stations ``s``; ``pass_left[o]``
    is the side chosen for obstacle o (None when it covers no station)."""

    s: FloatArray
    lower: FloatArray
    upper: FloatArray
    pass_left: tuple[bool | None, ...]
    half_width: float

    def corridor(self) -> Corridor:
        """The free space the bounds leave (the ego half width added back, as
        :class:`planner.records.Corridor` holds it)."""
        return Corridor(
            s=self.s, l_min=self.lower - self.half_width, l_max=self.upper + self.half_width
        )


def path_bounds(
    s: FloatArray, dp_l: FloatArray, inp: PlanningInput, config: BaselineConfig
) -> PathBounds:
    """Bounds at stations ``s`` (N,), passing each target on the side of ``dp_l`` (N,)."""
    half = 0.5 * config.ego.width
    n = len(s)
    lower = np.full(n, inp.lanes.l_right + config.bounds.road_buffer + half)
    upper = np.full(n, inp.lanes.l_left - config.bounds.road_buffer - half)
    sides: list[bool | None] = []
    boxes = boxes_along_path(
        Prediction.of(inp.obstacles, inp.lanes, config.prediction),
        s,
        inp.ego,
        inflate_s=0.5 * config.ego.length + config.buffers.longitudinal(inp.ego.speed),
        inflate_l=half + config.buffers.lateral,
    )
    for k in range(len(inp.obstacles)):
        box_lo, box_hi = boxes.l_min[k], boxes.l_max[k]
        covered = (s >= boxes.s_min[k]) & (s <= boxes.s_max[k])
        if not covered.any():
            sides.append(None)
            continue
        centre = 0.5 * (box_lo + box_hi)
        left = bool(np.mean(dp_l[covered] - centre[covered]) >= 0.0)
        sides.append(left)
        if left:
            lower = np.where(covered, np.maximum(lower, box_hi), lower)
        else:
            upper = np.where(covered, np.minimum(upper, box_lo), upper)
    lower[0] = min(lower[0], inp.ego.l)
    upper[0] = max(upper[0], inp.ego.l)
    return PathBounds(s=s, lower=lower, upper=upper, pass_left=tuple(sides), half_width=half)
