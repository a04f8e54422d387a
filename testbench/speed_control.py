"""Longitudinal driver: PI speed control on the pedals with IDM gap keeping.

The speed error fed to the PI law is ``v_set - v`` while cruising. When a leader is in the
ego's path (or the planner requests a stop before ``stop_s``, treated as a standing leader
there) the Intelligent Driver Model acceleration

    a = a_max [1 - (v / v_set)^4 - (s* / gap)^2],  s* = s0 + v T + v dv / (2 sqrt(a_max b))

is turned into a speed error ``a * tau`` and the smaller of the two errors is used. The PI
output ``u`` in [-1, 1] is split into accelerator (u > 0) and brake (u < 0, times
``brake_gain``). Anti-windup: the integrator is frozen while the output is saturated in the
direction of the error, and bounded by ``integral_limit``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from testbench.controller_config import GapConfig, SpeedConfig


@dataclass(frozen=True)
class Leader:
    """The closest obstacle ahead in the ego's path: bumper-to-bumper gap and its speed."""

    gap: float
    speed: float


def idm_acceleration(config: GapConfig, speed: float, set_speed: float, leader: Leader) -> float:
    """IDM acceleration [m/s²] behind ``leader``."""
    dv = speed - leader.speed
    desired = config.min_gap + max(
        0.0,
        speed * config.time_headway
        + speed * dv / (2.0 * math.sqrt(config.max_accel * config.comfort_decel)),
    )
    free = 1.0 - (speed / max(set_speed, 0.1)) ** 4
    return config.max_accel * (free - (desired / max(leader.gap, 0.1)) ** 2)


class SpeedController:
    """PI pedal controller holding a set speed, with IDM gap keeping."""

    def __init__(self, speed: SpeedConfig, gap: GapConfig, set_speed: float) -> None:
        self.speed_config = speed
        self.gap_config = gap
        self.set_speed = set_speed
        self.integral = 0.0
        self.gap_active = False

    def pedals(self, speed: float, dt: float, leader: Leader | None) -> tuple[float, float]:
        """(accelerator, brake) in [0, 1] for the next controller period ``dt``."""
        c = self.speed_config
        error = self.set_speed - speed
        self.gap_active = False
        if leader is not None:
            gap_error = (
                idm_acceleration(self.gap_config, speed, self.set_speed, leader)
                * self.gap_config.speed_time_constant
            )
            if gap_error < error:
                error = gap_error
                self.gap_active = True
        u = c.kp * error + c.ki * self.integral
        saturated = (u >= 1.0 and error > 0.0) or (u <= -1.0 and error < 0.0)
        if not saturated:
            bound = c.integral_limit / c.ki if c.ki > 0.0 else 0.0
            self.integral = min(max(self.integral + error * dt, -bound), bound)
        u = min(max(u, -1.0), 1.0)
        if u >= 0.0:
            return u, 0.0
        return 0.0, min(-u * c.brake_gain, 1.0)
