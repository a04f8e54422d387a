"""The shipped end-of-run monitors' limits (:mod:`testbench.sim.monitors` says what each
monitor checks); a scenario's ``[monitors]`` table overrides them."""

from __future__ import annotations

import math
from dataclasses import dataclass

from testbench.config.overrides import check_ranges


@dataclass(frozen=True)
class MonitorConfig:
    """Limits of the shipped monitors (:mod:`testbench.sim.monitors` says what each bounds)."""

    off_road_margin: float = 0.5  # [m] footprint past the outer road edge
    exact_corner_radius: float = 400.0  # [m] below this road radius the corners are projected
    heading_limit: float = 0.5  # [rad] heading relative to the road
    slip_limit: float = 0.15  # [rad] body side-slip angle
    slip_min_speed: float = 5.0  # [m/s] side slip is checked above this speed
    hold_time: float = 0.2  # [s] heading or slip beyond its limit this long
    reverse_speed: float = 0.5  # [m/s] moving backwards faster than this

    def __post_init__(self) -> None:
        check_ranges(self, {"heading_limit": math.pi, "slip_limit": 0.5 * math.pi,
                            "hold_time": 60.0},
                     {"off_road_margin": 100.0, "slip_min_speed": 100.0,
                      "exact_corner_radius": 1e6,
                      "reverse_speed": 100.0})
