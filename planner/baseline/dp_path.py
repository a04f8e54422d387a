"""The DP path of the baseline (Apollo ``DpRoadGraph`` with ``TrajectoryCost``).

Lateral points are sampled at longitudinal levels ahead of the ego (:func:`build_lattice`);
consecutive levels are joined by quintics in s (:mod:`planner.baseline.quintic`) that start
from the ego's (l, l', l'') on the first level and end with l' = l'' = 0 at every sampled point.
Each edge costs (:func:`level_edge_costs`, all edges of a level at once)

* lateral offset: ``l_cost · Δl² · softmax(|Δl|)`` with Δl = l - reference_l and Apollo's
  quasi-softmax ``(b + e^{-k(|Δl| - l0)}) / (1 + e^{-k(|Δl| - l0)})``, integrated over s;
* smoothness: ``dl_cost ∫l'² + ddl_cost ∫l''² + dddl_cost ∫l'''²``, exact integrals;
* obstacles: ``risk_cost · sigmoid(risk_distance - d)`` per metre for every target at box gap
  d, plus the count of points in collision (:mod:`planner.baseline.clearance`);
* out of road: ``out_of_road_cost`` per metre with the ego's side past a road edge;
* on the last level ``end_l_cost · Δl²``;
* no passing on the right (not Apollo's; the proposed planner's C_p):
  ``right_pass_cost`` at every sample right of the reference lane unless the ego is there;
* consistency (not Apollo's): ``consistency_cost · (l - l_prev)²`` at every level, with
  ``l_prev`` the previous cycle's DP path there when the plan is stitched to it. Apollo's
  nodes end every edge with l' = l'' = 0, so a lane change is a staircase over the levels,
  and which sample the staircase takes at the next level flips between nearly equal costs
  as the ego's first edge shortens; each flip moves the QP path by a sample spacing (0.39 m).

As Apollo's ``ComparableCost``, paths compare first by collisions and then by cost, so the
search (:func:`search`) returns a collision-free path whenever one exists.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from scipy.special import expit

from planner.baseline.clearance import clearance, ego_half_extents
from planner.baseline.config import BaselineConfig, DpPathConfig, EgoGeometry
from planner.baseline.quintic import (
    evaluate,
    evaluate_each,
    quintic_coefficients,
    squared_derivative_integral,
)
from planner.obstacles import Prediction, boxes_along_path
from planner.records import EgoFrenetState, FloatArray, LaneLayout, PlanningInput, RoughPath

IntArray = NDArray[np.int64]
_MIN_LEVEL_STEP = 1.0  # [m] Apollo's kMinAllowedSampleStep
RISK_NEGLIGIBLE = 60.0  # [m] past risk_distance, a target's risk cost is left out


@dataclass(frozen=True, eq=False)
class DpLattice:
    """Level stations ``level_s`` (K+1,), level 0 at the ego, and the lateral ``samples`` (M,)
    shared by levels 1..K; samples below ``refused_below`` pass right of the reference lane
    (:func:`right_pass_limit`; None: no such rule this cycle)."""

    level_s: FloatArray
    samples: FloatArray
    refused_below: float | None = None


@dataclass(frozen=True, eq=False)
class EdgeCosts:
    """Edges from one level to the next: ``cost`` and ``collisions`` (points in collision),
    both (n_from, n_to); ``coeffs`` (n_from, n_to, 6) the quintics."""

    cost: FloatArray
    collisions: IntArray
    coeffs: FloatArray


@dataclass(frozen=True, eq=False)
class DpPath:
    """The chosen DP path: sample index per level 1..K, its quintics (K, 6) and its cost."""

    lattice: DpLattice
    choice: IntArray
    coeffs: FloatArray
    cost: float
    collisions: int

    @property
    def collision_free(self) -> bool:
        return self.collisions == 0

    def profile(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """l, l', l'' of the path at stations ``s``; held at the last level's l beyond it."""
        level_s = self.lattice.level_s
        s = np.clip(np.asarray(s, dtype=float), level_s[0], level_s[-1])
        seg = np.clip(np.searchsorted(level_s, s, side="right") - 1, 0, len(self.coeffs) - 1)
        sigma = s - level_s[seg]
        c = self.coeffs[seg]
        return evaluate_each(c, sigma, 0), evaluate_each(c, sigma, 1), evaluate_each(c, sigma, 2)


def level_step(speed: float, config: DpPathConfig) -> float:
    """Distance between levels: ``clip(v · level_lookahead_time, step_min, step_max)``."""
    return float(
        np.clip(speed * config.level_lookahead_time, config.step_length_min, config.step_length_max)
    )


def level_stations(
    s0: float, speed: float, config: DpPathConfig, total: float, continued: bool = False
) -> FloatArray:
    """Stations of levels 0..K (Apollo ``WaypointSampler``): level 0 at the plan's start
    ``s0``, then steps of :func:`level_step` (rounded to whole metres) up to ``total`` metres
    ahead, a last step shorter than half a step merged into the one before.

    With ``DpPathConfig.road_anchored`` the levels after the first lie on a grid fixed to the
    road, ``s = k step``: the first is the first grid station at least half a step beyond
    ``s0`` (at least ``_MIN_LEVEL_STEP`` when the DP is ``continued`` from the previous DP
    path's state at ``s0``: the first edge is then the rest of that path's edge, however
    short). The lattice then does not move with the ego from one cycle to the next (Apollo's
    levels, at whole steps from the ego, move with it, and the DP's choice of a sample at a
    level jumps as the level slides along a target). Without it the levels are whole steps
    from ``s0``, as Apollo's.
    """
    step = float(round(level_step(speed, config)))
    first = s0 + step
    if config.road_anchored:
        gap = _MIN_LEVEL_STEP if continued else 0.5 * step
        first = step * math.ceil((s0 + gap) / step - 1e-9)
    stations = [s0]
    end = s0 + total
    position = first
    while stations[-1] < end:
        position = end if position + 0.5 * step > end else position
        if position - stations[-1] >= _MIN_LEVEL_STEP:
            stations.append(position)
        position += step
    return np.asarray(stations)


def lateral_samples(
    ego: EgoFrenetState, lanes: LaneLayout, step: float, config: DpPathConfig, width: float
) -> FloatArray:
    """Lateral samples across the whole road: every lane centre plus points at the speed-scaled
    lateral step ``clip(step · (|l'| + rate), range_min, range_max) / (points_per_range - 1)``,
    rounded so that each lane holds a whole number of steps; only points that keep the ego's
    side ``boundary_buffer`` inside the road edges. The ego's |l'| enters only with
    ``DpPathConfig.heading_scaled_range`` (Apollo's rule, which moves every sample with the
    ego's heading from cycle to cycle). Where that step would put more than
    ``DpPathConfig.max_samples`` points across the road (a wide road, or a slow ego), each
    lane holds the most steps that keep the count within it."""
    low = lanes.l_right + 0.5 * width + config.boundary_buffer
    high = lanes.l_left - 0.5 * width - config.boundary_buffer
    if low > high:
        return np.array([0.5 * (lanes.l_right + lanes.l_left)])
    heading = abs(ego.dl) if config.heading_scaled_range else 0.0
    lateral_range = np.clip(
        step * (heading + config.lateral_step_rate),
        config.lateral_range_min,
        config.lateral_range_max,
    )
    unit = lateral_range / (config.points_per_range - 1)
    per_lane = max(1, math.ceil(lanes.lane_width / unit))
    cap = config.max_samples
    if cap and high > low:  # spacing h puts at most floor((high - low) / h) + 1 points
        per_lane = min(per_lane, max(1, math.ceil(cap * lanes.lane_width / (high - low)) - 1))
    samples = _grid(lanes, low, high, lanes.lane_width / per_lane)
    while cap and samples.size > cap and per_lane > 1:  # unequal lanes interleave their grids
        per_lane -= 1
        samples = _grid(lanes, low, high, lanes.lane_width / per_lane)
    return samples


def _grid(lanes: LaneLayout, low: float, high: float, spacing: float) -> FloatArray:
    """Points ``spacing`` apart from every lane centre within [low, high] (:func:`_thinned`)."""
    anchors = np.asarray(lanes.lane_centers or (lanes.reference_l,), dtype=float)
    k_lo = math.floor((low - anchors.max()) / spacing)
    k_hi = math.ceil((high - anchors.min()) / spacing)
    grid = (anchors[:, None] + spacing * np.arange(k_lo, k_hi + 1)[None, :]).ravel()
    grid = np.sort(grid[(grid >= low - 1e-9) & (grid <= high + 1e-9)])
    keep = np.concatenate(([True], np.diff(grid) > 1e-9))  # lanes share their boundary points
    return _thinned(grid[keep], anchors, spacing)


def _thinned(grid: FloatArray, anchors: FloatArray, spacing: float) -> FloatArray:
    """``grid`` (sorted) without points closer than half a ``spacing`` to the previous one,
    a lane centre taking the place of a neighbour that is not one. Lanes of equal width put
    every lane's points on one grid, which this leaves as it is; lanes of unequal width (a
    recorded road) would otherwise interleave one grid per lane, several times as many
    samples as the step asks for (369 instead of 109 on the six lanes of CommonRoad's
    US 101 scenario, and the DP's cost grows with their square)."""
    kept: list[float] = []
    centre = [bool(np.min(np.abs(anchors - p)) < 1e-9) for p in grid.tolist()]
    kept_centre: list[bool] = []
    for p, is_centre in zip(grid.tolist(), centre, strict=True):
        if kept and p - kept[-1] < 0.5 * spacing:
            if is_centre and not kept_centre[-1]:
                kept[-1], kept_centre[-1] = p, True
            continue
        kept.append(p)
        kept_centre.append(is_centre)
    return np.array(kept)


def build_lattice(
    ego: EgoFrenetState,
    lanes: LaneLayout,
    config: BaselineConfig,
    length: float,
    s0: float | None = None,
    continued: bool = False,
    refused_below: float | None = None,
) -> DpLattice:
    """Levels over ``length`` metres from the plan's start ``s0`` (the ego's ``s`` when None;
    the ego's (l, l', l'') is the start state there) and lateral samples for this cycle
    (``continued``: :func:`level_stations`; ``refused_below``: :class:`DpLattice`)."""
    step = level_step(ego.speed, config.dp)
    samples = lateral_samples(ego, lanes, step, config.dp, config.ego.width)
    start = ego.s if s0 is None else s0
    levels = level_stations(start, ego.speed, config.dp, length, continued)
    return DpLattice(level_s=levels, samples=samples, refused_below=refused_below)


def right_pass_limit(inp: PlanningInput, s: FloatArray, config: BaselineConfig,
                     reference: float | None = None) -> float | None:
    """The offset below which a DP path passes right of the reference lane (the lane centre
    ``reference``; None: ``inp.lanes.reference_l``), while the rule is on
    (``DpPathConfig.block_right_pass``), some target's buffered box lies on the road at the
    stations ``s`` (there is something to pass; the proposed planner's grid is fine then) and
    the ego does not start right of the reference lane; else None."""
    dp = config.dp
    limit = (inp.lanes.reference_l if reference is None else reference) - dp.right_band
    if not dp.block_right_pass or inp.ego.l < limit or not inp.obstacles:
        return None
    boxes = boxes_along_path(
        Prediction.of(inp.obstacles, inp.lanes, config.prediction), s, inp.ego,
        inflate_s=config.buffers.longitudinal(inp.ego.speed),
    )
    on_road = (boxes.l_max > inp.lanes.l_right) & (boxes.l_min < inp.lanes.l_left)
    met = (s >= boxes.s_min) & (s <= boxes.s_max) & on_road
    return limit if bool(met.any()) else None


def rough_state(rough: RoughPath, s: float) -> tuple[float, float, float] | None:
    """(l, l', l'') of a DP path sampled at equally spaced stations, at the station ``s``
    (central differences; exact to O(h²) on the C²-continuous quintic chain), or None when
    ``s`` is not an interior station of it."""
    k = int(np.argmin(np.abs(rough.s - s)))
    if not 0 < k < rough.s.size - 1 or abs(rough.s[k] - s) > 1e-6:
        return None
    h = float(rough.s[k + 1] - rough.s[k])
    before, here, after = (float(v) for v in rough.l[k - 1 : k + 2])
    return here, (after - before) / (2.0 * h), (after - 2.0 * here + before) / h**2


def _offset_cost(offset: FloatArray, config: DpPathConfig) -> FloatArray:
    """Apollo's l cost density ``l_cost · Δl² · quasi_softmax(|Δl|)``."""
    # the exponent is at most k · l0 since |Δl| >= 0: no overflow
    e = np.exp(-config.l_cost_k * (np.abs(offset) - config.l_cost_l0))
    return config.l_cost * np.square(offset) * (config.l_cost_b + e) / (1.0 + e)


def _out_of_road(l: FloatArray, lanes: LaneLayout, geometry: EgoGeometry) -> FloatArray:
    half = 0.5 * geometry.width
    return ((l + half > lanes.l_left) | (l - half < lanes.l_right)).astype(float)


def _pieces(length: float, spacing: float) -> int:
    """Number of equal pieces no longer than ``spacing`` that make up ``length``."""
    return max(1, math.ceil(length / spacing - 1e-9))


def _obstacle_pieces(length: float, speed: float, dp: DpPathConfig) -> int:
    """Pieces of a level for the obstacle terms: the ego's travel in ``eval_time_interval``."""
    return _pieces(length, max(dp.path_resolution, speed * dp.eval_time_interval))


def _midpoints(length: float, n: int) -> tuple[FloatArray, float]:
    """Midpoints of ``n`` equal pieces of [0, length] and their size."""
    h = length / n
    return (np.arange(n) + 0.5) * h, h


@dataclass(frozen=True, eq=False)
class EdgeShapes:
    """What a level's edges cost apart from the targets and the end term: it depends only on
    the start states, the level length, the obstacle evaluation spacing and the road, so equal
    levels share it (:class:`EdgeShapeCache`).

    ``coeffs`` (n_from, n_to, 6); ``path_cost`` (n_from, n_to) the offset, out-of-road and
    smoothness terms; ``l`` (n_from, n_to, P) the curves at the obstacle evaluation points
    ``sigma`` (P,) with quadrature ``weights`` (P,), ``half_extents`` the ego box there.
    """

    coeffs: FloatArray
    path_cost: FloatArray
    sigma: FloatArray
    weights: FloatArray
    l: FloatArray
    half_extents: tuple[FloatArray, FloatArray]


def edge_shapes(
    lattice: DpLattice, level: int, inp: PlanningInput, config: BaselineConfig
) -> EdgeShapes:
    """The target-independent part of the edges from level ``level`` to ``level + 1``.

    The path cost integrands are sampled at the midpoints of ``ceil(L / path_resolution)``
    equal pieces of the level length L; the obstacle evaluation points are the midpoints of
    pieces of the distance the ego covers in ``eval_time_interval`` (no shorter than
    ``path_resolution``), on the last level plus the horizon end itself (weight 0: a collision
    test only), so that a target entering the horizon's last metres is seen as the path
    bounds will see it.
    """
    dp = config.dp
    ego = inp.ego
    length = float(lattice.level_s[level + 1] - lattice.level_s[level])
    zero = np.zeros((1, 1))
    if level == 0:
        start = (np.array([[ego.l]]), np.array([[ego.dl]]), np.array([[ego.ddl]]))
    else:
        start = (lattice.samples[:, None], zero, zero)
    coeffs = quintic_coefficients(start, (lattice.samples[None, :], zero, zero), length)
    sigma, h = _midpoints(length, _pieces(length, dp.path_resolution))
    l = evaluate(coeffs, sigma, 0)
    density = _offset_cost(l - inp.lanes.reference_l, dp) + dp.out_of_road_cost * _out_of_road(
        l, inp.lanes, config.ego
    )
    cost = h * density.sum(axis=-1)
    cost = cost + dp.dl_cost * squared_derivative_integral(coeffs, length, 1)
    cost = cost + dp.ddl_cost * squared_derivative_integral(coeffs, length, 2)
    cost = cost + dp.dddl_cost * squared_derivative_integral(coeffs, length, 3)
    sigma, h = _midpoints(length, _obstacle_pieces(length, ego.speed, dp))
    weights = np.full(sigma.shape, h)
    if level + 1 == len(lattice.level_s) - 1:
        sigma = np.append(sigma, length)
        weights = np.append(weights, 0.0)
    return EdgeShapes(
        coeffs=coeffs,
        path_cost=cost,
        sigma=sigma,
        weights=weights,
        l=evaluate(coeffs, sigma, 0),
        half_extents=ego_half_extents(evaluate(coeffs, sigma, 1), config.ego),
    )


def level_edge_costs(
    lattice: DpLattice,
    level: int,
    inp: PlanningInput,
    config: BaselineConfig,
    shapes: EdgeShapes | None = None,
    previous: RoughPath | None = None,
) -> EdgeCosts:
    """Costs of all edges from level ``level`` to ``level + 1`` (evaluated in one go).

    Level 0 is the ego state (one node). ``shapes`` may pass in :func:`edge_shapes` of an
    equal level (same start kind, length and last-or-not) instead of recomputing it.
    ``previous`` is the previous cycle's DP path, which the consistency term is measured from.
    """
    dp = config.dp
    if shapes is None:
        shapes = edge_shapes(lattice, level, inp, config)
    s = lattice.level_s[level] + shapes.sigma
    prediction = Prediction.of(inp.obstacles, inp.lanes, config.prediction)
    # a target farther than risk_distance + RISK_NEGLIGIBLE adds at most risk_cost *
    # expit(-60) ~ 2e-25 per unit of weight: nothing the DP's comparison of edges can see
    near = clearance(s, shapes.l, shapes.half_extents, inp.ego, prediction, config.buffers,
                     reach=dp.risk_distance + RISK_NEGLIGIBLE)
    cost = shapes.path_cost
    for gap in near.gaps:
        cost = cost + dp.risk_cost * (expit(dp.risk_distance - gap) @ shapes.weights)
    if level + 1 == len(lattice.level_s) - 1:
        cost = cost + dp.end_l_cost * (lattice.samples[None, :] - inp.lanes.reference_l) ** 2
    if lattice.refused_below is not None:
        cost = cost + dp.right_pass_cost * (lattice.samples[None, :] < lattice.refused_below)
    end = float(lattice.level_s[level + 1])
    if previous is not None and previous.s[0] <= end <= previous.s[-1]:
        before = float(np.interp(end, previous.s, previous.l))
        cost = cost + dp.consistency_cost * (lattice.samples[None, :] - before) ** 2
    collisions = near.collision.sum(axis=-1).astype(np.int64)
    return EdgeCosts(cost=cost, collisions=collisions, coeffs=shapes.coeffs)


def search(edges: list[EdgeCosts]) -> tuple[IntArray, int, float]:
    """Forward DP over the levels, comparing (collisions, cost) lexicographically.

    ``edges[i]`` joins level i to level i+1; level 0 has one node. Returns the chosen node per
    level 1..K, the path's collision count and its cost.
    """
    acc_coll = np.zeros(1, dtype=np.int64)
    acc_cost = np.zeros(1)
    parents: list[IntArray] = []
    for edge in edges:
        coll = acc_coll[:, None] + edge.collisions
        cost = acc_cost[:, None] + edge.cost
        best_coll = coll.min(axis=0)
        masked = np.where(coll == best_coll[None, :], cost, np.inf)
        parent = masked.argmin(axis=0)
        parents.append(parent)
        acc_coll = best_coll
        acc_cost = masked[parent, np.arange(masked.shape[1])]
    last = int(np.where(acc_coll == acc_coll.min(), acc_cost, np.inf).argmin())
    choice = np.empty(len(edges), dtype=np.int64)
    node = last
    for i in range(len(edges) - 1, -1, -1):
        choice[i] = node
        node = int(parents[i][node])
    return choice, int(acc_coll[last]), float(acc_cost[last])


class EdgeShapeCache:
    """:class:`EdgeShapes` of levels that start at sampled points, kept between calls: they
    depend only on the samples, the level length, whether it is the last level, the number
    of obstacle evaluation points and the road, which at steady speed repeat every cycle
    (and between the interior levels of one cycle). The least recently used beyond
    ``max_entries`` are dropped."""

    def __init__(self, max_entries: int = 16) -> None:
        if max_entries < 1:
            raise ValueError(f"EdgeShapeCache max_entries is {max_entries}; expected >= 1")
        self._max_entries = max_entries
        self._entries: OrderedDict[tuple[object, ...], EdgeShapes] = OrderedDict()

    def shapes(
        self, lattice: DpLattice, level: int, inp: PlanningInput, config: BaselineConfig
    ) -> EdgeShapes:
        """:func:`edge_shapes` of ``level`` (>= 1), from the cache when an equal one is there."""
        length = float(lattice.level_s[level + 1] - lattice.level_s[level])
        lanes = inp.lanes
        key = (
            lattice.samples.tobytes(),
            round(length, 9),
            level + 1 == len(lattice.level_s) - 1,
            _obstacle_pieces(length, inp.ego.speed, config.dp),
            lanes.reference_l,
            lanes.l_right,
            lanes.l_left,
        )
        found = self._entries.get(key)
        if found is not None:
            self._entries.move_to_end(key)
            return found
        made = edge_shapes(lattice, level, inp, config)
        self._entries[key] = made
        if len(self._entries) > self._max_entries:
            self._entries.popitem(last=False)
        return made


def plan_dp_path(
    inp: PlanningInput,
    config: BaselineConfig,
    length: float,
    cache: EdgeShapeCache | None = None,
    s0: float | None = None,
    previous: RoughPath | None = None,
    refused_below: float | None = None,
) -> DpPath:
    """Sample, cost and search the DP path for ``inp`` over ``length`` metres from ``s0``
    (:func:`build_lattice`); the edge shapes of the sampled levels come through ``cache`` (a
    fresh one when None, which still shares them between the equal interior levels of this
    call). ``config`` must be the same for every call with one cache. ``previous`` is the
    previous cycle's DP path when the plan is stitched to it: the consistency term is measured
    from it and, with ``DpPathConfig.road_anchored``, the DP starts from its state at ``s0``
    (so it repeats the previous DP path wherever its choice does not change). When that
    finds no collision-free path (the previous path's first edge runs into a target that has
    moved) the DP starts from the ego's (l, l', l'') instead, as Apollo's does.
    ``refused_below``: :class:`DpLattice`."""
    start = inp.ego.s if s0 is None else s0
    cache = cache if cache is not None else EdgeShapeCache()
    state = rough_state(previous, start) if previous is not None else None
    if state is not None and config.dp.road_anchored:
        resumed = replace(inp, ego=replace(inp.ego, l=state[0], dl=state[1], ddl=state[2]))
        lattice = build_lattice(resumed.ego, inp.lanes, config, length, start, True,
                                refused_below)
        path = _search_lattice(resumed, config, lattice, cache, previous)
        if path.collision_free:
            return path
    lattice = build_lattice(inp.ego, inp.lanes, config, length, start, False, refused_below)
    return _search_lattice(inp, config, lattice, cache, previous)


def _search_lattice(
    inp: PlanningInput,
    config: BaselineConfig,
    lattice: DpLattice,
    cache: EdgeShapeCache,
    previous: RoughPath | None,
) -> DpPath:
    """The DP over ``lattice`` from the ego's (l, l', l'') of ``inp`` (:func:`search`)."""
    edges = [level_edge_costs(lattice, 0, inp, config, previous=previous)]
    for level in range(1, len(lattice.level_s) - 1):
        shapes = cache.shapes(lattice, level, inp, config)
        edges.append(level_edge_costs(lattice, level, inp, config, shapes, previous))
    choice, collisions, cost = search(edges)
    from_node = np.concatenate(([0], choice[:-1]))
    coeffs = np.stack([e.coeffs[a, b] for e, a, b in zip(edges, from_node, choice, strict=True)])
    return DpPath(lattice=lattice, choice=choice, coeffs=coeffs, cost=cost, collisions=collisions)
