"""Longitudinal driver: an acceleration command, then continuous, rate-limited pedals.

Each controller step (:meth:`SpeedController.pedals`):

1. The wanted acceleration is the smallest of
   * cruise: ``speed_gain (v_set - v)`` clipped to [-comfort_decel, max_accel];
   * gap keeping behind each leader (:class:`Leader`: a target in the ego's path, or the
     planner's stop point as a standing leader), the Intelligent Driver Model
     (:mod:`testbench.scenario.idm`, Treiber 2000; one implementation with the reactive
     traffic's)

         a = a_max [1 - (v / v_set)^4 - (s* / gap)^2],  s* = s0 + v T + v dv / (2 sqrt(a_max b));

   * minimal-risk braking, ``-decel`` while requested (:mod:`testbench.driver.minimal_risk`);
   * curve speed: at most ``(v_max² - v²) / (2 d)`` for every point of the followed path at
     distance ``d`` ahead whose curvature limits the speed to ``v_max``
     (:meth:`SpeedController.curve_acceleration`,
     :class:`testbench.config.controller.CurveConfig`);

   and never below ``-max_decel`` (the driver's brake-force limit).
2. The command follows it at a limited rate (``jerk_limit`` towards more acceleration,
   ``brake_jerk_limit`` towards more braking), so it is continuous in time.
3. One pedal signal ``u`` in [-1, 1] (u > 0 accelerator, u < 0 brake): a feed-forward from
   the car's full-pedal accelerations (:class:`testbench.config.controller.SpeedConfig`) plus
   an integral of the error between command and measured acceleration (bounded, frozen while
   the pedal is at its end). ``u`` then moves at most ``pedal_rate`` per second, so the
   pedals are continuous and rate limited and never both pressed; there is no 0/1 switching.

Emergency braking (:class:`testbench.config.controller.EmergencyConfig`) overrides all
three: when the driver's own braking (steps 1 and 2 at their limits,
:func:`braking_distance`) would close more than the gap less ``margin`` on a target in the
ego's path, the brake pedal goes to full at the emergency ``pedal_rate`` and stays there
while a target in the path still closes in. Meanwhile the command follows the measured
acceleration and the integral holds, so the driver takes over where the car is.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from testbench.config.controller import CurveConfig, EmergencyConfig, GapConfig, SpeedConfig
from testbench.driver.tracked_path import TrackedPath
from testbench.scenario.idm import Leader, idm_acceleration

__all__ = ["Leader", "SpeedController", "braking_distance", "idm_acceleration"]


def _towards(value: float, goal: float, up: float, down: float) -> float:
    """``value`` moved towards ``goal`` by at most ``up`` (increase) or ``down`` (decrease)."""
    return min(goal, value + up) if goal >= value else max(goal, value - down)


def braking_distance(closing: float, decel: float, max_decel: float, jerk: float) -> float:
    """Distance [m] the ego closes on a leader holding its speed while it sheds the closing
    speed ``closing`` [m/s] (> 0): its deceleration rises from ``decel`` (negative while it
    still accelerates; at most ``max_decel``) at ``jerk`` [m/s³] to ``max_decel`` [m/s²],
    then stays there."""
    decel = min(decel, max_decel)
    ramp = (max_decel - decel) / jerk
    shed = decel * ramp + 0.5 * jerk * ramp * ramp
    if shed >= closing:  # done within the ramp: 0.5 jerk t² + decel t = closing
        ramp = (math.sqrt(decel * decel + 2.0 * jerk * closing) - decel) / jerk
        shed = closing
    moved = closing * ramp - 0.5 * decel * ramp * ramp - jerk * ramp**3 / 6.0
    return moved + (closing - shed) ** 2 / (2.0 * max_decel)


class SpeedController:
    """Set speed, IDM gap keeping, minimal-risk and emergency braking on continuous pedals."""

    def __init__(self, speed: SpeedConfig, gap: GapConfig, set_speed: float,
                 emergency: EmergencyConfig | None = None, curve: CurveConfig | None = None,
                 cycle_time: float = 0.1) -> None:
        self.speed_config = speed
        self.gap_config = gap
        self.emergency_config = emergency if emergency is not None else EmergencyConfig()
        self.curve_config = curve if curve is not None else CurveConfig()
        self.cycle_time = cycle_time  # [s] how long a followed path is followed
        self.set_speed = set_speed
        self.command = 0.0  # [m/s²] rate-limited acceleration command
        self.integral = 0.0  # pedal units
        self.pedal = 0.0  # u in [-1, 1] after the slew limit
        self.gap_active = False
        self.emergency = False  # emergency braking under way

    def _emergency(self, speed: float, in_path: Sequence[Leader]) -> bool:
        """Whether to brake in an emergency this step (module docstring); sets
        ``emergency``."""
        closing = [(speed - leader.speed, leader.gap) for leader in in_path
                   if speed > leader.speed]
        if not self.emergency_config.enabled or not closing:
            self.emergency = False
        elif not self.emergency:
            c, margin = self.speed_config, self.emergency_config.margin
            self.emergency = any(
                braking_distance(rate, -self.command, c.max_decel, c.brake_jerk_limit)
                > gap - margin for rate, gap in closing)
        return self.emergency

    def curve_acceleration(self, speed: float, path: TrackedPath, station: float) -> float:
        """The curve speed's bound on the acceleration [m/s²] (``inf`` for none) at
        ``speed`` with the ego at road station ``station`` on the followed ``path``: the
        points of the path within the look-ahead whose curvature limits the speed below the
        set speed (:meth:`TrackedPath.slow_points`; looked for once per path, as far as the
        look-ahead reaches by the path's next replacement)."""
        c = self.curve_config
        if not c.enabled:
            return math.inf
        at = path.along_at(station)
        reach = speed * speed / (2.0 * c.reach_decel) + c.window
        ahead, limit2 = path.slow_points(c.lateral_acceleration, c.window,
                                         at + reach + speed * self.cycle_time, self.set_speed)
        if not len(ahead):
            return math.inf
        distance = ahead - at
        near = (distance > -c.window) & (distance < reach)
        if not near.any():
            return math.inf
        return float(np.min((limit2[near] - speed * speed)
                            / (2.0 * np.maximum(distance[near], 1.0))))

    def target_acceleration(self, speed: float, leaders: Sequence[Leader],
                            decel_request: float, curve: float = math.inf) -> float:
        """The wanted acceleration (step 1 of the module docstring; ``curve`` the curve
        speed's bound); sets ``gap_active``."""
        c = self.speed_config
        wanted = min(max(c.speed_gain * (self.set_speed - speed), -c.comfort_decel),
                     c.max_accel, curve)
        gap = min((max(idm_acceleration(self.gap_config, speed, self.set_speed, leader),
                        -leader.max_decel) for leader in leaders),
                  default=math.inf) if leaders else math.inf  # most steps have no leader
        self.gap_active = gap < wanted
        wanted = min(wanted, gap)
        if decel_request > 0.0:
            wanted = min(wanted, -decel_request)
        return max(wanted, -c.max_decel)

    def feed_forward(self, accel: float, speed: float) -> float:
        """Pedal signal that gives ``accel`` on a level road without losses."""
        c = self.speed_config
        if accel >= 0.0:
            available = min(c.full_throttle_accel, c.power_per_mass / max(speed, 1.0))
            return accel / available
        return accel / c.full_brake_decel

    def pedals(self, speed: float, measured_accel: float, dt: float,
               leaders: Sequence[Leader] = (), decel_request: float = 0.0,
               in_path: Sequence[Leader] = (), curve: float = math.inf
               ) -> tuple[float, float]:
        """(accelerator, brake) in [0, 1] for the next controller period ``dt``.

        ``measured_accel`` is the vehicle's longitudinal acceleration (body frame) [m/s²];
        ``decel_request`` a minimal-risk deceleration [m/s²] (0 for none); ``in_path`` the
        leaders that are targets in the ego's path, for emergency braking; ``curve`` the
        curve speed's bound on the acceleration (:meth:`curve_acceleration`).
        """
        c = self.speed_config
        if self._emergency(speed, in_path):
            self.command = measured_accel
            rate = self.emergency_config.pedal_rate * dt
            self.pedal = _towards(self.pedal, -1.0, rate, rate)
            return max(self.pedal, 0.0), max(-self.pedal, 0.0)
        wanted = self.target_acceleration(speed, leaders, decel_request, curve)
        self.command = _towards(self.command, wanted, c.jerk_limit * dt,
                                c.brake_jerk_limit * dt)
        if speed < c.standstill_speed and self.command <= 0.0:
            goal = -c.standstill_brake  # hold the car; nothing to integrate
        else:
            goal = self.feed_forward(self.command, speed) + self.integral
            at_end = (goal >= 1.0 and self.command > measured_accel) or (
                goal <= -1.0 and self.command < measured_accel)
            if not at_end:
                self.integral += c.feedback_gain * (self.command - measured_accel) * dt
                self.integral = min(max(self.integral, -c.feedback_limit), c.feedback_limit)
        goal = min(max(goal, -1.0), 1.0)
        self.pedal = _towards(self.pedal, goal, c.pedal_rate * dt, c.pedal_rate * dt)
        return max(self.pedal, 0.0), max(-self.pedal, 0.0)
