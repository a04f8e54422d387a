"""The lateral safety corridor (paper eqs. 11-16), evaluated at the MPC stations.

What is inflated where (so the ego's width is counted once):

* the grid (rough path) treats the ego as a point, so its boxes grow by ``w/2 + margin``;
* the corridor bounds the ego's *centre line before its half width is taken off*: its boxes
  are the real footprint plus the safety margin only, because the MPC rows of eq. 27 subtract
  ``w/2`` themselves (``l_max - w/2``, ``l_min + w/2``).

Away from obstacles the corridor is the lane the rough path is in, widened to every lane
the rough path visits within the lane-change window *ahead* of the station
(:meth:`CorridorConfig.window` W, a few seconds of travel), so a lane change has room to
start early. That target corridor steps where lanes join or leave it, and its centre is the
MPC reference: a step of it right at the ego asks for a lane change within a few metres.
Two corridors are therefore shaped from it (:func:`rate_limited_bounds`), both starting at
the ego's station from the ego's footprint (centre +- half width):

* the constraint corridor (``l_min``, ``l_max``, eq. 27) also holds the whole target
  corridor at the ego's station, widens at once where the target corridor widens (a lane
  change is never held back by it, the ego always starts inside it) and moves inward by at
  most ``lane_width / W`` per metre: half the rate of the reference corridor's bounds, so the
  centre that the path follows never has the lane bound it is leaving catch up with it;
* the reference corridor moves inward by at most ``2 * lane_width / W`` per metre and widens
  at that same limited rate too, and after the obstacle cuts
  it also narrows ahead of every inward step at that rate (:func:`anticipated_bounds`: a
  target's cut shows in the reference before the target is reached); its centre, clipped
  into the constraint corridor, is the MPC reference ``l_ref``. So the reference starts at
  the ego and moves toward the target corridor's centre by at most one lane width in about
  half a window instead of stepping (a lane the ego is leaving is released gradually).

Ahead of the ego the reference is bound to the lanes, never to the ego's position, so a car
that drifts inside its lane is pulled back to the lane centre rather than followed. This
reference is a documented departure from the paper's pointwise ``(l_min + l_max) / 2``;
``window`` = 0 restores the paper's corridor and reference exactly.

Obstacle updates (eqs. 15-16) then cut the shaped corridor, so neither rule ever widens it
into a target's box. ``window`` = 0 leaves the plain lane corridor with steps.

The station range of an obstacle (eq. 14's ``idx_s .. idx_e``, nearest stations to
``s_min`` / ``s_max``) is taken as the stations whose half-step cell overlaps the box, which
for a static box is the same set; for a moving target the box is the one at the ego's arrival
time at each station.
"""

from __future__ import annotations

import numpy as np

from planner import compiled
from planner.compiled import address, row_addresses
from planner.config import SafetyConfig
from planner.obstacles import Prediction, arrival_speed, boxes_along_path
from planner.occupancy import station_overlap
from planner.records import (
    BoolArray,
    Corridor,
    CorridorShape,
    EgoFrenetState,
    FloatArray,
    IntArray,
    LaneLayout,
    RoughPath,
)

_MIN_CLOSING = 1e-3  # [-] a target this close to the ego's speed is treated as never met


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
    reach: float = 0.0,
) -> tuple[FloatArray, FloatArray]:
    """Target lane bounds at ``stations``: the lane of the path at the station and every lane
    visited by the samples at most ``window`` metres ahead of it or ``reach`` metres either
    side of it, clipped to the road.

    ``reach`` is how far the MPC rows that use a station's bounds reach (eq. 27: the ego's
    front and rear at the steps ``ceil(d / Δs)`` stations away): a station must hold every
    lane the rough path is in over that stretch, or where the rough path crosses a lane line
    between two stations the lanes on either side would not overlap and no path could follow
    it (with the paper's corridor, ``window`` = 0, every bench situation failed so)."""
    centers = np.asarray(lanes.lane_centers, dtype=float)
    lane = lane_index(sample_l, lanes)
    own = lane_index(np.interp(stations, sample_s, sample_l), lanes)
    lo_lane, hi_lane = lane_span(stations, sample_s, lane, own, reach, max(window, reach),
                                 len(centers))
    half = 0.5 * lanes.lane_width
    return (np.maximum(centers[lo_lane] - half, lanes.l_right),
            np.minimum(centers[hi_lane] + half, lanes.l_left))


