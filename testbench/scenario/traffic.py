"""Target vehicles: footprints moving along the road in Frenet coordinates.

Each target follows its lane at a speed that is constant, a piecewise-linear profile in time
(:class:`SpeedProfile`) or changed at a trigger (:class:`LaneChange` with ``speed``, a cut-in).
A lane change moves the target's centre laterally with the quintic smooth-step
``q(tau) = 10 tau³ - 15 tau⁴ + 6 tau⁵`` over ``duration`` seconds (zero lateral speed and
acceleration at both ends). Triggers fire at a time or when the longitudinal gap
``target.s - ego.s`` (centre to centre, positive when the target is ahead) falls below a value.
Everything is deterministic: the state after a step depends only on the previous state, the
step and the ego's station.

A replayed target (:class:`ReplaySpec`, e.g. a CommonRoad dynamic obstacle) follows a recorded
trajectory instead: position, heading and speed linearly interpolated between the recorded
time steps, its Frenet pose by projecting the position on the road, its Frenet velocity from
the recorded speed along the recorded heading. In the traffic mode ``replay`` it does not
react to the ego. Before its first and after its last recorded step it is not in the scene:
its pose is NaN, it is handed to no planner, and the loop's gap and collision checks
(comparisons with NaN) skip it.

In the traffic mode ``reactive`` (:data:`TRAFFIC_MODES`; nuPlan's reactive agents) a replayed
target is a :class:`ReactiveTarget`: it keeps its recorded path, but its speed along it
follows the Intelligent Driver Model (:mod:`testbench.scenario.idm`, Treiber 2000) when the
ego, or another target off its recording, is ahead of it on that path, and it returns to its
recorded motion when the way is clear. Both modes are deterministic.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from planner.records import ObstacleTrack
from testbench.scenario.idm import Leader, idm_acceleration
from testbench.scenario.road import Road


@dataclass(frozen=True)
class SpeedProfile:
    """Speed [m/s] piecewise-linear in time [s], held constant outside ``times``."""

    times: tuple[float, ...]
    speeds: tuple[float, ...]

    def at(self, t: float) -> float:
        """Speed at time ``t``."""
        ts, vs = self.times, self.speeds
        if t <= ts[0]:
            return vs[0]
        for i in range(1, len(ts)):
            if t <= ts[i]:
                w = (t - ts[i - 1]) / (ts[i] - ts[i - 1])
                return vs[i - 1] + w * (vs[i] - vs[i - 1])
        return vs[-1]


@dataclass(frozen=True)
class Trigger:
    """Fires at ``at_time`` [s] or once ``target.s - ego.s`` <= ``gap_below`` [m]."""

    at_time: float | None = None
    gap_below: float | None = None

    def fired(self, t: float, gap: float) -> bool:
        """True when the condition holds at time ``t`` with longitudinal ``gap``."""
        if self.at_time is not None:
            return t >= self.at_time
        return self.gap_below is not None and gap <= self.gap_below


@dataclass(frozen=True)
class LaneChange:
    """Move to ``to_lane`` over ``duration`` s once ``trigger`` fires; with ``speed`` [m/s]
    the target also changes speed towards it at ``accel`` [m/s²] (a cut-in)."""

    to_lane: int
    duration: float
    trigger: Trigger
    speed: float | None = None
    accel: float = 2.0


@dataclass(frozen=True)
class TargetSpec:
    """A target as the scenario defines it (speeds in m/s, sizes in m)."""

    id: str
    lane: int
    s0: float
    speed: float
    length: float = 4.9
    width: float = 1.9
    profile: SpeedProfile | None = None
    lane_changes: tuple[LaneChange, ...] = ()


def smooth_step(tau: float) -> tuple[float, float]:
    """Quintic q(tau) and dq/dtau on [0, 1] (clamped outside)."""
    if tau <= 0.0:
        return 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0
    t2 = tau * tau
    return t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2), 30.0 * t2 * (1.0 - 2.0 * tau + t2)


class Target:
    """One target's state: Frenet pose and velocity, and its world pose through the road."""

    present = True  # always in the scene (a replayed target may not be)

    def __init__(self, spec: TargetSpec, road: Road) -> None:
        self.spec = spec
        self.road = road
        self.s = spec.s0
        self.l = road.lane_center(spec.lane)
        self.vs = spec.profile.at(0.0) if spec.profile is not None else spec.speed
        self.vl = 0.0
        self._pending = list(spec.lane_changes)
        self._active: tuple[LaneChange, float, float] | None = None  # change, t0, l_from
        self._speed_goal: tuple[float, float] | None = None  # speed, accel
        self.x = self.y = self.yaw = 0.0
        self._update_pose()

    def _update_pose(self) -> None:
        rx, ry, th, k, _ = self.road.pose_at(self.s)
        self.x = rx - self.l * math.sin(th)
        self.y = ry + self.l * math.cos(th)
        self.yaw = th + math.atan2(self.vl, max(self.vs * (1.0 - k * self.l), 1e-6))

    def _speed(self, t: float, dt: float) -> float:
        if self._speed_goal is not None:
            goal, accel = self._speed_goal
            step = accel * dt
            return min(max(goal, self.vs - step), self.vs + step)
        if self.spec.profile is not None:
            return self.spec.profile.at(t)
        return self.vs

    def step(self, t: float, dt: float, ego_s: float) -> None:
        """Advance from ``t`` to ``t + dt`` with the ego at station ``ego_s``."""
        if self._active is None and self._pending and self._pending[0].trigger.fired(
            t, self.s - ego_s
        ):
            change = self._pending.pop(0)
            self._active = (change, t, self.l)
            if change.speed is not None:
                self._speed_goal = (change.speed, change.accel)
        v_new = self._speed(t + dt, dt)
        self.s += 0.5 * (self.vs + v_new) * dt
        self.vs = v_new
        if self._active is not None:
            change, t0, l_from = self._active
            l_to = self.road.lane_center(change.to_lane)
            q, dq = smooth_step((t + dt - t0) / change.duration)
            self.l = l_from + (l_to - l_from) * q
            self.vl = (l_to - l_from) * dq / change.duration
            if q >= 1.0:
                self._active = None
        self._update_pose()

    def track(self) -> ObstacleTrack:
        """The target as the planner sees it (Frenet centre, size, Frenet velocity)."""
        return ObstacleTrack(self.spec.id, self.s, self.l, self.spec.length, self.spec.width,
                             self.vs, self.vl)


