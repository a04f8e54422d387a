"""Minimal-risk braking: slow down in lane while the planner cannot plan normally.

The planner's status each cycle is ``ok``, ``fallback`` (its QP failed: the previous plan or
the lane centre) or ``blocked`` (no collision-free path: keep lane and stop before
``stop_s``). A planner that flickers between these from cycle to cycle is not driving the
car in any meaningful sense, so :class:`MinimalRisk` requests a comfortable deceleration
(``MinimalRiskConfig.decel``, at most 3 m/s²) once at least ``trigger_time`` of the last
``window`` seconds of cycles were not ``ok``, and withdraws it after ``release_time`` of
consecutive ``ok`` cycles. The lateral driver meanwhile follows the planner's fallback path
(the lane centre, or the previous plan); gap keeping may brake harder.
"""

from __future__ import annotations

from collections import deque

from planner.records import PlanStatus
from testbench.controller_config import MinimalRiskConfig


class MinimalRisk:
    """Tracks plan statuses over time and says how hard to brake (0 for not at all)."""

    def __init__(self, config: MinimalRiskConfig, cycle_time: float) -> None:
        self.config = config
        self.cycle_time = cycle_time
        self._recent: deque[bool] = deque(maxlen=max(1, round(config.window / cycle_time)))
        self._ok_streak = 0
        self.active = False

    def update(self, status: PlanStatus) -> None:
        """Record one planning cycle's status."""
        ok = status is PlanStatus.OK
        self._recent.append(not ok)
        self._ok_streak = self._ok_streak + 1 if ok else 0
        degraded = sum(self._recent) * self.cycle_time
        if self.config.enabled and degraded >= self.config.trigger_time - 1e-9:
            self.active = True
        elif self.active and self._ok_streak * self.cycle_time >= self.config.release_time - 1e-9:
            self.active = False

    @property
    def decel(self) -> float:
        """Requested deceleration [m/s²] (0 when inactive)."""
        return self.config.decel if self.active else 0.0
