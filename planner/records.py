"""Records that flow into and out of a planner (both the proposed one and the baseline).

All coordinates are Frenet coordinates of the road's reference line: ``s`` is the arc length
along it [m], ``l`` the signed lateral offset [m], positive to the left. Derivatives marked
``dl`` / ``ddl`` / ``dddl`` are spatial derivatives with respect to ``s`` (the paper's
``l'``, ``l''``, ``l'''``), not time derivatives.

The records are frozen; arrays inside them are treated as read-only by every consumer.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields
from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]


class PlanStatus(StrEnum):
    """Outcome of one planning cycle."""

    OK = "ok"  # a fresh plan inside a feasible corridor
    FALLBACK = "fallback"  # QP infeasible / failed: previous plan shifted, or keep lane
    BLOCKED = "blocked"  # no collision-free rough path: keep lane and request a stop
    ERROR = "error"  # the planner raised or its plan was unusable: the guard's fallback


class PlannerInputError(ValueError):
    """A planner input is malformed (NaN, negative size, ...). The message names the field."""


@functools.cache
def _checked_fields(kind: type, names: tuple[str, ...] | None) -> tuple[str, ...]:
    """The fields of ``kind`` that :func:`_require_finite` checks, in field order (read once
    per record type: ``dataclasses.fields`` costs more than the check, and the closed loop
    makes several records a planning cycle)."""
    return tuple(f.name for f in fields(kind) if names is None or f.name in names)


def _require_finite(record: object, names: tuple[str, ...] | None = None) -> None:
    """Raise :class:`PlannerInputError` naming the first non-finite float field of ``record``
    (of the fields ``names``, or of all)."""
    for name in _checked_fields(type(record), names):
        value = getattr(record, name)
        if isinstance(value, float | int) and not math.isfinite(value):
            raise PlannerInputError(f"{type(record).__name__}.{name} is {value!r}; expected a "
                                    "finite number")


@dataclass(frozen=True)
class EgoFrenetState:
    """The ego vehicle at the start of a planning cycle, in Frenet coordinates.

    ``speed`` is the speed along the path [m/s]; ``dl`` = dl/ds and ``ddl`` = d²l/ds² describe
    the ego's current heading and curvature relative to the reference line (eq. 29's x_start).
    """

    s: float
    l: float
    dl: float
    ddl: float
    speed: float

    def __post_init__(self) -> None:
        _require_finite(self)
        if self.speed < 0.0:
            raise PlannerInputError(f"EgoFrenetState.speed is {self.speed}; expected >= 0")


@dataclass(frozen=True)
class ObstacleTrack:
    """A target vehicle as the planner sees it: box centre, size and Frenet velocity.

    The planners predict it with :class:`planner.obstacles.Prediction` (constant ``vs``;
    ``vl`` toward the centre of the lane it moves to). ``length`` and ``width`` are the real
    footprint; the planner adds its own inflation (half ego width plus margin).
    """

    id: str
    s: float
    l: float
    length: float
    width: float
    vs: float = 0.0
    vl: float = 0.0

    def __post_init__(self) -> None:
        _require_finite(self, ("s", "l", "length", "width", "vs", "vl"))
        if self.length <= 0.0 or self.width <= 0.0:
            raise PlannerInputError(
                f"ObstacleTrack {self.id!r}: length and width must be > 0, "
                f"got {self.length} x {self.width}"
            )

    def at(self, t: float | FloatArray) -> tuple[float | FloatArray, float | FloatArray]:
        """Centre (s, l) after ``t`` seconds at constant velocity (for plug-in planners; the
        shipped planners predict with :class:`planner.obstacles.Prediction`)."""
        return self.s + self.vs * t, self.l + self.vl * t


@dataclass(frozen=True)
class LaneLayout:
    """Lateral layout of the road around the ego, in the reference line's ``l``.

    ``l_right`` / ``l_left`` are the drivable road edges; ``lane_centers`` the centres of all
    lanes sorted from right to left; ``reference_l`` is the centre of the ego's reference lane
    (the paper's ``l_0`` in the penalty C_p, eq. 7).
    """

    l_right: float
    l_left: float
    lane_width: float
    lane_centers: tuple[float, ...]
    reference_l: float

    def __post_init__(self) -> None:
        _require_finite(self, ("l_right", "l_left", "lane_width", "reference_l"))
        if not self.l_left > self.l_right:
            raise PlannerInputError(
                f"LaneLayout: l_left ({self.l_left}) must be greater than l_right ({self.l_right})"
            )

    @staticmethod
    def uniform(n_lanes: int, lane_width: float, ego_lane: int) -> LaneLayout:
        """Lanes numbered 0 (rightmost) .. n_lanes-1, reference line on the centre of lane 0."""
        centers = tuple(i * lane_width for i in range(n_lanes))
        return LaneLayout(
            l_right=-0.5 * lane_width,
            l_left=(n_lanes - 0.5) * lane_width,
            lane_width=lane_width,
            lane_centers=centers,
            reference_l=centers[ego_lane],
        )


@dataclass(frozen=True, eq=False)
class Grid:
    """The Frenet grid of eq. (1) and its occupancy (eq. 4).

    ``occupied[i, j]`` is True when cell (s[i], l[j]) intersects an inflated obstacle box at the
    time the ego reaches s[i]. ``mode`` is ``"fine"`` (a target within the horizon) or
    ``"cruise"`` (single lateral cell, dl = 0). ``seen[k]`` is True when target k's box
    overlaps some station of the grid on the road (the rough path took it into account).
    """

    s: FloatArray
    l: FloatArray
    ds: float
    dl: float
    occupied: BoolArray
    mode: str
    seen: BoolArray | None = None


@dataclass(frozen=True, eq=False)
class RoughPath:
    """The Dijkstra path (eq. 12): one lateral offset per grid station."""

    s: FloatArray
    l: FloatArray


@dataclass(frozen=True, eq=False)
class CorridorShape:
    """The proposed planner's rate-limited corridor bounds before the obstacle cuts, at the
    corridor's stations (:mod:`planner.corridor`): the constraint bounds and the reference
    bounds. The next cycle's corridor continues them, so it is the same where nothing changed.
    """

    l_min: FloatArray
    l_max: FloatArray
    ref_min: FloatArray
    ref_max: FloatArray


@dataclass(frozen=True, eq=False)
class Corridor:
    """The lateral safety corridor (eqs. 11-16): l_min(s) <= l <= l_max(s) for the ego centre
    line before the ego's half width is taken off.

    ``l_ref`` is the MPC's lateral reference at the same stations; None means the paper's
    ``(l_min + l_max) / 2`` (:meth:`reference`). ``shape`` is what the next cycle continues
    (None where the bounds are not rate limited).
    """

    s: FloatArray
    l_min: FloatArray
    l_max: FloatArray
    l_ref: FloatArray | None = None
    shape: CorridorShape | None = None

    def reference(self) -> FloatArray:
        """The lateral reference: ``l_ref`` if set, else the corridor centre."""
        return self.l_ref if self.l_ref is not None else 0.5 * (self.l_min + self.l_max)


@dataclass(frozen=True, eq=False)
class RefinedPath:
    """The planner's output path: l(s) and its spatial derivatives up to the third."""

    s: FloatArray
    l: FloatArray
    dl: FloatArray
    ddl: FloatArray
    dddl: FloatArray


@dataclass(frozen=True)
class StageTimes:
    """Measured wall-clock time of each planner stage [s] (measurement only, never an input).

    ``search`` covers grid + occupancy + Dijkstra for the proposed planner and the DP for the
    baseline; ``mpc`` the QP solves (all Np receding solves, or the single piecewise-jerk QP).
    """

    grid: float = 0.0
    search: float = 0.0
    corridor: float = 0.0
    mpc: float = 0.0
    total: float = 0.0


@dataclass(frozen=True, eq=False)
class Plan:
    """Result of one planning cycle.

    ``stop_request`` asks the speed controller to stop before ``stop_s`` (set with status
    ``blocked``). ``qp_solves`` counts QP solves and ``qp_iterations`` their summed iterations.
    """

    planner: str
    status: PlanStatus
    message: str
    grid: Grid | None
    rough: RoughPath | None
    corridor: Corridor | None
    path: RefinedPath
    times: StageTimes
    stop_request: bool = False
    stop_s: float | None = None
    qp_solves: int = 0
    qp_iterations: int = 0


# [m] stations relative to the ego at which a caller samples the reference curvature: 20 m
# behind (a plan starts up to one MPC step behind the ego) to 600 m ahead (the longest plan,
# the baseline's 8 s horizon at 250 km/h, is 556 m), every 5 m
CURVATURE_OFFSETS = np.arange(-20.0, 601.0, 5.0)


@dataclass(frozen=True, eq=False)
class ReferenceCurvature:
    """Curvature ``kappa`` [1/m] of the road's reference line (positive turning left) at
    increasing stations ``s`` around and ahead of the ego; linear in between, held beyond the
    ends (:meth:`at`)."""

    s: FloatArray
    kappa: FloatArray

    def __post_init__(self) -> None:
        if self.s.shape != self.kappa.shape or self.s.size < 1:
            raise PlannerInputError(
                f"ReferenceCurvature: s {self.s.shape} and kappa {self.kappa.shape} must be "
                "non-empty and of the same shape"
            )
        if not (np.isfinite(self.s).all() and np.isfinite(self.kappa).all()):
            raise PlannerInputError("ReferenceCurvature: s and kappa must be finite")

    def at(self, s: FloatArray) -> FloatArray:
        """The curvature at stations ``s``."""
        return np.interp(s, self.s, self.kappa)


@dataclass(frozen=True)
class GoalRegion:
    """Where and when the run's goal is to be reached, in the reference line's Frenet frame:
    stations ``s_min`` .. ``s_max`` and offsets ``l_min`` .. ``l_max`` [m] (the Frenet box
    of the goal's polygons), during ``t_open`` .. ``t_close`` [s] from the start of the
    planning cycle (``t_open`` < 0: the window is open). A planner may prefer the goal's lane
    as the goal approaches (:mod:`planner.goal`)."""

    s_min: float
    s_max: float
    l_min: float
    l_max: float
    t_open: float = -math.inf
    t_close: float = math.inf

    def __post_init__(self) -> None:
        _require_finite(self, ("s_min", "s_max", "l_min", "l_max"))
        if not (self.s_min <= self.s_max and self.l_min <= self.l_max):
            raise PlannerInputError(
                f"GoalRegion: expected s_min <= s_max and l_min <= l_max, got s "
                f"[{self.s_min}, {self.s_max}], l [{self.l_min}, {self.l_max}]"
            )
        if math.isnan(self.t_open) or math.isnan(self.t_close) or self.t_open > self.t_close:
            raise PlannerInputError(
                f"GoalRegion: expected t_open <= t_close, got [{self.t_open}, {self.t_close}]"
            )


@dataclass(frozen=True)
class PlanningInput:
    """Everything a planner needs for one cycle; ``previous`` is the last plan (for fallback).
    ``curvature`` is the reference line's curvature ahead (None: a straight reference line);
    ``goal`` the region the run is to reach (None: no goal, the ego keeps its reference lane
    as in the paper)."""

    ego: EgoFrenetState
    obstacles: tuple[ObstacleTrack, ...]
    lanes: LaneLayout
    previous: Plan | None = None
    curvature: ReferenceCurvature | None = None
    goal: GoalRegion | None = None

    def reference_curvature(self, s: FloatArray) -> FloatArray:
        """The reference line's curvature at stations ``s`` (0 without ``curvature``)."""
        return np.zeros_like(s) if self.curvature is None else self.curvature.at(s)