def lane_span_numpy(
    stations: FloatArray, sample_s: FloatArray, lane: IntArray, own: IntArray, reach: float,
    far: float, count: int,
) -> tuple[IntArray, IntArray]:
    """The smallest and largest ``lane`` of the samples ``-reach .. far`` metres from each
    station (``count`` / -1 where there is none), joined with the station's ``own`` lane."""
    ahead = sample_s[None, :] - stations[:, None]
    near = (ahead >= -reach) & (ahead <= far)
    return (np.minimum(np.where(near, lane[None, :], count).min(axis=1), own),
            np.maximum(np.where(near, lane[None, :], -1).max(axis=1), own))


def lane_span(
    stations: FloatArray, sample_s: FloatArray, lane: IntArray, own: IntArray, reach: float,
    far: float, count: int,
) -> tuple[IntArray, IntArray]:
    """:func:`lane_span_numpy`, compiled where the kernels are built (:mod:`planner.compiled`;
    the same lanes)."""
    lib = compiled.library()
    if lib is None or sample_s.size == 0:
        return lane_span_numpy(stations, sample_s, lane, own, reach, far, count)
    stations, sample_s = (np.ascontiguousarray(a, dtype=float) for a in (stations, sample_s))
    lane, own = (np.ascontiguousarray(a, dtype=np.int64) for a in (lane, own))
    lo, hi = np.empty(stations.size, dtype=np.int64), np.empty(stations.size, dtype=np.int64)
    lib.lane_span(stations.size, address(stations), sample_s.size, address(sample_s),
                  address(lane), address(own), reach, far, count, address(lo),
                  address(hi))
    return lo, hi


def rate_limited_bounds(
    stations: FloatArray,
    l_min: FloatArray,
    l_max: FloatArray,
    start: tuple[float, float],
    slope: float,
    limit_outward: bool,
) -> tuple[FloatArray, FloatArray]:
    """Bounds that begin at ``start`` = (lower, upper) at ``stations[0]`` and then follow the
    targets ``l_min`` / ``l_max``, moving inward by at most ``slope`` metres per metre, and
    outward too when ``limit_outward`` (else outward moves are immediate).

    With ``start`` ordered and ``l_min < l_max`` the bounds never cross: both move at the same
    rate, and a bound that has reached its target is on the right side of the other's.
    """
    reach = slope * (stations - stations[0])  # how far a bound may have moved since station 0
    if not limit_outward:
        # lo[j] = min(target[j], lo[j-1] + step) unrolls to min_i<=j (target[i] - reach[i])
        # + reach[j] (the start standing in for the target at station 0); hi likewise
        lo_from = l_min - reach
        hi_from = l_max + reach
        lo_from[0], hi_from[0] = start
        return (np.minimum.accumulate(lo_from) + reach,
                np.maximum.accumulate(hi_from) - reach)
    # both ways limited: a scalar recurrence over a few dozen stations, compiled where the
    # kernels are built (the same operations), else on plain floats
    low, high = float(start[0]), float(start[1])
    lib = compiled.library()
    if lib is not None:
        l_min, l_max = (np.ascontiguousarray(a, dtype=float) for a in (l_min, l_max))
        out = np.empty((2, stations.size))
        lib.rate_limited(stations.size, address(reach), address(l_min),
                         address(l_max), low, high, *row_addresses(out))
        return out[0], out[1]
    lo, hi = [low], [high]
    for step, v, w in zip(np.diff(reach).tolist(), l_min[1:].tolist(), l_max[1:].tolist(),
                          strict=True):
        a, b = low - step, low + step
        low = a if v < a else b if v > b else v
        a, b = high - step, high + step
        high = a if w < a else b if w > b else w
        lo.append(low)
        hi.append(high)
    return np.array(lo), np.array(hi)


