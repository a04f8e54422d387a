"""The Frenet grid of eq. (1) with adaptive resolution.

The grid is anchored to the road like the MPC stations: station 0 is the plan's start
station, the road-grid station at or behind the ego (:func:`planner.stitching.anchored_start`).
Laterally it spans the positions of the ego's centre that keep its body on the drivable
road, ``[l_right + w/2, l_left - w/2]``, aligned so that the reference lane centre ``l_0`` is
a cell: ``l(j) = l_0 + (n_left - j) dl`` for ``j = 0 .. n_left + n_right`` (eq. 1 with
0-based ``j``; index 0 is the leftmost cell, so moving left means a smaller ``j`` as in
eq. 6).

Mode ``"fine"`` when some target box (inflated by half the ego width plus the safety margin)
overlaps a station of the grid, or when the ego is not in its reference lane (the return
after an overtake is a manoeuvre, not cruising: its rough path must start where the ego is);
otherwise ``"cruise"``: the single lateral cell ``l_0`` with ``dl = 0``.

The longitudinal step follows the MPC step (:meth:`planner.config.GridConfig.step`) and is
shortened where a target's inflated box would otherwise be too short for it
(:func:`covering_step`).
"""

from __future__ import annotations

import math

import numpy as np

from planner.config import EgoGeometry, GridConfig, SafetyConfig
from planner.obstacles import Prediction, arrival_speed
from planner.occupancy import GridBoxes
from planner.records import (
    EgoFrenetState,
    FloatArray,
    Grid,
    LaneLayout,
    ObstacleTrack,
    PlannerInputError,
)

_EPS = 1e-9


def grid_stations(s0: float, ds: float, length: float) -> FloatArray:
    """Eq. 1, first line: ``s(i) = s0 + i ds`` for ``i = 0 .. ceil(length / ds)``."""
    n = math.ceil(length / ds - _EPS)
    return s0 + ds * np.arange(n + 1, dtype=float)


def lateral_cells(lanes: LaneLayout, dl: float, ego_width: float) -> FloatArray:
    """Eq. 1, second line: cell centres from the left road edge to the right one (descending).

    Raises :class:`PlannerInputError` if the ego does not fit on the road.
    """
    lo = lanes.l_right + 0.5 * ego_width
    hi = lanes.l_left - 0.5 * ego_width
    l0 = lanes.reference_l
    if not lo - _EPS <= l0 <= hi + _EPS:
        raise PlannerInputError(
            f"LaneLayout.reference_l ({l0}) leaves no room for the ego (width {ego_width}) "
            f"between the road edges {lanes.l_right} and {lanes.l_left}"
        )
    n_left = math.floor((hi - l0) / dl + _EPS)
    n_right = math.floor((l0 - lo) / dl + _EPS)
    return l0 + dl * (n_left - np.arange(n_left + n_right + 1, dtype=float))


def covering_step(
    obstacles: tuple[ObstacleTrack, ...], ego: EgoFrenetState, inflate_s: float
) -> float:
    """Largest grid step [m] at which no target's inflated box falls between stations.

    The cells ``s_i ± ds/2`` tile the s axis, so a box seen at one fixed position always
    overlaps some cell (eq. 4). Two things can still go wrong with a coarse step:

    * resolution: a box shorter than ``ds`` may contain no station at all, only cell edges;
      hence ``ds <= L`` with ``L = length + 2 inflate_s`` the inflated box length;
    * relative motion: the box is taken at the ego's arrival time at each station (eq. 2-3
      with the constant-velocity prediction), so from one station to the next it moves by
      ``ds vs / v`` while the station moves by ``ds``. The cell then slides over the box by
      ``ds |1 - vs / v|``; the overlap test of eq. 4 is strict on both sides, so the box can
      only be skipped when that slide reaches ``ds + L`` (an oncoming target, ``vs < 0``, or
      one pulling away at more than twice the ego speed). Keeping the slide within ``L``
      leaves a strict margin of one cell: ``ds |1 - vs / v| <= L``.

    Both together: ``ds <= L / max(1, |1 - vs / v|)`` for every target. Returns ``inf`` when
    there are no obstacles.
    """
    speed = arrival_speed(ego)
    cap = math.inf
    for track in obstacles:
        length = track.length + 2.0 * inflate_s
        cap = min(cap, length / max(1.0, abs(1.0 - track.vs / speed)))
    return cap


def build_grid(
    ego: EgoFrenetState,
    prediction: Prediction,
    lanes: LaneLayout,
    length: float,
    ds: float,
    grid: GridConfig,
    safety: SafetyConfig,
    geometry: EgoGeometry,
    s0: float | None = None,
) -> Grid:
    """Algorithm 1, lines 1-2: the adaptive grid over ``length`` metres from station ``s0``
    (the ego's ``s`` when None) and its occupancy by the targets of ``prediction``.

    ``ds`` is the nominal longitudinal step (:meth:`GridConfig.step` of the cycle's MPC
    step); it is shortened to :func:`covering_step` when a target box needs it, but not below
    ``GridConfig.ds_min``. The grid's obstacle boxes are inflated by ``w/2 + lateral_margin``
    laterally and by the speed-dependent longitudinal margin
    (:meth:`SafetyConfig.longitudinal_margin`) longitudinally, because the rough path treats
    the ego as a point.
    """
    if not (math.isfinite(ds) and ds > 0.0):
        raise PlannerInputError(f"grid step ds is {ds!r}; expected a finite number > 0")
    inflate_s = safety.longitudinal_margin(ego.speed)
    ds = max(min(ds, covering_step(prediction.tracks, ego, inflate_s)), grid.ds_min)
    s = grid_stations(ego.s if s0 is None else s0, ds, length)
    inflate_l = 0.5 * geometry.width + safety.lateral_margin
    boxes = GridBoxes(s, ds, prediction, ego, (inflate_s, inflate_l), lanes)
    in_reference_lane = abs(ego.l - lanes.reference_l) < 0.5 * lanes.lane_width
    if in_reference_lane and not boxes.seen.any():
        l0 = np.array([lanes.reference_l])
        return Grid(s=s, l=l0, ds=ds, dl=0.0, occupied=np.zeros((s.size, 1), dtype=bool),
                    mode="cruise", seen=boxes.seen)
    l = lateral_cells(lanes, grid.dl, geometry.width)
    return Grid(s=s, l=l, ds=ds, dl=grid.dl, occupied=boxes.occupancy(l, grid.dl),
                mode="fine", seen=boxes.seen)
