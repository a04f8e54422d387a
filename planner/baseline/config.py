"""Parameters of the "previous study" baseline (Apollo-style DP path + piecewise-jerk QP).

Every field is a plain scalar and can be overridden with :func:`dataclasses.replace`. Where a
value comes from Apollo's lane-follow configuration (``dp_poly_path_config``,
``TrajectoryCost``, ``path_bounds_decider``, ``piecewise_jerk_path_optimizer``) the field's
comment names its Apollo counterpart; values Apollo does not have, or that we had to adapt to a
single reference line spanning every lane, say why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from planner.config import GoalConfig, PredictionConfig, StitchConfig


def _require_positive(record: object, names: tuple[str, ...]) -> None:
    """Raise ``ValueError`` naming the first field of ``names`` that is not a finite number > 0."""
    for name in names:
        value = getattr(record, name)
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0.0):
            raise ValueError(
                f"{type(record).__name__}.{name} is {value!r}; expected a finite number > 0"
            )


def _require_non_negative(record: object, names: tuple[str, ...]) -> None:
    """Raise ``ValueError`` naming the first field of ``names`` that is not finite and >= 0."""
    for name in names:
        value = getattr(record, name)
        if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0.0):
            raise ValueError(
                f"{type(record).__name__}.{name} is {value!r}; expected a finite number >= 0"
            )


def _all_names(record: object) -> tuple[str, ...]:
    return tuple(f.name for f in fields(record))  # type: ignore[arg-type]


@dataclass(frozen=True)
class EgoGeometry:
    """Ego footprint and steering limits (BMW 5 Series G30; steering limits as Apollo's MKZ).

    ``max_acceleration`` (8 m/s², about what the tyres give on a dry road, 0.8 g) is not a
    bound of the QP: a path that needs more lateral acceleration even when the ego brakes at
    that rate is refused (:class:`planner.baseline.BaselinePlanner`).

    ``max_steering_wheel_angle`` and ``max_steering_wheel_rate`` are Apollo's vehicle_param
    ``max_steer_angle`` (8.20304 rad) and ``max_steer_angle_rate`` (8.55 rad/s); the wheelbase
    and steering ratio are the BMW's, so the curvature and jerk bounds below are the BMW's.
    """

    width: float = 1.868  # [m] G30 width
    length: float = 4.936  # [m] G30 length
    wheelbase: float = 2.975  # [m]
    steering_ratio: float = 13.0  # [-] CarMaker BMW5 set
    max_steering_wheel_angle: float = 8.20304  # [rad] Apollo max_steer_angle
    max_steering_wheel_rate: float = 8.55  # [rad/s] Apollo max_steer_angle_rate
    # [m/s²] the tyres' limit, braking or cornering: a QP path needing more is refused
    max_acceleration: float = 8.0

    def __post_init__(self) -> None:
        _require_positive(self, _all_names(self))

    @property
    def max_curvature(self) -> float:
        """Largest path curvature [1/m]: tan(max road-wheel angle) / wheelbase (Apollo's
        ``lat_acc_bound`` in piecewise_jerk_path_optimizer, used as the l'' bound)."""
        return math.tan(self.max_steering_wheel_angle / self.steering_ratio) / self.wheelbase

    def max_jerk(self, speed: float) -> float:
        """Largest l''' [1/m²] at ``speed`` (Apollo's ``EstimateJerkBoundary``): the curvature
        rate the steering rate allows, divided by the speed (dκ/ds = dκ/dt / v)."""
        yaw_rate_gain = self.max_steering_wheel_rate / self.steering_ratio / self.wheelbase
        return yaw_rate_gain / max(speed, 1.0)


@dataclass(frozen=True)
class DpPathConfig:
    """The DP over sampled lateral points (Apollo ``DpRoadGraph`` + ``TrajectoryCost``).

    Levels (Apollo ``WaypointSampler``) are ``clip(v * level_lookahead_time, step_length_min,
    step_length_max)`` apart. Apollo samples ``max(8 s * v, 40 m)`` ahead; we sample the whole
    QP horizon (:meth:`PiecewiseJerkConfig.horizon`, ``max(100 m, 8 s * v)`` rounded up to
    10 m) so that every target the QP's bounds see was seen by the DP.

    Apollo samples 7 points across the free width of the ego lane; its lane-change lateral step
    is ``clip(level_distance * (|l'| + 0.06), 1.2, 3.5)`` spread over those 7 points. Our single
    reference line spans every lane, so we sample the whole road at that speed-scaled step
    (shrunk so that every lane centre is a sample): at 110 km/h 0.39 m, 21 points per level on
    three lanes; at low speed 0.19 m. A road so wide that this gives more than
    ``max_samples`` points gets the finest whole fraction of a lane that keeps within it.
    """

    level_lookahead_time: float = 4.0  # [s] kSamplePointLookForwardTime
    step_length_min: float = 8.0  # [m] step_length_min
    step_length_max: float = 40.0  # [m] step_length_max
    lateral_step_rate: float = 0.06  # [1/m] delta_dl = 1.2 / 20
    lateral_range_min: float = 1.2  # [m] clamp of kChangeLaneDeltaL
    lateral_range_max: float = 3.5  # [m]
    points_per_range: int = 7  # sample_points_num_each_level
    # most lateral samples of a level (not Apollo's, which samples the ego lane only): the
    # whole-road step puts 116 on CommonRoad's six-lane US 101 at 18 km/h, and the DP's work
    # grows with their square; a wider road gets a coarser step instead. 43 is what the
    # paper's widest road (three 3.5 m lanes) has at the finest step, so its lattices are
    # never capped; 0: no cap (the whole road at the speed-scaled step, however wide)
    max_samples: int = 43
    boundary_buffer: float = 0.2  # [m] kBoundaryBuff: samples keep the ego this far off the edge
    path_resolution: float = 1.0  # [m] path_resolution: spacing of the path cost points
    eval_time_interval: float = 0.1  # [s] eval_time_interval: obstacle cost every v * 0.1 s
    l_cost: float = 6.5  # path_l_cost (on l - reference_l)
    l_cost_l0: float = 1.5  # [m] path_l_cost_param_l0 of the quasi-softmax
    l_cost_b: float = 0.4  # path_l_cost_param_b
    l_cost_k: float = 1.5  # [1/m] path_l_cost_param_k
    dl_cost: float = 8e3  # path_dl_cost
    ddl_cost: float = 5e1  # path_ddl_cost
    # Apollo's DP has no jerk term; the l'' : l''' ratio of the QP (1000 : 50000) is kept.
    dddl_cost: float = 2.5e3
    end_l_cost: float = 1e4  # path_end_l_cost (on the last level's l - reference_l)
    out_of_road_cost: float = 1e8  # path_out_lane_cost, per evaluation point off the road
    risk_cost: float = 20.0  # Apollo's hard-coded 20 * sigmoid(obstacle_risk_distance - d)
    risk_distance: float = 2.0  # [m] obstacle_risk_distance
    # departures from Apollo for consistency between cycles (see dp_path.level_stations and
    # lateral_samples); False / True restore Apollo's rules
    road_anchored: bool = True
    heading_scaled_range: bool = False
    consistency_cost: float = 300.0  # per m² of offset from the previous DP path; 0: Apollo's
    # no passing on the right, as the proposed planner's C_p (CostConfig.block_right_pass): a
    # sample more than right_band right of the reference lane costs right_pass_cost at every
    # level, and a DP path that still goes there is refused (blocked) unless the ego starts
    # there; block_right_pass = false is Apollo's DP, which passes on either side
    block_right_pass: bool = True
    right_pass_cost: float = 1e5  # [-] the proposed planner's C_p right of the reference lane
    right_band: float = 0.1  # [m] the proposed planner's CostConfig.center_band

    def __post_init__(self) -> None:
        _require_positive(
            self,
            tuple(
                n
                for n in _all_names(self)
                if n not in ("dddl_cost", "boundary_buffer", "risk_cost", "end_l_cost",
                             "max_samples", "road_anchored", "heading_scaled_range",
                             "consistency_cost", "block_right_pass", "right_band")
            ),
        )
        _require_non_negative(self, ("dddl_cost", "boundary_buffer", "risk_cost", "end_l_cost",
                                     "consistency_cost", "right_band"))

        if not isinstance(self.points_per_range, int) or self.points_per_range < 2:
            raise ValueError(
                f"DpPathConfig.points_per_range is {self.points_per_range!r}; expected an int >= 2"
            )
        if not isinstance(self.max_samples, int) or not (
            self.max_samples == 0 or self.max_samples >= 2
        ):
            raise ValueError(
                f"DpPathConfig.max_samples is {self.max_samples!r}; expected 0 (no cap) or an "
                f"int >= 2"
            )
        if self.step_length_min > self.step_length_max:
            raise ValueError(
                f"DpPathConfig.step_length_min ({self.step_length_min}) must not exceed "
                f"step_length_max ({self.step_length_max})"
            )
        if self.lateral_range_min > self.lateral_range_max:
            raise ValueError(
                f"DpPathConfig.lateral_range_min ({self.lateral_range_min}) must not exceed "
                f"lateral_range_max ({self.lateral_range_max})"
            )


@dataclass(frozen=True)
class ObstacleBuffers:
    """Clearance kept to every target, shared by the DP collision test and the path bounds.

    Apollo's ``obstacle_lat_buffer`` is 0.4 m and its path bounds use the bare s-range of the
    obstacle. For a like-for-like comparison the baseline keeps exactly the clearance the
    proposed planner keeps (:class:`planner.config.SafetyConfig`): ``lateral`` = 1 m beside a
    target, and ``max(longitudinal_min, time_gap * speed)`` in front of and behind it (15 m at
    110 km/h). With Apollo's 0.4 m the baseline nudges past a target half a lane over instead
    of changing lanes, which would flatter its lateral acceleration and cost it safety.
    """

    lateral: float = 1.0  # [m] (Apollo obstacle_lat_buffer: 0.4)
    longitudinal_min: float = 2.0  # [m]
    time_gap: float = 0.5  # [s]

    def __post_init__(self) -> None:
        _require_non_negative(self, _all_names(self))

    def longitudinal(self, speed: float) -> float:
        """Buffer [m] added in front of and behind every target at ego speed ``speed``."""
        return max(self.longitudinal_min, self.time_gap * speed)


@dataclass(frozen=True)
class PathBoundsConfig:
    """Road-edge part of the path bounds (Apollo ``path_bounds_decider``)."""

    road_buffer: float = 0.2  # [m] kept between the ego's side and the road edge

    def __post_init__(self) -> None:
        _require_non_negative(self, _all_names(self))


@dataclass(frozen=True)
class PiecewiseJerkConfig:
    """The piecewise-jerk path QP (Apollo ``PiecewiseJerkPathProblem``, lane-follow weights).

    The horizon is ``max(min_horizon, horizon_time * v)`` rounded up to ``horizon_quantum`` so
    that the problem size N, and with it the OSQP workspace, changes only in steps. The
    ``l_weight`` term pulls towards the DP path, as Apollo's optimizer does with a
    ``path_reference_l``; the middle of the bounds (its other choice) would be the middle of
    the whole road on a free multi-lane road, not the lane centre.
    """

    ds: float = 0.5  # [m] station spacing
    min_horizon: float = 100.0  # [m]
    horizon_time: float = 8.0  # [s]
    horizon_quantum: float = 10.0  # [m]
    l_weight: float = 1.0  # l_weight
    dl_weight: float = 20.0  # dl_weight
    ddl_weight: float = 1000.0  # ddl_weight
    dddl_weight: float = 50000.0  # dddl_weight
    end_l_weight: float = 1000.0  # set_end_state_ref({1000, 0, 0}, ...)
    end_dl_weight: float = 0.0
    end_ddl_weight: float = 0.0
    dl_bound: float = 2.0  # lateral_derivative_bound_default
    # OSQP tolerances: 1e-4 with Apollo's scaled_termination; at OSQP's default 1e-3 the
    # solutions that polishing could not refine broke the l bounds by up to 1 cm in
    # closed-loop replays, and 1e-6 costs about four times the iterations
    eps_abs: float = 1e-4
    eps_rel: float = 1e-4
    scaled_termination: bool = True  # Apollo's setting
    max_iter: int = 4000  # Apollo FLAGS max iterations for the path QP
    polish: bool = True
    # OSQP's step size at the start of every solve, each solve starting cold as Apollo's
    # (which sets OSQP up afresh each cycle, at OSQP's default 0.1): 0.01 is near where the
    # adaptive rule settles on these problems, so a cold solve takes the 25 iterations
    # (median) that a solve warm started from the previous cycle's took; 0.1 takes 75
    rho: float = 0.01

    def __post_init__(self) -> None:
        _require_positive(
            self, ("ds", "min_horizon", "horizon_time", "horizon_quantum", "dl_bound")
        )
        _require_positive(self, ("eps_abs", "eps_rel", "rho"))
        _require_non_negative(
            self,
            (
                "l_weight",
                "dl_weight",
                "ddl_weight",
                "dddl_weight",
                "end_l_weight",
                "end_dl_weight",
                "end_ddl_weight",
            ),
        )
        if not isinstance(self.max_iter, int) or self.max_iter < 1:
            raise ValueError(f"PiecewiseJerkConfig.max_iter is {self.max_iter!r}; expected >= 1")

    def horizon(self, speed: float) -> float:
        """Planned length [m]: ``max(min_horizon, horizon_time * speed)`` rounded up to a
        multiple of ``horizon_quantum``."""
        length = max(self.min_horizon, self.horizon_time * speed)
        return self.horizon_quantum * math.ceil(length / self.horizon_quantum - 1e-9)


@dataclass(frozen=True)
class FallbackConfig:
    """Keep-lane path and stop point used when no fresh plan can be made."""

    keep_lane_time: float = 3.0  # [s] the keep-lane quintic reaches the lane centre in v * 3 s
    keep_lane_min_length: float = 20.0  # [m] ... but over no less than this
    stop_buffer: float = 5.0  # [m] stop this far before the first conflict of the keep-lane path
    min_cover: float = 40.0  # [m] reuse the previous plan only if it reaches this far ahead

    def __post_init__(self) -> None:
        _require_positive(self, ("keep_lane_time", "keep_lane_min_length", "min_cover"))
        _require_non_negative(self, ("stop_buffer",))


@dataclass(frozen=True)
class BaselineConfig:
    """All parameters of :class:`planner.baseline.BaselinePlanner`.

    The stitching's consistency band (:func:`planner.stitching.consistency_band`, not in
    Apollo; ``stitching.consistency_band = 0`` turns it off) is on, as for the proposed
    planner: it lowers the baseline's largest plan-to-plan jumps in the paper scenarios from
    0.33-0.37 m to about 0.1 m (README).
    """

    ego: EgoGeometry = field(default_factory=EgoGeometry)
    dp: DpPathConfig = field(default_factory=DpPathConfig)
    buffers: ObstacleBuffers = field(default_factory=ObstacleBuffers)
    prediction: PredictionConfig = field(default_factory=PredictionConfig)
    bounds: PathBoundsConfig = field(default_factory=PathBoundsConfig)
    qp: PiecewiseJerkConfig = field(default_factory=PiecewiseJerkConfig)
    fallback: FallbackConfig = field(default_factory=FallbackConfig)
    stitching: StitchConfig = field(default_factory=StitchConfig)
    goal: GoalConfig = field(default_factory=GoalConfig)