@dataclass(frozen=True)
class ReplaySpec:
    """A target that replays a recorded trajectory: at ``times`` [s] (increasing) the centre
    ``x``, ``y`` [m], heading ``yaw`` [rad] and speed [m/s] along it; footprint [m]."""

    id: str
    times: tuple[float, ...]
    x: tuple[float, ...]
    y: tuple[float, ...]
    yaw: tuple[float, ...]
    speed: tuple[float, ...]
    length: float
    width: float

    def __post_init__(self) -> None:
        n = len(self.times)
        if n < 1 or any(len(v) != n for v in (self.x, self.y, self.yaw, self.speed)):
            raise ValueError(f"replayed target {self.id!r}: times, x, y, yaw and speed must be "
                             f"equally long and non-empty")
        if any(b <= a for a, b in zip(self.times, self.times[1:], strict=False)):
            raise ValueError(f"replayed target {self.id!r}: times must increase")


class MovingBox(NamedTuple):
    """A vehicle's footprint and speed as a reactive target sees it: centre ``x``, ``y`` [m],
    heading ``yaw`` [rad], ``length``, ``width`` [m], ``speed`` [m/s] along its heading. (A
    named tuple: the loop makes one for the ego every step.)"""

    x: float
    y: float
    yaw: float
    length: float
    width: float
    speed: float


class PosedTarget:
    """A target placed by its world pose: what the loop reads of a :class:`Target` (``x``,
    ``y``, ``yaw``, the Frenet ``s``, ``l``, ``vs``, ``vl``, ``present`` and ``spec``'s id,
    length and width), the Frenet state found by projecting the pose on the road."""

    spec: ReplaySpec | SeenSpec

    def __init__(self, road: Road) -> None:
        self.road = road
        self._s_hint: float | None = None
        self._vacate()

    def _vacate(self) -> None:
        """Out of the scene: every state NaN."""
        self.present = False
        self.x = self.y = self.yaw = self.s = self.l = self.vs = self.vl = math.nan
        self._s_hint = None

    def _set_pose(self, x: float, y: float, yaw: float, speed: float,
                  slip: float = 0.0) -> None:
        """In the scene at centre (``x``, ``y``), heading ``yaw``, ``speed`` along the course
        ``yaw + slip``; the Frenet pose by projection on the road, the Frenet velocity from
        the speed."""
        self.present = True
        self.x, self.y, self.yaw = x, y, yaw
        if self._s_hint is None:
            s, _ = self.road.to_frenet(np.array([self.x]), np.array([self.y]))
            self._s_hint = float(s[0])
        self.s, self.l, (_, _, th, k, _) = self.road.locate(self.x, self.y, self._s_hint)
        self._s_hint = self.s
        course = self.yaw + slip
        self.vs = speed * math.cos(course - th) / (1.0 - k * self.l)
        self.vl = speed * math.sin(course - th)

    def track(self) -> ObstacleTrack:
        """The target as the planner sees it, from its current state."""
        return ObstacleTrack(self.spec.id, self.s, self.l, self.spec.length, self.spec.width,
                             self.vs, self.vl)


