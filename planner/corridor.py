"""The lateral safety corridor (paper eqs. 11-16), evaluated at the MPC stations.

What is inflated where (so the ego's width is counted once):

* the grid (rough path) treats the ego as a point, so its boxes grow by ``w/2 + margin``;
* the corridor bounds the ego's *centre line before its half width is taken off*: its boxes
  are the real footprint plus the safety margin only, because the MPC rows of eq. 27 subtract
  ``w/2`` themselves (``l_max - w/2``, ``l_min + w/2``).

Away from obstacles the corridor is the lane the rough path is in, widened to every lane
the rough path visits within the lane-change window *ahead* of the station
(:meth:`CorridorConfig.window` W, a few seconds of travel), so a lane change has room to
start early. Two rules then keep the corridor centre, the MPC reference, from moving faster
than one lane width per window:

* taper (:func:`taper_bounds`): where a bound moves inward (the lane the path leaves, past
  the station where it leaves it) it does not step but withdraws at ``2 * lane_width / W``;
* centred on the ego (:func:`centre_on_ego`): the corridor is shifted sideways so its centre
  at the ego is the ego, the shift shrinking at ``lane_width / W``. This keeps the corridor
  continuous in time while the ego crosses a lane line. Counting the lane of the ego's centre
  as visited instead collapses the corridor to one lane the instant that centre crosses the
  line on the way back and asks for the rest of the return within a few metres; and a
  corridor spanning two lanes from the ego on puts the reference on the lane line, 1.75 m
  beside a car that has not started its lane change yet.

Obstacle updates (eqs. 15-16) then cut the shaped corridor, so neither rule ever widens it
into a target's box. ``window`` = 0 leaves the plain lane corridor with steps.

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
    """Lane bounds at ``stations`` spanning the lane of the path at the station and every lane
    visited by the samples at most ``window`` metres ahead of it (no taper yet).

    Bounds are clipped to the road edges.
    """
    centers = np.asarray(lanes.lane_centers, dtype=float)
    lane = lane_index(sample_l, lanes)
    ahead = sample_s[None, :] - stations[:, None]
    near = (ahead >= 0.0) & (ahead <= window)
    lo_lane = np.where(near, lane[None, :], len(centers)).min(axis=1)
    hi_lane = np.where(near, lane[None, :], -1).max(axis=1)
    own = lane_index(np.interp(stations, sample_s, sample_l), lanes)
    lo_lane = np.minimum(lo_lane, own)
    hi_lane = np.maximum(hi_lane, own)
    half = 0.5 * lanes.lane_width
    l_min = np.maximum(centers[lo_lane] - half, lanes.l_right)
    l_max = np.minimum(centers[hi_lane] + half, lanes.l_left)
    return l_min, l_max


def centre_on_ego(
    stations: FloatArray,
    l_min: FloatArray,
    l_max: FloatArray,
    ego_l: float,
    lanes: LaneLayout,
    rate: float,
) -> tuple[FloatArray, FloatArray]:
    """The corridor shifted sideways so that its centre at the ego's station (``stations[0]``)
    is the ego, the shift shrinking by ``rate`` metres per metre ahead; clipped to the road.

    The corridor keeps its width while shifted, so the ego is always inside it at its own
    station, and the MPC reference (the centre) starts at the ego and moves away from it at
    most ``rate`` per metre instead of stepping to the middle of a two-lane corridor.
    """
    offset = ego_l - 0.5 * (float(l_min[0]) + float(l_max[0]))
    shift = np.sign(offset) * np.maximum(abs(offset) - rate * (stations - stations[0]), 0.0)
    return (np.clip(l_min + shift, lanes.l_right, lanes.l_left),
            np.clip(l_max + shift, lanes.l_right, lanes.l_left))


def taper_bounds(
    stations: FloatArray, l_min: FloatArray, l_max: FloatArray, slope: float
) -> tuple[FloatArray, FloatArray]:
    """Bounds that move inward along s at most ``slope`` metres per metre.

    Going forward, ``l_max`` may drop and ``l_min`` may rise by at most ``slope * Δs`` per
    step (they may widen at once); the result is never narrower than the input.
    """
    lo, hi = l_min.copy(), l_max.copy()
    steps = slope * np.diff(stations)
    for j, step in enumerate(steps, start=1):
        hi[j] = max(hi[j], hi[j - 1] - step)
        lo[j] = min(lo[j], lo[j - 1] + step)
    return lo, hi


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
    """Algorithm 1, line 4: l_min / l_max at ``stations`` (equally spaced, the MPC's Δs,
    starting at the ego), with the lanes the rough path visits within ``window`` metres ahead
    merged in, anchored on the ego and tapered (see the module docstring;
    :meth:`CorridorConfig.window`). ``window`` = 0 gives the rough path's own lane with steps.
    """
    order = np.argsort(rough.s, kind="stable")
    l_min, l_max = lane_corridor(stations, rough.s[order], rough.l[order], lanes, window)
    if window > 0.0:
        rate = lanes.lane_width / window
        l_min, l_max = taper_bounds(stations, l_min, l_max, 2.0 * rate)
        l_min, l_max = centre_on_ego(stations, l_min, l_max, ego.l, lanes, rate)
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
