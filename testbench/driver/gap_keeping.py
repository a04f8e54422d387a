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
entering the path counts before it arrives. A target that the ego's own footprint overlaps
laterally by more than ``committed_overlap`` becomes a leader too once falling in behind it
would take ``committed_decel`` (below), whatever the plan says: the ego has not left that
lane yet, and a planned lane change may still fail (a car stopped in the lane, a blocked
plan a second later). But an ego already moving out of the lane (its own lateral speed,
``lateral_prediction_time`` ahead, at most until it reaches the target) is not committed to
it when falling in behind the car would let a car behind in the lanes it crosses or enters
close in on it (time to collision below ``rear_ttc`` with the ego at the speed of the car
ahead): braking for the car in a lane the ego is crossing puts it into the next lane slower than the
plan had it, in front of the traffic there (near-miss case 6070: crossing the middle lane
at 2.6 m/s sideways, the ego braked at 4.3 m/s² for a car 27 m ahead in that lane, entered
the left lane at 11.5 m/s, and the car 32 m behind in it at 18.4 m/s ran into it). With no
such car it stays committed (regression case 372: the car 26 m behind in the lane entered
is 14 m/s slower; braking for the lane being left there is what later gives room for a
cut-in).

A target in the path becomes a leader when waiting longer would take more than
``engage_decel`` of constant braking to fall in behind it at ``min_gap + v_target *
engage_headway`` (:meth:`LeaderSelector.required_decel`). Until then the planner may still
pass it: an IDM leader from the far end of the stopping distance would slow the ego behind
every slower car long before the planner's lane change (in the paper's scenario 1 the
planners pull out about 40-50 m behind the target, closing at 5.6 m/s; the engagement comes
at 36 m). Every leader's braking is bounded by :meth:`LeaderSelector.braking_bound`.

Hysteresis (:class:`testbench.config.controller.GapConfig`): a target once in the path stays
a leader while its overlap test passes with ``release_margin`` more clearance, and for at
least ``hold_time`` after it last passed the strict test.

The planner's stop request (a ``blocked`` plan's ``stop_s``, the first station it cannot
pass at the ego's current speed) is honoured through the targets that cause it: every target
ahead whose predicted station when the ego reaches ``stop_s`` lies within
``0.5 length + ego front + time_headway * v`` of ``stop_s`` becomes a leader at its real gap
and speed, braking as hard as :meth:`LeaderSelector.braking_bound` allows (at most
``comfort_decel`` while its gap is below ``min_gap``: a car level with the ego in the next
lane, which a hard brake would not make safer), not at all when, as it first explains the
stop, even the driver's deepest braking (``SpeedConfig.max_decel``) could not bring the ego
down to its speed ``min_gap`` behind it (the ego draws level with it whatever it does, and
braking only keeps it beside the car longer; near-miss case 6075: a car 10 m ahead in the
next lane, 11.7 m/s slower, began to change into the ego's lane; braking at up to 5 m/s²
kept the ego beside it while it came across, 0.12-0.18 m away; keeping its speed the ego is
past it first; a target that does enter the path is braked for by the path test above;
the choice is kept while the target explains the stop, so braking begun is not given up
when the brake's rise has let the need grow past that limit: regression case 372), and not
at all while a target closes in from behind (:func:`closing_from_behind`; fuzz scenario
141 of seed 2026: a truck changing into the ego's new lane from behind blocked the plan,
the stop was explained by a car two lanes to the right, and braking for it got the ego hit
from behind). So a plan blocked behind a slower car in the next lane, which the planner
may not pass on the right, makes the ego follow that car, and a plan blocked by a car
cutting in from the next lane brakes as soon as the planner predicts it, before the car's
footprint reaches the ego's path (regression case 372: capped at ``comfort_decel`` this
braking left a 20 m/s closing speed on a cut-in 47 m ahead until the footprint test engaged
1.1 s later). A stop point no target explains is a standing leader at ``stop_s``, braking
at most ``comfort_decel``, and not at all while a target closes in from behind
(:func:`closing_from_behind`).
The request is held ``hold_time`` after the last blocked plan, so a plan flickering between
blocked and ok does not switch the brake on and off.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from planner.records import Plan, RefinedPath
from testbench.config.controller import GapConfig, SpeedConfig
from testbench.driver.speed_control import Leader
from testbench.scenario.traffic import Target


class EgoLongitudinal(NamedTuple):
    """What gap keeping needs of the ego: station, speed, bumper offset, half width and
    lateral offset. (A named tuple: one is made every step.)"""

    s: float
    speed: float
    front: float
    half_width: float
    l: float = 0.0


def closing_from_behind(config: GapConfig, ego: EgoLongitudinal, ego_l: float,
                        ego_half_length: float, targets: list[Target]) -> bool:
    """True when a target behind the ego (at lateral offset ``ego_l``), laterally overlapping
    it (two half widths plus ``lateral_overlap``), closes in with a time to collision below
    ``rear_ttc``."""
    for target in targets:
        if target.s >= ego.s:
            continue
        gap = ego.s - target.s - ego_half_length - 0.5 * target.spec.length
        closing = target.vs - ego.speed
        overlap = abs(target.l - ego_l) <= (0.5 * target.spec.width + ego.half_width
                                             + config.lateral_overlap)
        if overlap and closing > 0.0 and gap < config.rear_ttc * closing:
            return True
    return False


