"""Target behaviours: constant speed, speed profile, timed and triggered lane changes; a
target another simulator reports."""

import math

import pytest

from testbench.scenario.road import Road, Segment
from testbench.scenario.traffic import (
    LaneChange,
    SeenTarget,
    SpeedProfile,
    TargetSpec,
    Traffic,
    Trigger,
    smooth_step,
)

ROAD = Road((Segment.straight(2000.0),), 3, 3.5)
DT = 0.01


def run(spec, seconds, ego_s=lambda t: 0.0):
    traffic = Traffic((spec,), ROAD)
    trace = []
    for k in range(round(seconds / DT)):
        traffic.step(k * DT, DT, ego_s(k * DT))
        trace.append((traffic.targets[0].s, traffic.targets[0].l, traffic.targets[0].vl))
    return traffic.targets[0], trace


def test_constant_speed():
    target, _ = run(TargetSpec("a", 1, 10.0, 20.0), 5.0)
    assert target.s == pytest.approx(110.0) and target.l == pytest.approx(3.5)
    assert (target.x, target.y) == pytest.approx((110.0, 3.5))


def test_speed_profile_distance_is_the_area_under_the_profile():
    profile = SpeedProfile((2.0, 4.0), (10.0, 20.0))
    target, _ = run(TargetSpec("a", 0, 0.0, 10.0, profile=profile), 6.0)
    # 2 s at 10, 2 s ramp (area 30), 2 s at 20
    assert target.s == pytest.approx(20.0 + 30.0 + 40.0, abs=1e-6)
    assert target.vs == pytest.approx(20.0)


def test_timed_lane_change_follows_the_quintic():
    change = LaneChange(to_lane=1, duration=4.0, trigger=Trigger(at_time=1.0))
    target, trace = run(TargetSpec("a", 0, 0.0, 10.0, lane_changes=(change,)), 6.0)
    l_mid = trace[round(3.0 / DT) - 1][1]  # state at t = 3 s: half way
    assert l_mid == pytest.approx(1.75, abs=1e-9)
    assert trace[round(1.0 / DT) - 1][1] == 0.0
    assert target.l == pytest.approx(3.5) and target.vl == 0.0
    peak_vl = max(v for _, _, v in trace)
    assert peak_vl == pytest.approx(3.5 * 1.875 / 4.0, rel=1e-3)  # q'(1/2) = 15/8


def test_gap_trigger_cut_in_with_acceleration():
    change = LaneChange(to_lane=1, duration=2.0, trigger=Trigger(gap_below=10.0), speed=15.0,
                        accel=2.0)
    # ego passes at 20 m/s from 50 m behind: gap 10 m reached at t = 4 s
    target, trace = run(TargetSpec("a", 0, 50.0, 10.0, lane_changes=(change,)), 8.0,
                        ego_s=lambda t: 20.0 * t)
    start = next(i for i, (_, l, _) in enumerate(trace) if l > 0.0)
    assert start * DT == pytest.approx(4.0, abs=0.02)
    assert target.l == pytest.approx(3.5)
    assert target.vs == pytest.approx(15.0)  # 2.5 s of 2 m/s² then held


def test_smooth_step_ends():
    assert smooth_step(0.0) == (0.0, 0.0) and smooth_step(1.0) == (1.0, 0.0)
    assert smooth_step(0.5)[0] == pytest.approx(0.5)


def test_a_reported_target_moves_as_its_body_frame_velocity_says():
    """SeenTarget (a target another simulator reports) on a straight road: heading along
    the road at 10 m/s has vs = 10, vl = 0; reversing (vx = -10) has vs = -10; heading along
    the road while sliding left (vx = 0, vy = 3) has vs = 0, vl = 3; a slot reported invalid
    is not in the scene."""
    road = Road((Segment.straight(500.0),), 2, 3.5)
    target = SeenTarget(0, road)
    for (vx, vy), (vs, vl) in (((10.0, 0.0), (10.0, 0.0)), ((-10.0, 0.0), (-10.0, 0.0)),
                               ((0.0, 3.0), (0.0, 3.0))):
        target.see(True, 100.0, 3.5, 0.0, vx, vy, 4.5, 1.8)
        assert target.present
        assert (target.s, target.l) == pytest.approx((100.0, 3.5))
        assert (target.vs, target.vl) == pytest.approx((vs, vl), abs=1e-12)
    assert target.track().length == 4.5
    target.see(False, 100.0, 3.5, 0.0, 10.0, 0.0, 4.5, 1.8)
    assert not target.present and math.isnan(target.s)