class ReplayTarget(PosedTarget):
    """A :class:`ReplaySpec` in the scene."""

    def __init__(self, spec: ReplaySpec, road: Road) -> None:
        self.spec = spec
        super().__init__(road)
        self._times = np.asarray(spec.times)
        self._samples = np.array([spec.x, spec.y, np.unwrap(spec.yaw), spec.speed])
        self._place(0.0)

    def _recorded(self, t: float) -> bool:
        """True when ``t`` lies within the recording (its first to its last step)."""
        ts = self._times
        return bool(ts[0] - 1e-9 <= t <= ts[-1] + 1e-9)

    def _place(self, t: float) -> None:
        """The recorded state at ``t``, or out of the scene outside the recording."""
        if not self._recorded(t):
            self._vacate()
            return
        ts = self._times
        x, y, yaw, speed = (float(np.interp(t, ts, row)) for row in self._samples)
        self._set_pose(x, y, yaw, speed)

    def step(self, t: float, dt: float, ego_s: float) -> None:
        """Move to the recorded state at ``t + dt`` (the ego's station is not used)."""
        del ego_s
        self._place(t + dt)


@dataclass(frozen=True)
class SeenSpec:
    """A reported target's name and footprint [m]."""

    id: str
    length: float
    width: float


class SeenTarget(PosedTarget):
    """A target as another simulator reports it (the planner FMU's ``target[i]`` inputs):
    each step :meth:`see` sets its world pose, speed along its heading and footprint. A slot
    reported invalid, or with a non-finite value or an empty footprint, is not in the
    scene. ``spec`` names the target (default: after its slot) and gives its footprint
    until a report changes it."""

    def __init__(self, slot: int, road: Road, spec: SeenSpec | None = None) -> None:
        self.spec = spec if spec is not None else SeenSpec(f"target[{slot}]", math.nan,
                                                           math.nan)
        super().__init__(road)

    def see(self, valid: bool, x: float, y: float, yaw: float, vx: float, vy: float,
            length: float, width: float) -> None:
        """This step's report of the slot: centre, heading, velocity in the target's body
        frame (``vx`` along its heading, ``vy`` to its left) and footprint."""
        if not (valid and all(map(math.isfinite, (x, y, yaw, vx, vy)))
                and length > 0.0 and width > 0.0 and math.isfinite(length + width)):
            self._vacate()
            return
        if (length, width) != (self.spec.length, self.spec.width):
            self.spec = SeenSpec(self.spec.id, length, width)
        self._set_pose(x, y, yaw, math.hypot(vx, vy), math.atan2(vy, vx))


TRAFFIC_MODES = ("replay", "reactive")
"""How replayed targets move: ``replay`` their recordings exactly, or ``reactive`` (module
docstring, :class:`ReactiveTarget`)."""


@dataclass(frozen=True)
class ReactiveParams:
    """The reactive traffic's parameters (docs/scenarios.md, "Traffic modes").

    The IDM's (:mod:`testbench.scenario.idm`; Treiber, Hennecke and Helbing 2000): ``min_gap``
    s0 and ``comfort_decel`` b as in the paper (2 m; b rounded to 1.5 m/s² from 1.67);
    ``time_headway`` T and ``max_accel`` a_max for congested recorded traffic: T = 1.0 s
    (US 101's car-468 follows the ego at about 0.9 s at the start; the paper's 1.6 s takes the
    reactive cars further from their recordings: 17.9 m instead of 15.3 m at most on
    USA_US101-4_1_T-1, 40.3 m instead of 25.9 m on USA_US101-11_4_T-1, proposed planner),
    a_max = 1.0 m/s². The desired speed is the recording's (the free-road term is replaced
    by the return to the recorded station). Besides: ``max_decel``, the deepest braking
    [m/s²]; ``catch_up_speed`` [m/s], how much faster than its recording a target may drive
    back to it; ``look_ahead`` [m], how far along its path a target looks for an obstacle;
    ``lateral_margin`` [m], added to the two half widths in the corridor test;
    ``join_tolerance`` [m], how close below its recorded station a target rejoins its
    recording.
    """

    min_gap: float = 2.0  # s0 [m]
    time_headway: float = 1.0  # T [s]
    max_accel: float = 1.0  # a_max [m/s²]
    comfort_decel: float = 1.5  # b [m/s²]
    max_decel: float = 8.0  # [m/s²] about the tyres' limit on a dry road
    catch_up_speed: float = 3.0  # [m/s] at most this faster than its recording, returning
    look_ahead: float = 100.0  # [m]
    lateral_margin: float = 0.2  # [m]
    join_tolerance: float = 1e-4  # [m]


