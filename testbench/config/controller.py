"""Tunable parameters of the driver: lateral controllers, speed control (curve speed
included), gap keeping, minimal-risk and emergency braking.

A scenario's ``[controller]`` table overrides these fields (see docs/scenarios.md). Every
record checks its own values on construction (finite, and within the range its comment
states), so a bad override fails at load with the dotted key (:class:`FieldError`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from testbench.config.overrides import FieldError, check_ranges


@dataclass(frozen=True)
class StanleyConfig:
    """Stanley front-axle controller with slip feed-forward and yaw-rate damping.

    ``delta = psi_e - atan(gain * e / (v + softening)) + slip_feedforward * v² k
    - yaw_damping * (r - v k)``, tuned for 70-110 km/h, with ``k`` the path curvature
    averaged over ``preview_time`` of travel ahead of the front axle. In steady cornering on
    the path the front axle moves along the path tangent, so the heading error at the front
    axle is the front axle's side-slip direction and the road wheels must add the front tyres'
    slip angle
    ``alpha_f = m a_y l_r / (L C_f)``. ``slip_feedforward`` is that gradient for the BMW 5 set
    (m 1564 kg, l_r 1.62 m, L 2.888 m, C_f 2 x 35 kN/rad): 1.253e-2 rad per m/s². Without it
    the cross-track term has to supply it, which takes a steady offset of about 0.35 m on the
    R = 500 m arc at 100 km/h.

    The planners plan the path of the centre of gravity, but Stanley puts the front axle on
    the path it is given, and in a turn the centre of gravity runs inside the front axle's
    circle: by ``sqrt(R² + L² - l_r²) - R`` at radius ``R`` (kinematic steering), 0.48 m on
    a 6.2 m city turn, 6 mm on the R = 500 m arc. With ``cg_on_path`` the cross-track error
    is taken against the path moved outwards by that much (``R`` from the previewed
    curvature ``k``), so the centre of gravity follows the path; ``false`` (the default, so
    the paper scenarios' runs stay as pinned) is the front-axle Stanley.
    """

    gain: float = 1.5
    softening: float = 2.0  # [m/s]
    yaw_damping: float = 0.08  # [s]
    slip_feedforward: float = 1.253e-2  # [rad s²/m] front-axle slip angle per m/s²
    preview_time: float = 0.5  # [s] curvature averaged over this much travel ahead
    cg_on_path: bool = False  # the front axle runs outside the path so the CoG stays on it

    def __post_init__(self) -> None:
        check_ranges(self, {"gain": 100.0, "softening": 100.0, "preview_time": 10.0},
                     {"yaw_damping": 10.0, "slip_feedforward": 1.0})


@dataclass(frozen=True)
class PurePursuitConfig:
    """Pure pursuit from the rear axle with look-ahead ``d = max(min_lookahead, time * v)``
    and a slip feed-forward ``(understeer + 2 L rear_slip / d) * v² k``.

    Pure pursuit steers the rear axle onto a circle through the look-ahead point as if it
    moved along the car's heading. A real car in a steady turn needs ``K_us a_y`` more
    road-wheel angle than the kinematic ``L k``, and its rear axle moves at the rear slip
    angle ``alpha_r = m a_y l_f / (L C_r)`` off its heading, which tilts the chord to the
    look-ahead point by that angle (``2 L / d`` times it in road-wheel angle). Without the
    feed-forward pure pursuit settles off the path on every curve. Values for the BMW 5 set:
    K_us 2.95e-3 rad per m/s² (the model's measured 0.169 deg per m/s²) and
    ``m l_f / (L C_r)`` = 1564 * 1.268 / (2.888 * 70e3) = 9.81e-3 rad per m/s².
    """

    lookahead_time: float = 1.0  # [s]
    min_lookahead: float = 8.0  # [m]
    understeer: float = 2.95e-3  # [rad s²/m] road-wheel angle per m/s² beyond L k
    rear_slip: float = 9.81e-3  # [rad s²/m] rear-axle slip angle per m/s²

    def __post_init__(self) -> None:
        check_ranges(self, {"lookahead_time": 10.0, "min_lookahead": 200.0},
                     {"understeer": 1.0, "rear_slip": 1.0})


@dataclass(frozen=True)
class SpeedConfig:
    """Longitudinal driver: an acceleration command turned into continuous pedals.

    The command is ``speed_gain (v_set - v)`` in [-comfort_decel, max_accel] while cruising,
    lowered by gap keeping or minimal-risk braking, bounded below by ``max_decel`` and rate
    limited (``jerk_limit`` towards more acceleration, ``brake_jerk_limit`` towards more
    braking). Pedals: a feed-forward from the car's full-pedal accelerations plus an integral
    on the measured acceleration error, then each pedal slew-limited to ``pedal_rate``.

    Feed-forward values for the BMW 5 set (vehicle/params.py): full throttle 4200 N m at the
    wheels / 0.334 m / 1564 kg = 8.0 m/s² below the power limit, 166 kW / 1564 kg = 106 W/kg
    above it; full brake 7000 N m / 0.334 m / 1564 kg = 13.4 m/s². ``max_decel`` is the
    driver's brake-force limit: with the 65 % front brake share the rear wheels of that set
    lock near 8 m/s² on mu = 1, so the driver stops at 7 m/s² (a car with ABS may take more).
    """

    speed_gain: float = 0.5  # [1/s] acceleration per m/s of speed error
    max_accel: float = 1.5  # [m/s²] cruise acceleration (comfort, and no rear-wheel spin)
    comfort_decel: float = 2.0  # [m/s²] cruise deceleration above the set speed
    max_decel: float = 7.0  # [m/s²] deepest deceleration the driver commands
    jerk_limit: float = 2.5  # [m/s³] rate of the command towards more acceleration
    brake_jerk_limit: float = 12.0  # [m/s³] rate of the command towards more braking
    pedal_rate: float = 2.5  # [1/s] fastest change of either pedal (0 -> 1 in 0.4 s)
    full_throttle_accel: float = 8.0  # [m/s²] feed-forward: full throttle below the power limit
    power_per_mass: float = 106.0  # [W/kg] feed-forward: power limit at the wheels per mass
    full_brake_decel: float = 13.4  # [m/s²] feed-forward: full brake
    feedback_gain: float = 0.3  # [1/(m/s²) / s] integral of the acceleration error
    feedback_limit: float = 0.2  # |pedal| bound of the integral term
    standstill_brake: float = 0.3  # brake pedal held below standstill_speed when slowing
    standstill_speed: float = 0.3  # [m/s]

    def __post_init__(self) -> None:
        check_ranges(self, {"speed_gain": 10.0, "max_accel": 10.0, "comfort_decel": 10.0,
                            "max_decel": 15.0, "jerk_limit": 100.0, "brake_jerk_limit": 100.0,
                            "pedal_rate": 100.0, "full_throttle_accel": 50.0,
                            "power_per_mass": 1000.0, "full_brake_decel": 50.0},
                     {"feedback_gain": 10.0, "feedback_limit": 1.0, "standstill_brake": 1.0,
                      "standstill_speed": 5.0})


@dataclass(frozen=True)
class GapConfig:
    """Intelligent Driver Model gap keeping behind a leader or before a requested stop.

    Every target ahead within ``stopping distance + margin`` (comfortable stop at
    ``comfort_decel`` after ``reaction_time``) is a candidate, whatever the plan's length. It
    is in the ego's path when, at the station where the ego would reach it, its footprint
    (now, or ``lateral_prediction_time`` ahead at its lateral speed) overlaps the planned
    path's offset (the path's end offset beyond its end) within the two half widths plus
    ``lateral_overlap``; it is followed once the path runs into it or falling in behind it
    at ``engage_headway`` would take ``engage_decel`` of braking. A target once followed
    stays a leader until it is clear by
    ``release_margin`` more, and for at least ``hold_time`` (hysteresis); the planner's stop
    point likewise stays for ``hold_time`` after the last stop request. Braking for a stop
    point no target explains, and minimal-risk braking, pause while a target behind in the
    ego's lane closes in with a time to collision below ``rear_ttc``.
    """

    time_headway: float = 1.5  # [s]
    min_gap: float = 5.0  # [m]
    max_accel: float = 1.5  # [m/s²]
    comfort_decel: float = 2.5  # [m/s²]
    lateral_overlap: float = 0.2  # [m] extra half-width when deciding that a target is ahead
    release_margin: float = 0.5  # [m] more clearance needed to let a leader go
    hold_time: float = 1.0  # [s] a leader (or stop point) is kept at least this long
    reaction_time: float = 1.0  # [s] in the look-ahead distance
    lateral_prediction_time: float = 2.0  # [s] a lane-changing target's offset this far ahead
    rear_ttc: float = 5.0  # [s] no braking without a threat ahead while one closes from behind
    engage_headway: float = 0.8  # [s] a target in the path is followed once reaching ...
    engage_decel: float = 1.5  # [m/s²] ... this headway behind it takes this much braking
    committed_overlap: float = 1.5  # [m] a target overlapping the ego this much ...
    committed_decel: float = 3.0  # [m/s²] ... is followed once falling in takes this much

    def __post_init__(self) -> None:
        check_ranges(self, {"max_accel": 10.0, "comfort_decel": 10.0},
                     {"time_headway": 10.0, "min_gap": 100.0, "lateral_overlap": 10.0,
                      "release_margin": 10.0, "hold_time": 60.0, "reaction_time": 10.0,
                      "lateral_prediction_time": 10.0, "rear_ttc": 60.0,
                      "engage_headway": 10.0, "engage_decel": 15.0,
                      "committed_overlap": 5.0, "committed_decel": 15.0})


@dataclass(frozen=True)
class MinimalRiskConfig:
    """Minimal-risk braking while the planner is blocked or falls back.

    It starts when at least ``trigger_time`` of the last ``window`` seconds of planning
    cycles were ``blocked`` or ``fallback`` and ends after ``release_time`` of consecutive
    ``ok`` cycles; meanwhile the ego decelerates at ``decel`` (gap keeping may ask for more)
    and, with ``hold_lane``, the driver holds a lane chosen when the braking starts (see
    :mod:`testbench.driver.minimal_risk`).
    The braking pauses while a target closes in from behind (``GapConfig.rear_ttc``).
    """

    enabled: bool = True
    hold_lane: bool = True
    lane_preview: float = 1.0  # [s] the held lane is chosen where the ego will be then
    trigger_time: float = 2.5  # [s]
    window: float = 3.0  # [s]
    release_time: float = 1.0  # [s]
    decel: float = 2.0  # [m/s²] comfortable (<= 3)

    def __post_init__(self) -> None:
        check_ranges(self, {"window": 60.0, "release_time": 60.0, "decel": 3.0},
                     {"trigger_time": 60.0, "lane_preview": 10.0})
        if self.trigger_time > self.window:
            raise FieldError("trigger_time", f"expected at most window ({self.window:g} s), "
                                             f"got {self.trigger_time!r}")


@dataclass(frozen=True)
class CurveConfig:
    """Curve speed: slow down for the bends of the road along the followed path ahead.

    At each point of the path the driver follows, within ``v² / (2 reach_decel) + window``
    of the ego (its stopping distance at ``reach_decel``), the speed may be at most
    ``sqrt(lateral_acceleration / |k|)``, with ``k`` the mean over the ``window`` metres
    from that point (about a wheelbase) of the road's curvature at the path's lateral
    offset, ``k_ref / (1 - k_ref l)``: the road's bends, not the planner's own lane changes
    and swerves (those the planner bounds; braking in them would undo the plan's timing).
    The wanted acceleration is at most the constant one that reaches each point's limit
    there, ``(v_max² - v²) / (2 d)`` at the distance ``d`` (``d`` at least 1 m, so a point
    under the car asks for its limit at once). 3 m/s² is a driver's
    comfortable cornering in town (a 90° right turn of 6 m radius at 15 km/h);
    ``enabled = false`` is the driver that keeps its set speed through curves.
    """

    enabled: bool = True
    lateral_acceleration: float = 3.0  # [m/s²]
    window: float = 3.0  # [m]
    reach_decel: float = 2.0  # [m/s²] the look-ahead is the stopping distance at this

    def __post_init__(self) -> None:
        check_ranges(self, {"lateral_acceleration": 20.0, "window": 50.0,
                            "reach_decel": 15.0})


@dataclass(frozen=True)
class EmergencyConfig:
    """Emergency braking (AEB) beyond the driver's brake-force limit ``SpeedConfig.max_decel``.

    It starts when a target in the ego's path (``GapConfig``'s footprint test, now, not
    through its hysteresis) closes in faster than the driver's braking can shed: braking at
    the driver's limits (the command rising from where it is at ``brake_jerk_limit`` to
    ``max_decel``, then held) would close more than the gap less ``margin`` on the target at
    its current speed. The brake pedal then goes to full at ``pedal_rate`` and stays there
    while a target in the path still closes in; the ABS holds the wheels at the tyres' peak
    (the BMW 5 set: 11.1-11.2 m/s² from 17 m/s on mu = 1, 14.4 m to stop at 5 /s against
    25.5 m at 7 m/s² behind the 12 m/s³ ramp; vehicle/params.py, README "ABS"). The
    driver's own limits stay what they are for every other braking (comfort, and a car
    without ABS). ``enabled = false`` is the driver without it.
    """

    enabled: bool = True
    margin: float = 1.0  # [m] gap the driver's own braking must leave, else emergency
    pedal_rate: float = 5.0  # [1/s] brake pedal rise in an emergency (0 -> 1 in 0.2 s)

    def __post_init__(self) -> None:
        check_ranges(self, {"pedal_rate": 100.0}, {"margin": 20.0})


@dataclass(frozen=True)
class ControllerConfig:
    """All driver parameters. ``steering_ratio`` converts road-wheel to steering-wheel angle
    and must match the vehicle (13 for the BMW 5 set)."""

    steering_ratio: float = 13.0
    max_steering_wheel_angle: float = 7.0  # [rad]
    path_resolution: float = 0.5  # [m] the refined path is resampled at this spacing
    stanley: StanleyConfig = field(default_factory=StanleyConfig)
    pure_pursuit: PurePursuitConfig = field(default_factory=PurePursuitConfig)
    speed: SpeedConfig = field(default_factory=SpeedConfig)
    gap: GapConfig = field(default_factory=GapConfig)
    minimal_risk: MinimalRiskConfig = field(default_factory=MinimalRiskConfig)
    emergency: EmergencyConfig = field(default_factory=EmergencyConfig)
    curve: CurveConfig = field(default_factory=CurveConfig)

    def __post_init__(self) -> None:
        check_ranges(self, {"steering_ratio": 100.0, "max_steering_wheel_angle": 4.0 * math.pi,
                            "path_resolution": 10.0})
        if self.path_resolution < 0.05:
            raise FieldError("path_resolution", "expected a number in [0.05, 10] m, got "
                                                f"{self.path_resolution!r}")
