"""Which obstacles the ego keeps a gap to: targets in (or entering) its path, and the
planner's stop point.

Every controller step :meth:`LeaderSelector.leaders` looks at every target ahead of the ego
whose gap is below the look-ahead distance

    D = v * reaction_time + v² / (2 comfort_decel) + min_gap + v * time_headway,

the distance a driver needs to stop comfortably behind a standing car, whatever the planned
path's length. A target is *in the path* when, at the station where the ego reaches it (at
the current speeds; its current station if it is not slower), its footprint overlaps the
planned path's lateral offset there (the end offset beyond the path's end, where the driver
follows the path's extension) within the two half widths plus ``lateral_overlap``. Its
offset is taken now and ``lateral_prediction_time`` ahead at its lateral speed, so a target
entering the path counts before it arrives.

Hysteresis (:class:`testbench.controller_config.GapConfig`): a target once in the path stays
a leader while its overlap test passes with ``release_margin`` more clearance, and for at
least ``hold_time`` after it last passed the strict test. The planner's stop request (a
``blocked`` plan's ``stop_s``) is a standing leader, held ``hold_time`` after the last
request at the last requested station, so a plan flickering between blocked and ok does not
switch the brake on and off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.records import Plan
from testbench.controller_config import GapConfig
from testbench.speed_control import Leader
from testbench.traffic import Target


@dataclass(frozen=True)
class EgoLongitudinal:
    """What gap keeping needs of the ego: station, speed, bumper offset and half width."""

    s: float
    speed: float
    front: float
    half_width: float


class LeaderSelector:
    """Leaders for the speed controller, with hysteresis (module docstring)."""

    def __init__(self, config: GapConfig) -> None:
        self.config = config
        self._last_in_path: dict[str, float] = {}  # target id -> last time it was in the path
        self._stop: tuple[float, float] | None = None  # (stop station, last request time)

    def look_ahead(self, speed: float) -> float:
        """Distance within which targets are considered [m]."""
        c = self.config
        return (speed * c.reaction_time + speed * speed / (2.0 * c.comfort_decel) + c.min_gap
                + speed * c.time_headway)

    def _clearance(self, plan: Plan, target: Target, ego: EgoLongitudinal, gap: float
                   ) -> float:
        """Lateral clearance [m] between the target's footprint and the ego on the path at
        the meeting station (negative when they overlap); the smaller of now and predicted."""
        closing = ego.speed - target.vs
        meet_time = max(gap, 0.0) / closing if closing > 0.0 else 0.0
        meet = target.s + target.vs * meet_time
        path = plan.path
        l_path = float(np.interp(meet, path.s, path.l))  # end offset held past the end
        ahead = min(meet_time, self.config.lateral_prediction_time)
        half = 0.5 * target.spec.width + ego.half_width
        now = abs(target.l - l_path) - half
        predicted = abs(target.l + target.vl * ahead - l_path) - half
        return min(now, predicted)

    def leaders(self, t: float, plan: Plan, targets: list[Target], ego: EgoLongitudinal
                ) -> list[Leader]:
        """Every obstacle the ego must keep a gap to at time ``t``."""
        c = self.config
        out: list[Leader] = []
        if plan.stop_request and plan.stop_s is not None:
            self._stop = (plan.stop_s, t)
        if self._stop is not None:
            stop_s, since = self._stop
            if t - since <= c.hold_time:
                out.append(Leader(stop_s - ego.s - ego.front, 0.0))
            else:
                self._stop = None
        reach = self.look_ahead(ego.speed)
        for target in targets:
            if target.s <= ego.s:
                self._last_in_path.pop(target.spec.id, None)
                continue
            gap = target.s - ego.s - ego.front - 0.5 * target.spec.length
            if gap > reach:
                continue
            clearance = self._clearance(plan, target, ego, gap)
            tid = target.spec.id
            if clearance <= c.lateral_overlap:
                self._last_in_path[tid] = t
            elif tid not in self._last_in_path:
                continue
            elif (clearance > c.lateral_overlap + c.release_margin
                  and t - self._last_in_path[tid] > c.hold_time):
                del self._last_in_path[tid]
                continue
            out.append(Leader(gap, target.vs))
        return out