class ReactiveTarget(ReplayTarget):
    """A replayed target that keeps its recorded path but not always its recorded timing.

    Its path is the recorded centre's polyline, parametrised by arc length (the station
    ``sigma``; where it stood still the polyline has no length); ``s_rec(t)`` is the station
    of the recorded centre at ``t`` (linear between recorded steps, like the replay) and
    ``v_rec = (s_rec(t + dt) - s_rec(t)) / dt`` its rate over the step. ``v`` is the
    target's speed: ``v_rec`` of the last step while on its recording (the recorded speed
    at its first step), its own while off it; the parameters are :class:`ReactiveParams`. Each
    step from ``t`` to ``t + dt`` (:meth:`react`, then :meth:`step`):

    1. Leader: the nearest obstacle ahead on its path: the ego, or another reactive target
       that is off its recording (one on its recording moves as recorded, which the
       recording already accounts for), whose centre projects on the path ahead of its own
       centre, at most ``look_ahead`` ahead (bumper to bumper), and within the path's
       corridor (:meth:`leader`). ``a_idm`` is the IDM interaction behind it
       (:func:`~testbench.scenario.idm.idm_acceleration` with no free-road term,
       ``a_max [1 - (s* / gap)²]``), ``+inf`` without a leader; the target *yields* when
       ``a_idm < 0``, i.e. the leader is closer than the IDM's desired gap s*. Yielding and
       faster than the leader, ``a_idm`` is at most ``-(v - v_lead)² / (2 (gap - s0))``
       (``-max_decel`` once ``gap <= s0``), the constant deceleration that stops it s0
       behind a leader that holds its speed (the IDM alone may stop a few decimetres
       inside s0).
    2. On its recording (``sigma = s_rec(t)``) and not yielding, it moves to its recorded
       state at ``t + dt``: the same operations as :class:`ReplayTarget`, the same bits.
    3. Otherwise it accelerates at ``a = max(min(a_idm, a_back), -max_decel)`` over the
       step. ``a_back``, the return to the recording, is ``+inf`` on its recording or
       within ``join_tolerance`` below it; else, with ``e = s_rec(t) - sigma`` and
       ``r = v - v_rec``, it is the constant deceleration ``-r² / (2 e)`` that lands the
       target on its recorded station at the recorded speed once ``r > 0`` and
       ``r² >= 2 comfort_decel e``, and ``max_accel`` before that. The speed never goes
       below 0 (stopping within the step, it covers ``v² / (2 |a|)``).
    4. Its new station is ``sigma' = sigma + (v + v') dt / 2``. It is on its recording at
       ``t + dt`` (recorded state, ``v = v_rec``) when ``sigma'`` reaches ``s_rec(t + dt)``
       (it never passes its recorded station), or, not yielding, comes within
       ``join_tolerance`` of it; else it stands on its path at ``sigma'`` (centre and
       heading linear in the station between the path's points) at speed ``v'``.

    Outside its recording's time span it is not in the scene, like a replayed target.
    """

    def __init__(self, spec: ReplaySpec, road: Road, params: ReactiveParams) -> None:
        super().__init__(spec, road)
        self.params = params
        x, y, yaw = self._samples[0], self._samples[1], self._samples[2]
        self._s_rec = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))))
        # the path's points: each place the recorded centre moved to (standing adds none)
        keep = [0]
        for i in range(1, len(x)):
            if self._s_rec[i] > self._s_rec[keep[-1]]:
                keep.append(i)
        self._path = np.array([self._s_rec[keep], x[keep], y[keep], yaw[keep]])
        self._path_s = self._path[0].tolist()  # the path's stations, for bisect
        self._seg_length = np.diff(self._path[0])
        seg = np.diff(self._path[1:3], axis=1)
        self._unit = seg / self._seg_length  # (2, segments) unit tangents
        self._heading = np.arctan2(seg[1], seg[0])
        self._time_list, self._s_rec_list = self._times.tolist(), self._s_rec.tolist()
        self.on_record = True
        self.station = self._station_at(0.0)
        self.speed = float(np.interp(0.0, self._times, self._samples[3]))
        # this step's decision (react): acceleration (None: as recorded), whether it yields
        # to a leader closer than the IDM's desired gap, s_rec(t + dt) and v_rec
        self._accel: float | None = None
        self._yielding = False
        self._s_next = self._v_rec = 0.0

    @staticmethod
    def moves(spec: ReplaySpec) -> bool:
        """True when the recorded centre moves at all (a standing one has no path)."""
        return len(set(zip(spec.x, spec.y, strict=True))) > 1

    def _station_at(self, t: float) -> float:
        """``s_rec(t)``: linear between the recorded steps, held outside them."""
        ts, ss = self._time_list, self._s_rec_list
        i = bisect.bisect_right(ts, t) - 1
        if i < 0:
            return ss[0]
        if i >= len(ts) - 1:
            return ss[-1]
        return ss[i] + (t - ts[i]) / (ts[i + 1] - ts[i]) * (ss[i + 1] - ss[i])

    def box(self) -> MovingBox:
        """Its footprint and speed, as other reactive targets see it."""
        return MovingBox(self.x, self.y, self.yaw, self.spec.length, self.spec.width,
                         self.speed)

    def leader(self, obstacles: Sequence[MovingBox]) -> Leader | None:
        """The nearest of ``obstacles`` ahead on the path (rule 1 of the class docstring):
        its bumper-to-bumper gap along the path and its speed along the path there.

        An obstacle's centre is projected on the nearest path segment (beyond the path's
        last point, on its last segment's extension); it is in the corridor when its
        distance from the path is below half this target's width, plus the half extent of
        its footprint across the path there, plus ``lateral_margin``."""
        p = self.params
        half_length, half_width = 0.5 * self.spec.length, 0.5 * self.spec.width
        reach = p.look_ahead + half_length
        cos_yaw, sin_yaw = math.cos(self.yaw), math.sin(self.yaw)
        path = self._path
        window: slice | None = None  # the path's segments within reach, once needed
        nearest: Leader | None = None
        for box in obstacles:
            dx, dy = box.x - self.x, box.y - self.y
            far = reach + 0.5 * (box.length + box.width)
            if dx * cos_yaw + dy * sin_yaw <= 0.0 or dx * dx + dy * dy > far * far:
                continue  # behind its centre, or beyond the look-ahead
            if window is None:
                n_segments = len(self._path_s) - 1
                first = min(max(bisect.bisect_right(self._path_s, self.station) - 1, 0),
                            n_segments - 1)
                last = bisect.bisect_right(self._path_s, self.station + reach)
                window = slice(first, min(max(last, first + 1), n_segments))
            first = window.start
            rel_x, rel_y = box.x - path[1, window], box.y - path[2, window]
            ux, uy = self._unit[0, window], self._unit[1, window]
            along = rel_x * ux + rel_y * uy
            across = ux * rel_y - uy * rel_x
            beyond = along - np.clip(along, 0.0, self._seg_length[window])
            j = int(np.argmin(beyond * beyond + across * across))
            station = float(path[0, first + j] + along[j])
            turn = box.yaw - float(self._heading[first + j])
            c, s = abs(math.cos(turn)), abs(math.sin(turn))
            if abs(float(across[j])) >= (half_width + 0.5 * (box.length * s + box.width * c)
                                          + p.lateral_margin) or station <= self.station:
                continue
            gap = station - self.station - half_length - 0.5 * (box.length * c + box.width * s)
            if gap <= p.look_ahead and (nearest is None or gap < nearest.gap):
                nearest = Leader(gap, box.speed * math.cos(turn))
        return nearest

    def react(self, t: float, dt: float, obstacles: Sequence[MovingBox]) -> None:
        """Decide this step's motion (rules 1-3 of the class docstring) from the state at
        ``t``; ``obstacles`` excludes this target."""
        self._accel = None
        s_now, self._s_next = self._station_at(t), self._station_at(t + dt)
        self._v_rec = (self._s_next - s_now) / dt
        if not self.present:
            return
        p = self.params
        leader = self.leader(obstacles)
        a_idm = (idm_acceleration(p, self.speed, math.inf, leader) if leader is not None
                 else math.inf)
        self._yielding = a_idm < 0.0
        if self.on_record and not self._yielding:
            return
        if leader is not None and self._yielding and self.speed > leader.speed:
            room = leader.gap - p.min_gap  # stop at s0 behind it, were it to hold its speed
            a_idm = min(a_idm, -(self.speed - leader.speed) ** 2 / (2.0 * room) if room > 0.0
                        else -p.max_decel)
        a_back = math.inf
        e = s_now - self.station
        if not self.on_record and e > p.join_tolerance:
            r = self.speed - self._v_rec
            a_back = (-r * r / (2.0 * e) if r > 0.0 and r * r >= 2.0 * p.comfort_decel * e
                      else min(max((p.catch_up_speed - r) / dt, -p.comfort_decel),
                               p.max_accel))
        self._accel = max(min(a_idm, a_back), -p.max_decel)

    def step(self, t: float, dt: float, ego_s: float) -> None:
        """Move to ``t + dt`` as :meth:`react` (called first) decided (rule 4 of the class
        docstring)."""
        del ego_s
        accel, recorded = self._accel, self._s_next
        if accel is not None and self._recorded(t + dt):
            v = self.speed + accel * dt
            station = self.station + (0.5 * (self.speed + v) * dt if v >= 0.0
                                      else self.speed ** 2 / (-2.0 * accel))
            rejoin = station >= (recorded if self._yielding
                                 else recorded - self.params.join_tolerance)
            if not rejoin:
                self.station, self.speed, self.on_record = station, max(v, 0.0), False
                self._place_on_path(station)
                return
        was_present = self.present
        self._place(t + dt)
        self.speed = (self._v_rec if was_present
                      else float(np.interp(t + dt, self._times, self._samples[3])))
        self.station, self.on_record = recorded, True

    def _place_on_path(self, station: float) -> None:
        """In the scene at ``station`` on its path (centre and heading linear between the
        path's points), at its current speed."""
        path = self._path
        i = min(max(bisect.bisect_right(self._path_s, station) - 1, 0), len(self._path_s) - 2)
        w = (station - self._path_s[i]) / float(self._seg_length[i])
        x, y, yaw = (float(path[row, i] + w * (path[row, i + 1] - path[row, i]))
                     for row in (1, 2, 3))
        self._set_pose(x, y, yaw, self.speed)