def anticipated_bounds(
    stations: FloatArray, l_min: FloatArray, l_max: FloatArray, slope: float
) -> tuple[FloatArray, FloatArray]:
    """Bounds narrowed ahead of every inward step so that, read backwards from it, they move by
    at most ``slope`` metres per metre: ``l_min[j] >= l_min[j+1] - slope Δs`` and
    ``l_max[j] <= l_max[j+1] + slope Δs``. An obstacle cut or a closing lane then shows in
    the reference before the station where it begins, not only after it."""
    # unrolled: l_min[j] becomes max over i >= j of (l_min[i] - reach[i]) + reach[j]
    reach = slope * (stations - stations[0])
    lo = np.maximum.accumulate((l_min - reach)[::-1])[::-1] + reach
    hi = np.minimum.accumulate((l_max + reach)[::-1])[::-1] - reach
    return lo, hi


def pass_left(path_l: FloatArray, side: BoolArray, obstacle_l: FloatArray) -> BoolArray:
    """Eq. 13's side test for every target: the rough path's mean offset at the first and
    last of its ``side`` stations (targets x stations) against the target's centre there;
    True = the path passes left of (above) it. Every row of ``side`` holds a station."""
    index = np.arange(side.shape[1])
    first, last = side.argmax(axis=1), np.where(side, index, -1).max(axis=1)
    rows = np.arange(side.shape[0])
    path = (path_l[first] + path_l[last]) / 2.0
    return path >= (obstacle_l[rows, first] + obstacle_l[rows, last]) / 2.0


def build_corridor(
    stations: FloatArray,
    rough: RoughPath,
    ego: EgoFrenetState,
    prediction: Prediction,
    lanes: LaneLayout,
    window: float,
    safety: SafetyConfig,
    ego_width: float = 0.0,
    start_l: float | None = None,
    continued: Corridor | None = None,
    seen: BoolArray | None = None,
    release: float = 0.0,
    reach: float = 0.0,
) -> Corridor:
    """Algorithm 1, line 4: l_min / l_max at ``stations`` (equally spaced, the MPC's Δs,
    starting at the ego), with the lanes the rough path visits within ``window`` metres ahead
    merged in and rate limited from the ego's footprint (``ego_width`` wide; see the module
    docstring and :meth:`CorridorConfig.window`). The footprint is centred on ``start_l``,
    the plan's start offset at ``stations[0]`` (the ego's ``l`` when None). With
    ``continued`` (the previous cycle's corridor, when the plan is stitched to it) the bounds
    start from its shaped bounds at ``stations[0]`` instead (:func:`shaping_starts`).
    ``window`` = 0 gives the rough path's own lane with steps. Only the targets marked in
    ``seen`` (all when None; :attr:`planner.records.Grid.seen`) cut the constraint: a box
    the grid did not reach is one the rough path could not avoid (the corridor's last cell,
    wider than the grid's, can reach a target moving along with the ego that the grid's
    end does not). ``release`` is :attr:`CorridorConfig.cut_release`, ``reach`` the MPC rows'
    (:func:`lane_corridor`).
    """
    order = np.argsort(rough.s, kind="stable")
    l_min, l_max = lane_corridor(stations, rough.s[order], rough.l[order], lanes, window, reach)
    ref_min, ref_max = l_min, l_max
    if window > 0.0:
        half, slope = 0.5 * ego_width, 2.0 * lanes.lane_width / window
        centre = ego.l if start_l is None else start_l
        footprint = (max(centre - half, lanes.l_right), min(centre + half, lanes.l_left))
        ref_start, start = shaping_starts(stations[0], footprint, (l_min[0], l_max[0]), continued)
        ref_min, ref_max = rate_limited_bounds(stations, l_min, l_max, ref_start, slope, True)
        l_min, l_max = rate_limited_bounds(stations, l_min, l_max, start, 0.5 * slope, False)
        shape = CorridorShape(l_min, l_max, ref_min, ref_max)
    else:
        slope = 0.0
    if prediction.tracks:
        l_min, l_max, ref_min, ref_max = cut_by_obstacles(
            stations, rough, ego, prediction, lanes, safety, (l_min, l_max),
            anticipated_bounds(stations, ref_min, ref_max, slope), slope, seen, release,
        )
    if window == 0.0:
        return Corridor(s=stations, l_min=l_min, l_max=l_max)
    centre = np.clip(0.5 * (ref_min + ref_max), l_min + half, l_max - half)
    return Corridor(s=stations, l_min=l_min, l_max=l_max, l_ref=centre, shape=shape)


