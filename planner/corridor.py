"""The lateral safety corridor (paper eqs. 11-16), evaluated at the MPC stations.

What is inflated where (so the ego's width is counted once):

* the grid (rough path) treats the ego as a point, so its boxes grow by ``w/2 + margin``;
* the corridor bounds the ego's *centre line before its half width is taken off*: its boxes
  are the real footprint plus the safety margin only, because the MPC rows of eq. 27 subtract
  ``w/2`` themselves (``l_max - w/2``, ``l_min + w/2``).

Away from obstacles the corridor is the lane the rough path is in, widened to all lanes the
rough path (and the ego's own start position) visits within the lane-change window
(:meth:`CorridorConfig.window`, a few seconds of travel), so
a lane change has room to spread. Obstacle updates (eqs. 15-16) then cut it.

The station range of an obstacle (eq. 14's ``idx_s .. idx_e``, nearest stations to
``s_min`` / ``s_max``) is taken as the stations whose half-step cell overlaps the box, which
for a static box is the same set; for a moving target the box is the one at the ego's arrival
time at each station.
"""

from __future__ import annotations

import numpy as np

from planner.config import SafetyConfig
from planner.obstacles import boxes_along_path
from planner.occupancy import station_overlap
from planner.records import (
    Corridor,
    EgoFrenetState,
    FloatArray,
    LaneLayout,
    ObstacleTrack,
    RoughPath,
)


def lane_index(l: FloatArray, lanes: LaneLayout) -> np.ndarray:
    """Index (into ``lanes.lane_centers``) of the lane nearest to each offset ``l``."""
    centers = np.asarray(lanes.lane_centers, dtype=float)
    return np.abs(np.asarray(l, dtype=float)[..., None] - centers).argmin(axis=-1)


def lane_corridor(
    stations: FloatArray,
    sample_s: FloatArray,
    sample_l: FloatArray,
    lanes: LaneLayout,
    window: float,
) -> tuple[FloatArray, FloatArray]:
    """Lane bounds at ``stations`` spanning every lane visited by the samples within ``window``.

    Bounds are clipped to the road edges.
    """
    centers = np.asarray(lanes.lane_centers, dtype=float)
    lane = lane_index(sample_l, lanes)
    near = np.abs(stations[:, None] - sample_s[None, :]) <= window
    lo_lane = np.where(near, lane[None, :], len(centers)).min(axis=1)
    hi_lane = np.where(near, lane[None, :], -1).max(axis=1)
    own = lane_index(np.interp(stations, sample_s, sample_l), lanes)
    lo_lane = np.minimum(lo_lane, own)
    hi_lane = np.maximum(hi_lane, own)
    half = 0.5 * lanes.lane_width
    l_min = np.maximum(centers[lo_lane] - half, lanes.l_right)
    l_max = np.minimum(centers[hi_lane] + half, lanes.l_left)
    return l_min, l_max


def pass_left(path_l: FloatArray, covered: np.ndarray, obstacle_l: FloatArray) -> bool:
    """Eq. 13's side test: the rough path's mean offset at the first and last covered station
    against the obstacle centre there; True = the path passes left of (above) it."""
    idx = np.flatnonzero(covered)
    ends = idx[[0, -1]]
    return bool(path_l[ends].mean() >= obstacle_l[ends].mean())


def build_corridor(
    stations: FloatArray,
    rough: RoughPath,
    ego: EgoFrenetState,
    obstacles: tuple[ObstacleTrack, ...],
    lanes: LaneLayout,
    window: float,
    safety: SafetyConfig,
) -> Corridor:
    """Algorithm 1, line 4: l_min / l_max at ``stations`` (equally spaced, the MPC's Δs),
    with lanes visited by the rough path within ``window`` metres merged in
    (:meth:`CorridorConfig.window`; 0 gives the rough path's own lane only)."""
    sample_s = np.concatenate(([ego.s], rough.s))
    sample_l = np.concatenate(([ego.l], rough.l))
    order = np.argsort(sample_s, kind="stable")
    sample_s, sample_l = sample_s[order], sample_l[order]
    l_min, l_max = lane_corridor(stations, sample_s, sample_l, lanes, window)
    if not obstacles:
        return Corridor(s=stations, l_min=l_min, l_max=l_max)
    path_l = np.interp(stations, rough.s, rough.l)
    ds = float(stations[1] - stations[0]) if stations.size > 1 else 1.0
    boxes = boxes_along_path(
        obstacles,
        stations,
        ego,
        inflate_s=safety.longitudinal_margin(ego.speed),
        inflate_l=safety.lateral_margin,
    )
    covered = station_overlap(stations, ds, boxes)
    covered &= (boxes.l_max > lanes.l_right) & (boxes.l_min < lanes.l_left)
    for k in range(len(obstacles)):
        if not covered[k].any():
            continue
        centre = 0.5 * (boxes.l_min[k] + boxes.l_max[k])
        cov = covered[k]
        if pass_left(path_l, cov, centre):
            l_min[cov] = np.maximum(l_min[cov], boxes.l_max[k, cov])  # eq. 15
        else:
            l_max[cov] = np.minimum(l_max[cov], boxes.l_min[k, cov])  # eq. 16
    return Corridor(s=stations, l_min=l_min, l_max=l_max)
