"""Configuration of the proposed planner (Algorithm 1), as nested frozen dataclasses.

Every default is the paper's value where the paper gives one (Np = 20, the bounds of eqs. 26
and 28, the weights of eq. 24, C_b and C_p of eqs. 6-7). Each field is a plain scalar so a
caller can override it with :func:`dataclasses.replace`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from planner.records import PlannerInputError


def _require_positive(record: object, names: tuple[str, ...]) -> None:
    """Raise :class:`PlannerInputError` naming the first field of ``names`` that is not > 0."""
    for name in names:
        value = getattr(record, name)
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise PlannerInputError(
                f"{type(record).__name__}.{name} is {value!r}; expected a finite number > 0"
            )


@dataclass(frozen=True)
class EgoGeometry:
    """Ego footprint around its centre of gravity (the Frenet reference point of the ego).

    ``width`` is the BMW 5 Series G30's 1.868 m; ``d_front`` / ``d_rear`` (the paper's d1 /
    d2 in A_sub) are CoG to front / rear bumper: lf 1.268 m plus about 0.85 m front overhang,
    lr 1.620 m plus about 1.2 m rear overhang.
    """

    width: float = 1.868
    d_front: float = 2.1
    d_rear: float = 2.8

    def __post_init__(self) -> None:
        _require_positive(self, ("width", "d_front", "d_rear"))


@dataclass(frozen=True)
class SafetyConfig:
    """Margins added around every target footprint (both in the grid and in the corridor).

    ``lateral_margin`` is the clearance [m] left between the ego's side and a target's side
    while passing it: 1 m, so a pass in the neighbouring 3.5 m lane (1.6 m of clearance when
    both cars are centred) never squeezes the target.

    The longitudinal margin grows with the ego speed: ``max(longitudinal_min,
    time_gap * speed)`` in front of and behind each target, i.e. the ego must have left the
    target's lane ``time_gap`` seconds of its own travel before reaching the target's rear
    bumper, and may only return ``time_gap`` seconds of travel past its front bumper. 0.5 s
    gives 15 m at 110 km/h and 9.7 m at 70 km/h (half the "two-second rule" a following driver
    keeps); ``longitudinal_min`` holds at crawling speed.
    """

    lateral_margin: float = 1.0
    longitudinal_min: float = 2.0
    time_gap: float = 0.5

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (math.isfinite(value) and value >= 0.0):
                raise PlannerInputError(f"SafetyConfig.{f.name} is {value!r}; expected >= 0")

    def longitudinal_margin(self, speed: float) -> float:
        """Margin [m] added in front of and behind every target at ego speed ``speed``."""
        return max(self.longitudinal_min, self.time_gap * speed)


@dataclass(frozen=True)
class PredictionConfig:
    """Target prediction, the same for both planners (:mod:`planner.obstacles`).

    A target whose lateral speed reaches ``lane_change_speed`` [m/s] is taken to be changing
    lanes: it is predicted into the centre of the lane it moves toward, at its current lateral
    speed but at least fast enough to get there within ``lane_change_time`` [s] (a 3.5 m
    lane change in 4 s, the middle of the 3-6 s that highway lane changes take). 0.05 m/s is
    reached 0.3 s into a 5 s quintic lane change of 3.5 m.
    """

    lane_change_speed: float = 0.05
    lane_change_time: float = 4.0

    def __post_init__(self) -> None:
        _require_positive(self, ("lane_change_speed", "lane_change_time"))


@dataclass(frozen=True)
class GridConfig:
    """Frenet grid of eq. (1): fine resolution ``ds`` x ``dl`` when a target is in range.

    The grid length is not set here: it is ``(2 Np + 1/2) Δs`` with the MPC step Δs of the
    cycle (:meth:`ProposedConfig.look_ahead`). The longitudinal resolution follows that step
    (:meth:`step`): ``ds = max(ds_ratio * Δs, ds_min)``, so the grid has a fixed number of
    stations (about ``(2 Np + 1/2) / ds_ratio``) at every speed instead of up to 140 at a
    fixed 2.5 m. With the default ratio 1/2 every MPC station is a grid station and the one
    between two of them is too, so the rough path is resolved twice as finely as the corridor
    that is built from it. :func:`planner.grid.build_grid` shortens the step further when a
    target's inflated box is shorter than it (see :func:`planner.grid.covering_step`).

    ``max_slope`` is the steepest lateral move of the rough path, |Δl / Δs|, between two
    stations; the number of lateral cells it may move per station scales with the step
    (:meth:`lateral_cells`), so a lane change needs the same distance at any resolution. 0.2
    is one 0.5 m cell per 2.5 m, the fixed grid this planner started from.
    """

    ds_ratio: float = 0.5
    ds_min: float = 0.5
    dl: float = 0.5
    max_slope: float = 0.2

    def __post_init__(self) -> None:
        _require_positive(self, ("ds_ratio", "ds_min", "dl", "max_slope"))

    def step(self, mpc_step: float) -> float:
        """Longitudinal resolution [m] for MPC step ``mpc_step`` (see the class docstring)."""
        return max(self.ds_ratio * mpc_step, self.ds_min)

    def lateral_cells(self, ds: float) -> int:
        """Lateral cells the rough path may move per station of length ``ds`` (>= 1):
        the smallest count whose slope ``cells * dl / ds`` reaches ``max_slope``."""
        return max(1, math.ceil(self.max_slope * ds / self.dl - 1e-9))


@dataclass(frozen=True)
class CostConfig:
    """Transition cost C = C_b + C_p (eqs. 5-7).

    ``block_right_pass``: when the cheapest path still pays the right-of-reference penalty
    (cost >= ``penalty_right``), the situation is reported as ``blocked`` instead of passing
    on the right.
    """

    straight: float = 1.0
    left: float = 1.1
    right: float = 1.5
    penalty_right: float = 1e5
    penalty_left: float = 0.5
    penalty_center: float = 0.1
    center_band: float = 0.1
    block_right_pass: bool = True

    def __post_init__(self) -> None:
        _require_positive(
            self,
            ("straight", "left", "right", "penalty_right", "penalty_left", "penalty_center"),
        )


@dataclass(frozen=True)
class CorridorConfig:
    """Lateral safety corridor (eqs. 11-16).

    Away from obstacles the corridor is the lane the rough path is in, widened to every lane
    the rough path visits within the lane-change window ahead of the station, so the MPC has
    room to start a lane change that far early. The window is the distance the ego covers in
    ``lane_change_time`` (at least ``min_window``): the rough path changes lane as late as
    the grid allows, and a window of a few seconds of travel is what lets the MPC start the
    lane change early and keep it gentle (a fixed 50 m is 1.6 s at 110 km/h). The window also
    sets how fast the corridor bounds may move along s (``lane_width / window`` and
    ``2 * lane_width / window`` metres per metre), starting from the ego's footprint
    (:mod:`planner.corridor`).

    ``cut_release`` [m]: how far past the stations where a target cuts the constraint rows
    the reference still keeps the cut before it tapers off (:mod:`planner.corridor`). The
    MPC path rounds the reference's corners over about ``sqrt(w_l' / w_l)`` = 22 m with the
    paper's weights, so with less than that the path runs into the rows the target cuts and
    is pushed back whenever the cut's last station comes or goes.
    """

    lane_change_time: float = 4.5
    min_window: float = 30.0
    cut_release: float = 25.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (math.isfinite(value) and value >= 0.0):
                raise PlannerInputError(f"CorridorConfig.{f.name} is {value!r}; expected >= 0")

    def window(self, speed: float) -> float:
        """Lane-change window [m] at ego speed ``speed`` [m/s]."""
        return max(self.min_window, self.lane_change_time * speed)


@dataclass(frozen=True)
class MpcConfig:
    """The MPC of eqs. 17-29 and its receding horizon (Algorithm 1, lines 6-10).

    The MPC step Δs depends on the ego speed v (:meth:`step`):
    ``Δs = clip(v * horizon_time / Np, ds_min, ds_max)`` rounded to a multiple of
    ``ds_quantum``. Why: the planner replans every cycle from the ego's state and the ego only
    drives the first metres of each plan, so it reacts to exactly what the *first* receding
    solve sees, Np Δs ahead. A fixed Δs of 5 m (100 m) is 3.3 s at 110 km/h; a target met
    100 m ahead then forces the whole lane change into about 2 s. With ``horizon_time`` =
    5.5 s the first solve sees a target 5.5 s of travel ahead, time for a 4 s lane change
    (about 1 m/s² peak for 3.5 m) plus the longitudinal margin. ``ds_min`` keeps the horizon
    useful at low speed, ``ds_max`` keeps one step short enough for the corridor rows to
    resolve a target. Quantising Δs lets the planner cache the condensed matrices and solver
    workspace per step (at most ``(ds_max - ds_min) / ds_quantum + 1`` of them).
    ``reference_window`` (odd, in steps) is the moving average applied to the corridor centre
    before it becomes l_ref (see :mod:`planner.mpc`); 9 steps are about 2.5 s of travel at any
    speed because Δs scales with speed, and 1 restores the paper's pointwise reference.
    ``scale_weights``: the weights of eq. 24 are read at the step ``weight_step`` (Δs0) and
    scaled to Δs, w_l'' by (Δs / Δs0)² and w_u by (Δs / Δs0)⁴ (:meth:`stage_weights`), so the
    refined path does not ring at any step (:mod:`planner.mpc`); False is eq. 24 as written.
    ``solver`` is ``"daqp"`` or ``"osqp"``.
    """

    horizon: int = 20
    horizon_time: float = 5.5
    ds_min: float = 2.5
    ds_max: float = 10.0
    ds_quantum: float = 0.25
    reference_window: int = 9
    u_max: float = 0.05
    delta_dl_max: float = 0.2
    delta_ddl_max: float = 3.5
    w_l: float = 3.0
    w_dl: float = 1500.0
    w_ddl: float = 200.0
    w_end: float = 15.0
    w_u: float = 20.0
    scale_weights: bool = True
    weight_step: float = 0.5
    solver: str = "daqp"
    osqp_eps: float = 1e-9

    def __post_init__(self) -> None:
        _require_positive(
            self,
            (
                "horizon",
                "horizon_time",
                "ds_min",
                "ds_max",
                "ds_quantum",
                "u_max",
                "delta_dl_max",
                "delta_ddl_max",
                "w_l",
                "w_dl",
                "w_ddl",
                "w_end",
                "w_u",
                "weight_step",
                "osqp_eps",
            ),
        )
        if self.solver not in ("daqp", "osqp"):
            raise PlannerInputError(
                f"MpcConfig.solver is {self.solver!r}; expected 'daqp' or 'osqp'"
            )
        if not (isinstance(self.reference_window, int) and self.reference_window % 2 == 1):
            raise PlannerInputError(
                f"MpcConfig.reference_window is {self.reference_window!r}; expected an odd int"
            )
        if self.ds_max < self.ds_min:
            raise PlannerInputError(
                f"MpcConfig.ds_max ({self.ds_max}) is below ds_min ({self.ds_min}); "
                "expected ds_min <= ds_max"
            )

    def stage_weights(self, ds: float) -> tuple[float, float, float, float]:
        """(w_l, w_l', w_l'', w_u) of eq. 24 at step ``ds`` (see :mod:`planner.mpc`)."""
        if not self.scale_weights:
            return self.w_l, self.w_dl, self.w_ddl, self.w_u
        r = ds / self.weight_step
        return self.w_l, self.w_dl, self.w_ddl * r**2, self.w_u * r**4

    def step(self, speed: float, previous: float | None = None) -> float:
        """The MPC step Δs [m] at ego speed ``speed`` [m/s] (see the class docstring).

        Hysteresis: while the unquantised step is within one ``ds_quantum`` of the
        ``previous`` cycle's step, that step is kept, so a speed near a rounding boundary does
        not flip Δs (and with it every corridor station) from one cycle to the next.
        """
        raw = min(max(max(speed, 0.0) * self.horizon_time / self.horizon, self.ds_min),
                  self.ds_max)
        if previous is not None and abs(raw - previous) < self.ds_quantum:
            return previous
        quantised = self.ds_quantum * round(raw / self.ds_quantum)
        return float(min(max(quantised, self.ds_min), self.ds_max))


@dataclass(frozen=True)
class CurvatureConfig:
    """Bound on the refined path's curvature (not in the paper; ``enabled = false`` drops it).

    The path's curvature is, to first order in l' and in ``kappa_ref * l`` (both a few per
    cent on a highway), ``l'' + kappa_ref``; every MPC station keeps it within
    ``±`` :meth:`limit` at the ego's speed v: the smaller of the comfort limit
    ``lateral_acceleration / v²`` and the steering limit ``tan(max_road_wheel_angle) /
    wheelbase``. 2 m/s² is a comfortable highway lane change (the paper's proposed planner
    peaks at 1.0-3.5 m/s²); the steering limit is the baseline's (Apollo's 8.2 rad steering-wheel
    angle over the BMW's ratio 13, wheelbase 2.975 m). When no path within the comfort limit
    avoids the targets (a car cutting in close ahead), the planner solves again within the
    steering limit alone before it falls back; the fallback paths keep the comfort limit
    (:func:`planner.fallback.blend_length`).
    """

    lateral_acceleration: float = 2.0
    max_road_wheel_angle: float = 0.631
    wheelbase: float = 2.975
    enabled: bool = True

    def __post_init__(self) -> None:
        _require_positive(self, ("lateral_acceleration", "max_road_wheel_angle", "wheelbase"))

    def steering_limit(self) -> float:
        """Largest |l'' + kappa_ref| [1/m] the steering allows (inf when disabled)."""
        if not self.enabled:
            return math.inf
        return math.tan(self.max_road_wheel_angle) / self.wheelbase

    def limit(self, speed: float) -> float:
        """Largest |l'' + kappa_ref| [1/m] at speed ``speed`` [m/s] (inf when disabled)."""
        if not self.enabled:
            return math.inf
        return min(self.lateral_acceleration / max(speed, 1.0) ** 2, self.steering_limit())


@dataclass(frozen=True)
class FallbackConfig:
    """Fallback when the QP fails: reuse the previous plan if it still reaches
    ``min_cover`` metres ahead of the ego, else keep the current lane. Either path is joined to
    the stitched start at the ego's station (:func:`planner.stitching.fallback_start`; the ego
    itself with ``StitchConfig.fallback`` off): its offset from that (l, l') decays to zero
    over ``blend_distance`` metres (:func:`planner.fallback.joined_to_ego`), so the path
    starts where the previous plan had the ego, within the stitching tolerances of it."""

    min_cover: float = 40.0
    blend_distance: float = 40.0

    def __post_init__(self) -> None:
        _require_positive(self, ("min_cover", "blend_distance"))


@dataclass(frozen=True)
class StitchConfig:
    """Start-state rule between cycles (:func:`planner.stitching.start_state`).

    When the ego is within ``lateral_tolerance`` [m] of the previous plan at its ``s`` and its
    heading l' within ``heading_tolerance`` of the plan's, the new plan starts from the
    previous plan's (l, l', l'') there; farther off, from that state moved toward the ego
    until it is within the tolerances (or, with ``snap_to_measured``, from the measured
    state); without a previous plan (or with ``enabled`` off) from the measured state. Both
    planners use this rule, so they are compared with the same replanning.

    ``road_anchored``: the plan starts at the station of a grid fixed to the road at or
    behind the ego (:func:`planner.stitching.anchored_start`), for both planners; False starts
    it at the ego, as the paper (and Apollo) do.

    ``consistency_band`` [m]: a plan stitched to the previous one keeps its l within this
    band of the previous plan's at the stations that reach into the first
    ``consistency_window`` metres ahead of the ego, while the previous plan stays inside this
    cycle's bounds for ``consistency_clear_time`` seconds of travel
    (:func:`planner.stitching.consistency_band`); 0 turns the band off (the paper has none).

    ``fallback``: the proposed planner's fallback and blocked paths are joined to the start
    this rule gives at the ego's station instead of the measured state
    (:func:`planner.stitching.fallback_start`); False joins them to the measured state each
    cycle. (The paper has no fallback paths.)
    """

    lateral_tolerance: float = 0.3
    heading_tolerance: float = 0.03
    enabled: bool = True
    road_anchored: bool = True
    snap_to_measured: bool = False
    consistency_band: float = 0.1
    consistency_window: float = 30.0
    consistency_clear_time: float = 3.0
    fallback: bool = True

    def __post_init__(self) -> None:
        _require_positive(self, ("lateral_tolerance", "heading_tolerance", "consistency_window",
                                 "consistency_clear_time"))
        band = self.consistency_band
        if not (isinstance(band, int | float) and math.isfinite(band) and band >= 0):
            raise PlannerInputError(
                f"StitchConfig.consistency_band is {band!r}; expected a finite number >= 0"
            )


@dataclass(frozen=True)
class GoalConfig:
    """Goal-directed lane choice (not in the paper; both planners, :mod:`planner.goal`).

    While the goal (:class:`planner.records.GoalRegion`) begins within ``lane_distance`` [m]
    ahead of the ego, the ego has not passed its last station and its time window has not
    closed, the goal's lane is the reference lane: the paper's ``l_0`` of C_p (eq. 7), the
    baseline's ``reference_l`` (passing on the right stays refused right of the lower of the
    goal's lane and the ego's own reference lane). 300 m is 10 s at 110 km/h, time for a
    lane change or two and for finding a gap; on the recorded corpus it is the whole run. 0
    turns it off: the reference lane is the scenario's, as in the paper.
    """

    lane_distance: float = 300.0

    def __post_init__(self) -> None:
        value = self.lane_distance
        if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0.0):
            raise PlannerInputError(
                f"GoalConfig.lane_distance is {value!r}; expected a finite number >= 0"
            )


@dataclass(frozen=True)
class ProposedConfig:
    """Everything the proposed planner is configured by."""

    ego: EgoGeometry = field(default_factory=EgoGeometry)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    prediction: PredictionConfig = field(default_factory=PredictionConfig)
    grid: GridConfig = field(default_factory=GridConfig)
    cost: CostConfig = field(default_factory=CostConfig)
    corridor: CorridorConfig = field(default_factory=CorridorConfig)
    mpc: MpcConfig = field(default_factory=MpcConfig)
    curvature: CurvatureConfig = field(default_factory=CurvatureConfig)
    fallback: FallbackConfig = field(default_factory=FallbackConfig)
    stitch: StitchConfig = field(default_factory=StitchConfig)
    goal: GoalConfig = field(default_factory=GoalConfig)

    def look_ahead(self, ds: float) -> float:
        """Length [m] the grid must cover with MPC step ``ds``: the corridor's 2 Np Δs plus
        half a step, because the corridor counts a target at a station whose half-step cell
        overlaps it (eq. 14); a shorter grid would leave the rough path blind to a target the
        corridor already cuts out, and the corridor empty."""
        return (2.0 * self.mpc.horizon + 0.5) * ds