def shaping_starts(
    s0: float,
    footprint: tuple[float, float],
    target: tuple[float, float],
    continued: Corridor | None,
) -> tuple[tuple[float, float], tuple[float, float]]:
    """Where the reference and the constraint bounds start at station ``s0``.

    Without a previous corridor: the reference at the ego's ``footprint``, the constraint at
    the footprint joined with the ``target`` corridor there. With one that covers ``s0``:
    its shaped bounds at ``s0``, the constraint widened to hold the footprint. The bounds are
    forward recurrences along s (:func:`rate_limited_bounds`), so started from the previous
    cycle's values they repeat the previous cycle's bounds wherever the target corridor is
    unchanged: the corridor does not move when the plan's start station moves on.
    """
    lo, hi = min(footprint[0], target[0]), max(footprint[1], target[1])
    shape = continued.shape if continued is not None else None
    if continued is None or shape is None or not continued.s[0] <= s0 <= continued.s[-1]:
        return footprint, (lo, hi)
    k = min(int(continued.s.searchsorted(s0, side="right")) - 1, continued.s.size - 2)
    w = (s0 - continued.s.item(k)) / (continued.s.item(k + 1) - continued.s.item(k))
    prev = [b.item(k) + w * (b.item(k + 1) - b.item(k)) for b in
            (shape.ref_min, shape.ref_max, shape.l_min, shape.l_max)]
    return (prev[0], prev[1]), (min(prev[2], footprint[0]), max(prev[3], footprint[1]))


