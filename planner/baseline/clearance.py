"""Gap between the ego footprint and every target (DP obstacle cost and collision test).

The ego is a box of its length and width turned by its heading relative to the reference line,
θ = atan(l'); its Frenet extents are ``L cosθ + W |sinθ|`` along s and ``L |sinθ| + W cosθ``
across. Each target is its box (eqs. 2-3) predicted as :mod:`planner.obstacles` predicts it
(the proposed planner's prediction) to the time the ego reaches the evaluated station.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.baseline.config import EgoGeometry, ObstacleBuffers
from planner.obstacles import Prediction, boxes_along_path
from planner.records import BoolArray, EgoFrenetState, FloatArray


@dataclass(frozen=True, eq=False)
class Clearance:
    """Per evaluation point: ``gaps`` the box-to-box distance [m] (0 when the bare boxes touch)
    to each obstacle that comes within ``reach`` of some point (the others are left out), and
    ``collision`` whether any target is closer than the buffers."""

    gaps: tuple[FloatArray, ...]
    collision: BoolArray


def ego_half_extents(dl: FloatArray, geometry: EgoGeometry) -> tuple[FloatArray, FloatArray]:
    """Half extents (along s, across) of the ego box at slope ``dl`` (heading atan(l'))."""
    cos_t = 1.0 / np.sqrt(1.0 + np.square(dl))  # cos(atan(l'))
    sin_t = np.abs(dl) * cos_t
    half_s = 0.5 * (geometry.length * cos_t + geometry.width * sin_t)
    half_l = 0.5 * (geometry.length * sin_t + geometry.width * cos_t)
    return half_s, half_l


def clearance(
    s: FloatArray,
    l: FloatArray,
    half_extents: tuple[FloatArray, FloatArray],
    ego: EgoFrenetState,
    prediction: Prediction,
    buffers: ObstacleBuffers,
    reach: float = np.inf,
) -> Clearance:
    """Gaps and collisions of the ego centred at (s, l) with :func:`ego_half_extents`
    ``half_extents``; ``l`` and the extents have any leading shape and a last axis matching
    the stations ``s`` (P,).

    A point collides when the longitudinal gap is below ``buffers.longitudinal(v)`` and the
    lateral gap below ``buffers.lateral`` at the same time (the target box inflated by the
    buffers overlaps the ego box). A target whose longitudinal gap exceeds ``reach`` (and
    the longitudinal buffer) at every point is skipped: it can neither collide nor be
    nearer than ``reach``.
    """
    s = np.asarray(s, dtype=float)
    ego_half_s, ego_half_l = half_extents
    buffer_s = buffers.longitudinal(ego.speed)
    gaps: list[FloatArray] = []
    collision = np.zeros(np.broadcast_shapes(np.shape(l), s.shape), dtype=bool)
    boxes = boxes_along_path(prediction, s, ego)
    for k in range(len(prediction.tracks)):
        s_min, s_max, l_min, l_max = boxes.s_min[k], boxes.s_max[k], boxes.l_min[k], boxes.l_max[k]
        gap_s = np.abs(s - 0.5 * (s_min + s_max)) - (0.5 * (s_max - s_min) + ego_half_s)
        if gap_s.min() >= max(reach, buffer_s):
            continue
        gap_l = np.abs(l - 0.5 * (l_min + l_max)) - (0.5 * (l_max - l_min) + ego_half_l)
        gaps.append(np.hypot(np.maximum(gap_s, 0.0), np.maximum(gap_l, 0.0)))
        collision |= (gap_s < buffer_s) & (gap_l < buffers.lateral)
    return Clearance(gaps=tuple(gaps), collision=collision)
