"""The world's verdicts at each step: contact with a target, then the monitors.

:class:`Referee` is what ends a run. The built-in loop (:mod:`testbench.sim.cosim`) asks it
every step; the libcosim engine (:mod:`testbench.fmi.engine`) asks it over the signals it
observed, so the same rules end both. Each step:

* the ego's footprint (its centre ``centre_offset`` ahead of the centre of gravity) against
  every target's, oriented boxes (SAT, :func:`testbench.sim.collision.separation`), after a
  cheap bound on the centres' distance: the smallest gap seen so far is kept, and the first
  contact is judged (:meth:`Referee.judge`: which of the ego's faces it came through, with
  which target, and whether the ego is at fault);
* then each monitor of :mod:`testbench.sim.monitors` (road departure, loss of control, goal)
  may end the run with its own status.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from testbench.scenario import Scenario
from testbench.scenario.road import Road
from testbench.scenario.traffic import PosedTarget, Target
from testbench.sim.collision import (
    CollisionVerdict,
    Footprint,
    centre_bound,
    circumradius,
    classify_contact,
    collision_verdict,
    separation,
    within_one_lane,
)
from testbench.sim.monitors import EgoSample, make_monitors
from vehicle.interface import VehicleGeometry, VehicleOutputs


@dataclass(frozen=True)
class Verdict:
    """How a step ended the run: its status, message and, for a collision, the verdict."""

    status: str
    message: str
    collision: CollisionVerdict | None = None


class Referee:
    """Contact and monitor verdicts for an ego of ``geometry`` on ``road`` among ``targets``
    (whose footprints do not change during the run)."""

    def __init__(self, scenario: Scenario, road: Road, geometry: VehicleGeometry,
                 targets: Sequence[Target | PosedTarget]) -> None:
        self.road = road
        self.centre_offset = 0.5 * (geometry.cg_to_front - geometry.cg_to_rear)
        self.ego_length = geometry.cg_to_front + geometry.cg_to_rear
        self.ego_width = geometry.width
        self.ego_radius = circumradius(self.ego_length, geometry.width)
        self.targets = targets
        self.shapes = [(target.spec.length, target.spec.width,
                        circumradius(target.spec.length, target.spec.width))
                       for target in targets]
        self.monitors = make_monitors(road, geometry, scenario.monitors, scenario.goal)
        self.min_gap = math.inf

    def centre(self, out: VehicleOutputs) -> tuple[float, float]:
        """The ego footprint's centre."""
        c = self.centre_offset
        return out.x + c * math.cos(out.yaw), out.y + c * math.sin(out.yaw)

    def contact(self, ex: float, ey: float, yaw: float) -> int | None:
        """The first target touching the ego footprint centred at (``ex``, ``ey``) heading
        ``yaw``, or None; the smallest gap is kept in ``min_gap``."""
        hit: int | None = None
        length, width, radius = self.ego_length, self.ego_width, self.ego_radius
        min_gap = self.min_gap
        for j, (target, (t_length, t_width, t_radius)) in enumerate(
                zip(self.targets, self.shapes, strict=True)):
            tx, ty = target.x, target.y
            if centre_bound(ex, ey, radius, tx, ty, t_radius) < min_gap:
                gap, touching = separation(Footprint(ex, ey, yaw, length, width),
                                           Footprint(tx, ty, target.yaw, t_length, t_width))
                min_gap = min(min_gap, gap)
                if touching and hit is None:
                    hit = j
        self.min_gap = min_gap
        return hit

    def step(self, t: float, out: VehicleOutputs, s: float, l: float,
             pose: tuple[float, float, float, float, float], ex: float,
             ey: float) -> Verdict | None:
        """The verdict of the step at ``t`` (the ego's outputs ``out``, at (``s``, ``l``)
        where the road's pose is ``pose``, :meth:`testbench.scenario.road.Road.pose_at`; its
        footprint centred at (``ex``, ``ey``)), or None when the run goes on."""
        hit = self.contact(ex, ey, out.yaw)
        if hit is not None:
            collision = self.judge(t, out, s, hit)
            return Verdict("collision", collision.message(), collision)
        sample = EgoSample(t, out, s, l, pose[2], pose[3])
        for monitor in self.monitors:
            verdict = monitor.check(sample)
            if verdict is not None:
                return Verdict(verdict.status, verdict.message)
        return None

    def judge(self, t: float, out: VehicleOutputs, s: float, hit: int) -> CollisionVerdict:
        """The verdict on the first contact, at time ``t``, of the ego (outputs ``out`` at
        station ``s``) with target ``hit``: the contact's face from both footprints and world
        velocities (the ego's at its footprint's centre, the target's along its heading),
        and whether the ego's four corners lie within one lane that exists at ``s``."""
        road, c, sn, w = self.road, math.cos(out.yaw), math.sin(out.yaw), out.yaw_rate
        offset = self.centre_offset
        ex, ey = self.centre(out)
        ego = Footprint(ex, ey, out.yaw, self.ego_length, self.ego_width)
        ego_velocity = (out.vx * c - out.vy * sn - w * offset * sn,
                        out.vx * sn + out.vy * c + w * offset * c)
        target = self.targets[hit]
        k = road.pose_at(target.s)[3]
        speed = math.hypot(target.vs * (1.0 - k * target.l), target.vl)
        target_velocity = (speed * math.cos(target.yaw), speed * math.sin(target.yaw))
        footprint = Footprint(target.x, target.y, target.yaw, *self.shapes[hit][:2])
        contact = classify_contact(ego, ego_velocity, footprint, target_velocity)
        assert contact is not None  # the footprints overlap: contact() found them touching
        offsets = [road.locate(x, y, s)[1] for x, y in ego.corners()]
        lanes = [lane.edges for lane in road.lane_list if lane.exists(s, s)]
        return collision_verdict(t, target.spec.id, contact, within_one_lane(offsets, lanes))

    def peaks(self) -> dict[str, float]:
        """Every monitor's peak values over the run."""
        return {k: v for m in self.monitors for k, v in m.peaks().items()}