def cut_by_obstacles(
    stations: FloatArray,
    rough: RoughPath,
    ego: EgoFrenetState,
    prediction: Prediction,
    lanes: LaneLayout,
    safety: SafetyConfig,
    bounds: tuple[FloatArray, FloatArray],
    reference: tuple[FloatArray, FloatArray],
    slope: float,
    seen: BoolArray | None,
    release: float,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """:func:`cut_by_obstacles_numpy`, compiled where the kernels are built
    (:mod:`planner.compiled`; the same bounds to the last bit)."""
    lib = compiled.library()
    if lib is None or stations.size < 2:
        return cut_by_obstacles_numpy(stations, rough, ego, prediction, lanes, safety, bounds,
                                      reference, slope, seen, release)
    stations = np.ascontiguousarray(stations, dtype=float)
    path_l = np.ascontiguousarray(np.interp(stations, rough.s, rough.l))
    out = np.array((*bounds, *reference), dtype=float)  # lo, hi, ref_lo, ref_hi: copies
    rows = np.ascontiguousarray(prediction.rows, dtype=float)
    goal, lateral = (np.ascontiguousarray(a, dtype=float)
                     for a in (prediction.goal_l, prediction.lateral_speed))
    flags = None if seen is None else np.ascontiguousarray(seen, dtype=np.uint8)
    scratch = np.empty(6 * stations.size)
    lib.cut_by_obstacles(
        stations.size, address(stations), address(path_l),
        float(stations[1] - stations[0]), rows.shape[0], address(rows), address(goal),
        address(lateral), ego.s, arrival_speed(ego), safety.longitudinal_margin(ego.speed),
        safety.lateral_margin, lanes.l_right, lanes.l_left,
        None if flags is None else address(flags), slope, release, _MIN_CLOSING,
        *row_addresses(out), address(scratch))
    return out[0], out[1], out[2], out[3]


def cut_by_obstacles_numpy(
    stations: FloatArray,
    rough: RoughPath,
    ego: EgoFrenetState,
    prediction: Prediction,
    lanes: LaneLayout,
    safety: SafetyConfig,
    bounds: tuple[FloatArray, FloatArray],
    reference: tuple[FloatArray, FloatArray],
    slope: float,
    seen: BoolArray | None,
    release: float,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Eqs. 13-16: the constraint ``bounds`` cut at the stations each target covers; the
    ``reference`` bounds cut by the same box held ``release`` metres beyond the rows it cuts
    and tapered at ``slope`` metres per metre of longitudinal distance beyond that (a
    continuous function of the box's position, so a target that moves by less than a
    station moves the reference by less than a station's taper). Returns the constraint and
    the reference bounds (lower, upper each)."""
    lo, hi = bounds
    ref_lo, ref_hi = reference
    path_l = np.interp(stations, rough.s, rough.l)
    ds = float(stations[1] - stations[0]) if stations.size > 1 else 1.0
    boxes = boxes_along_path(
        prediction,
        stations,
        ego,
        inflate_s=safety.longitudinal_margin(ego.speed),
        inflate_l=safety.lateral_margin,
    )
    covered = station_overlap(stations, ds, boxes)
    # gap between station and box at the ego's arrival there as distance the ego travels
    # until it meets the box (or since it left it; the gap closes at 1 - vs / v per metre),
    # beyond the 1.5 stations over which the box still cuts the constraint rows (half a
    # cell, and the front / rear row of the MPC's next step) and the release
    gap = np.maximum(np.maximum(boxes.s_min - stations, stations - boxes.s_max), 0.0)
    closing = np.abs(1.0 - prediction.rows[:, 4:5] / arrival_speed(ego))
    held = 1.5 * ds + release
    taper = slope * np.maximum(gap / np.maximum(closing, _MIN_CLOSING) - held, 0.0)

    on_road = (boxes.l_max > lanes.l_right) & (boxes.l_min < lanes.l_left)
    covered &= on_road
    if seen is not None:
        covered &= seen[:, None]
    # a target not met within the corridor still tapers in, on the side the rough path takes
    # where the box is nearest (so it fades in and out continuously), if it is on the road
    # there; all targets at once (the cuts are maxima and minima: exact in any order)
    met = covered.any(axis=1)
    nearest = taper.argmin(axis=1)
    side = covered | (~met[:, None] & (np.arange(stations.size) == nearest[:, None]))
    active = met | on_road[np.arange(met.size), nearest]
    left = pass_left(path_l, side, 0.5 * (boxes.l_min + boxes.l_max))
    right = active & ~left
    left &= active
    lo = np.maximum(lo, np.where(covered & left[:, None], boxes.l_max, -np.inf).max(axis=0))
    hi = np.minimum(hi, np.where(covered & right[:, None], boxes.l_min, np.inf).min(axis=0))
    ref_lo = np.maximum(ref_lo, np.where(left[:, None], boxes.l_max - taper, -np.inf).max(axis=0))
    ref_hi = np.minimum(ref_hi, np.where(right[:, None], boxes.l_min + taper, np.inf).min(axis=0))
    return lo, hi, ref_lo, ref_hi