class LeaderSelector:
    """Leaders for the speed controller, with hysteresis (module docstring)."""

    def __init__(self, config: GapConfig, max_decel: float = SpeedConfig.max_decel) -> None:
        self.config = config
        self.max_decel = max_decel  # [m/s²] the driver's deepest braking (SpeedConfig)
        self._last_l: tuple[float, float] | None = None  # (t, ego l) at the previous call
        self._last_in_path: dict[str, float] = {}  # target id -> last time it was in the path
        self._stop: tuple[float, float] | None = None  # (stop station, last request time)
        self._blocking: dict[str, float] = {}  # target id -> last time it explained a stop
        self._passing: dict[str, bool] = {}  # blocking target id -> passed, not braked for
        # the leaders of the last call that are targets on the path (footprint test, now)
        self.in_path: list[Leader] = []

    def look_ahead(self, speed: float) -> float:
        """Distance within which targets are considered [m]."""
        c = self.config
        return (speed * c.reaction_time + speed * speed / (2.0 * c.comfort_decel) + c.min_gap
                + speed * c.time_headway)

    def _clearance(self, path: RefinedPath, target: Target, ego: EgoLongitudinal, gap: float
                   ) -> float:
        """Lateral clearance [m] between the target's footprint and the ego on the path at
        the meeting station (negative when they overlap; the smaller of now and predicted)."""
        closing = ego.speed - target.vs
        meet_time = max(gap, 0.0) / closing if closing > 0.0 else 0.0
        meet = target.s + target.vs * meet_time
        l_path = float(np.interp(meet, path.s, path.l))  # end offset held past the end
        ahead = min(meet_time, self.config.lateral_prediction_time)
        half = 0.5 * target.spec.width + ego.half_width
        now = abs(target.l - l_path) - half
        predicted = abs(target.l + target.vl * ahead - l_path) - half
        return min(now, predicted)

    def required_decel(self, gap: float, speed: float, leader_speed: float) -> float:
        """Constant deceleration [m/s²] that brings the ego down to ``leader_speed`` at the
        engagement gap ``min_gap + leader_speed * engage_headway`` behind the leader."""
        c = self.config
        room = gap - c.min_gap - leader_speed * c.engage_headway
        closing = speed - leader_speed
        if closing <= 0.0:
            return 0.0 if room > 0.0 else math.inf
        return closing * closing / (2.0 * room) if room > 0.0 else math.inf

    def _explain_stop(self, stop_s: float, targets: list[Target], ego: EgoLongitudinal
                      ) -> list[str]:
        """Ids of the targets ahead that will be near ``stop_s`` when the ego gets there."""
        reach_time = max(stop_s - ego.s, 0.0) / max(ego.speed, 1.0)
        window = ego.front + self.config.time_headway * ego.speed
        return [target.spec.id for target in targets if target.s > ego.s
                and abs(target.s + target.vs * reach_time - stop_s)
                <= 0.5 * target.spec.length + window]

    def leaders(self, t: float, plan: Plan, targets: list[Target], ego: EgoLongitudinal,
                rear_threat: bool = False, followed: RefinedPath | None = None
                ) -> list[Leader]:
        """Every obstacle the ego must keep a gap to at time ``t`` (``rear_threat``: a target
        closes in from behind, see :func:`closing_from_behind`). ``followed`` is the path the
        driver follows when it is not the plan's (minimal-risk lane hold). Those of them that
        are targets whose footprint overlaps that path now (not through the hysteresis, nor
        the committed-lane test alone) are also left in :attr:`in_path`, for emergency
        braking (:class:`testbench.config.controller.EmergencyConfig`)."""
        path = plan.path if followed is None else followed
        c = self.config
        l_rate = self._lateral_rate(t, ego.l)
        out: list[Leader] = []
        self.in_path = []
        if plan.stop_request and plan.stop_s is not None:
            self._stop = (plan.stop_s, t)
            explained = self._explain_stop(plan.stop_s, targets, ego)
            for tid in explained:
                self._blocking[tid] = t
            if not explained and not rear_threat:
                out.append(Leader(plan.stop_s - ego.s - ego.front, 0.0, c.comfort_decel))
        elif (self._stop is not None and t - self._stop[1] <= c.hold_time
              and not self._blocking and not rear_threat):
            out.append(Leader(self._stop[0] - ego.s - ego.front, 0.0, c.comfort_decel))
        if self._blocking:  # usually empty
            self._blocking = {k: v for k, v in self._blocking.items() if t - v <= c.hold_time}
            self._passing = {k: v for k, v in self._passing.items() if k in self._blocking}
        reach = self.look_ahead(ego.speed)
        for target in targets:
            tid = target.spec.id
            if target.s <= ego.s:
                self._last_in_path.pop(tid, None)
                continue
            gap = target.s - ego.s - ego.front - 0.5 * target.spec.length
            if (tid in self._blocking and gap > 0.0 and not rear_threat  # maybe in the path
                    and not self._passes(tid, target, ego, gap)):
                # a car level with the ego (within min_gap) is not fallen in behind at once
                bound = (self.braking_bound(gap, ego.speed, target.vs) if gap > c.min_gap
                         else c.comfort_decel)
                out.append(Leader(gap, target.vs, bound))
            if gap > reach:
                continue
            clearance = self._clearance(path, target, ego, gap)
            required = self.required_decel(gap, ego.speed, target.vs)
            # still in the target's lane: the lane change the plan may promise is not made yet
            in_lane = (abs(target.l - ego.l) - 0.5 * target.spec.width - ego.half_width
                       + c.committed_overlap)
            if in_lane <= c.lateral_overlap + c.release_margin:  # where it can matter
                in_lane += self._leaving(target, ego, l_rate, gap, targets)
            on_path = clearance <= c.lateral_overlap
            engage = (on_path and required >= c.engage_decel) or (
                in_lane <= c.lateral_overlap and required >= c.committed_decel)
            clearance = min(clearance, in_lane)
            if engage or (clearance <= c.lateral_overlap and tid in self._last_in_path):
                self._last_in_path[tid] = t
            elif tid not in self._last_in_path:
                continue
            elif (clearance > c.lateral_overlap + c.release_margin
                  and t - self._last_in_path[tid] > c.hold_time):
                del self._last_in_path[tid]
                continue
            leader = Leader(gap, target.vs, self.braking_bound(gap, ego.speed, target.vs))
            out.append(leader)
            if on_path:
                self.in_path.append(leader)
        return out

    def _lateral_rate(self, t: float, l: float) -> float:
        """The ego's lateral speed [m/s]: the change of its offset since the previous call
        (the previous controller step; 0 on the first)."""
        last, self._last_l = self._last_l, (t, l)
        if last is None or t <= last[0]:
            return 0.0
        return (l - last[1]) / (t - last[0])

    def _leaving(self, target: Target, ego: EgoLongitudinal, l_rate: float, gap: float,
                 targets: list[Target]) -> float:
        """How much farther [m] from the target the ego counts for the committed test
        (module docstring): 0, or, when its lateral speed ``l_rate`` takes it farther from the
        target within ``lateral_prediction_time`` (at most until it reaches the target) and
        falling in behind the target would let a car behind close in on the way
        (:meth:`_braking_invites`), that farther offset's excess."""
        closing = ego.speed - target.vs
        ahead = min(max(gap, 0.0) / closing if closing > 0.0 else math.inf,
                    self.config.lateral_prediction_time)
        now, later = abs(target.l - ego.l), abs(target.l - ego.l - l_rate * ahead)
        if later <= now or not self._braking_invites(ego, l_rate * ahead, target.vs, targets):
            return 0.0
        return later - now

    def _braking_invites(self, ego: EgoLongitudinal, move: float, speed: float,
                         targets: list[Target]) -> bool:
        """True when a target behind the ego, laterally overlapping some offset between the
        ego's and the ego's moved by ``move`` (the lanes it crosses and enters), would close
        in with a time to collision below ``rear_ttc`` on an ego slowed to ``speed`` (the
        car ahead it would fall in behind; bumper gap taken with the ego's front overhang at
        both ends)."""
        c = self.config
        low, high = min(ego.l, ego.l + move), max(ego.l, ego.l + move)
        for other in targets:
            if other.s >= ego.s:
                continue
            closing = other.vs - speed
            gap = ego.s - other.s - ego.front - 0.5 * other.spec.length
            overlap = abs(other.l - min(max(other.l, low), high)) <= (
                0.5 * other.spec.width + ego.half_width + c.lateral_overlap)
            if overlap and closing > 0.0 and gap < c.rear_ttc * closing:
                return True
        return False

    def _passes(self, tid: str, target: Target, ego: EgoLongitudinal, gap: float) -> bool:
        """Whether the ego passes the target that explains a stop instead of braking for it,
        decided the first time it is asked while the target explains the stop (module
        docstring): when even the driver's deepest braking cannot bring the ego down to the
        target's speed ``min_gap`` behind it, the ego draws level with it whatever it does."""
        if tid not in self._passing:
            room = gap - self.config.min_gap
            closing = ego.speed - target.vs
            self._passing[tid] = (closing > 0.0 and room > 0.0
                                  and closing * closing / (2.0 * room) > self.max_decel)
        return self._passing[tid]

    def braking_bound(self, gap: float, speed: float, leader_speed: float) -> float:
        """The deepest braking [m/s²] a leader may ask for: 1.5 times what it takes to reach
        its speed at ``min_gap`` behind it, and at least ``comfort_decel`` (the IDM alone
        brakes far harder than needed when closing in at a moderate gap)."""
        c = self.config
        room = gap - c.min_gap
        if room <= 0.0:
            return math.inf
        closing = max(speed - leader_speed, 0.0)
        return max(c.comfort_decel, 1.5 * closing * closing / (2.0 * room))