class Traffic:
    """All targets of a scenario, stepped together.

    With ``mode = "reactive"`` every replayed target whose recorded centre moves is a
    :class:`ReactiveTarget`; each step all of them decide from the state at the step's start
    (the ego's and every target's), in the targets' order, then all move, so the order
    does not change the result."""

    def __init__(self, specs: tuple[TargetSpec | ReplaySpec, ...], road: Road,
                 mode: str = "replay") -> None:
        if mode not in TRAFFIC_MODES:
            raise ValueError(f"traffic mode {mode!r}: expected one of {', '.join(TRAFFIC_MODES)}")
        params = ReactiveParams()
        self.targets: list[Target | ReplayTarget] = []
        for spec in specs:
            if not isinstance(spec, ReplaySpec):
                self.targets.append(Target(spec, road))
            elif mode == "reactive" and ReactiveTarget.moves(spec):
                self.targets.append(ReactiveTarget(spec, road, params))
            else:
                self.targets.append(ReplayTarget(spec, road))
        self._reactive = [t for t in self.targets if isinstance(t, ReactiveTarget)]

    def step(self, t: float, dt: float, ego_s: float, ego: MovingBox | None = None) -> None:
        """Advance every target by ``dt``, the ego at station ``ego_s`` with footprint and
        speed ``ego`` (which reactive targets react to; None: no ego to react to)."""
        if self._reactive:
            off_record = [(target, target.box()) for target in self._reactive
                          if target.present and not target.on_record]
            ego_boxes = [ego] if ego is not None else []
            for target in self._reactive:
                target.react(t, dt, ego_boxes + [box for other, box in off_record
                                                 if other is not target])
        for target in self.targets:
            target.step(t, dt, ego_s)

    def tracks(self) -> tuple[ObstacleTrack, ...]:
        """Every target in the scene as an :class:`ObstacleTrack`."""
        return tuple(target.track() for target in self.targets if target.present)
