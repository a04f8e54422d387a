"""Tunable parameters of the driver: lateral controllers, speed PI and gap keeping.

A scenario's ``[controller]`` table overrides these fields (see docs/scenarios.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field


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
    """

    gain: float = 1.5
    softening: float = 2.0  # [m/s]
    yaw_damping: float = 0.08  # [s]
    slip_feedforward: float = 1.253e-2  # [rad s²/m] front-axle slip angle per m/s²
    preview_time: float = 0.5  # [s] curvature averaged over this much travel ahead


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


@dataclass(frozen=True)
class SpeedConfig:
    """PI speed controller on the pedals (u > 0 accelerator, u < 0 brake) with anti-windup."""

    kp: float = 0.25  # [1/(m/s)]
    ki: float = 0.05  # [1/m]
    integral_limit: float = 0.6  # |ki * integral| bound
    brake_gain: float = 1.0  # brake pedal per unit of negative u


@dataclass(frozen=True)
class GapConfig:
    """Intelligent Driver Model gap keeping behind a leader or before a requested stop."""

    time_headway: float = 1.5  # [s]
    min_gap: float = 5.0  # [m]
    max_accel: float = 1.5  # [m/s²]
    comfort_decel: float = 2.5  # [m/s²]
    speed_time_constant: float = 1.0  # [s] converts the IDM acceleration to a speed error
    lateral_overlap: float = 0.2  # [m] extra half-width when deciding that a target is ahead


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
