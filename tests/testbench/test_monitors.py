"""Road departure and loss-of-control monitors: hand-computed cases and a closed-loop run."""

from __future__ import annotations

import math

import pytest

from testbench.cli import main
from testbench.scenario.road import Road, Segment
from testbench.sim.monitors import (
    LOSS_OF_CONTROL,
    OFF_ROAD,
    EgoSample,
    LossOfControl,
    MonitorConfig,
    RoadDeparture,
)
from testbench.sim.runfolder import load_run
from vehicle.interface import VehicleGeometry, VehicleOutputs

ROAD = Road((Segment.straight(1000.0),), 2, 3.5)  # edges at l = -1.75 and 5.25
GEO = VehicleGeometry(length=5.0, width=1.8, cg_to_front=2.0, cg_to_rear=3.0, wheelbase=2.9,
                      cg_to_front_axle=1.3)


def _sample(t=0.0, l=0.0, yaw=0.0, vx=30.0, vy=0.0):
    out = VehicleOutputs(x=0.0, y=l, yaw=yaw, vx=vx, vy=vy, yaw_rate=0.0, ax=0.0, ay=0.0,
                         road_wheel_angle=0.0)
    return EgoSample(t, out, 100.0, l, 0.0, 0.0)


def test_edge_excess_of_a_straight_and_a_turned_footprint():
    mon = RoadDeparture(ROAD, GEO, 0.5)
    # straight at l = 4.5: left side at 5.4, 0.15 m past the left edge
    assert mon.edge_excess(_sample(l=4.5)) == pytest.approx(0.15)
    # turned 0.3 rad left at l = 0: the front-left corner reaches 2 sin 0.3 + 0.9 cos 0.3
    # = 1.4508 m left, the rear-right corner 3 sin 0.3 + 0.9 cos 0.3 = 1.7463 m right
    # (edge at -1.75 m: 0.0037 m inside)
    assert mon.edge_excess(_sample(yaw=0.3)) == pytest.approx(
        3 * math.sin(0.3) + 0.9 * math.cos(0.3) - 1.75)
    assert mon.check(_sample(l=4.5)) is None
    verdict = mon.check(_sample(t=2.0, l=4.9))
    assert verdict is not None and verdict.status == OFF_ROAD
    assert "0.55 m past the left edge" in verdict.message
    assert mon.peaks()["road_edge_excess_max_m"] == pytest.approx(0.55)


def test_loss_of_control_needs_the_hold_time_and_catches_reversing():
    cfg = MonitorConfig()
    mon = LossOfControl(cfg)
    assert mon.check(_sample(t=0.0, yaw=0.6)) is None  # beyond the heading limit ...
    assert mon.check(_sample(t=0.1, yaw=0.6)) is None
    assert mon.check(_sample(t=0.15, yaw=0.1)) is None  # ... but back in time: reset
    assert mon.check(_sample(t=0.3, vy=5.0)) is None  # slip atan(5/30) = 0.165 rad
    verdict = mon.check(_sample(t=0.5, vy=5.0))
    assert verdict is not None and verdict.status == LOSS_OF_CONTROL
    assert mon.peaks()["side_slip_max_rad"] == pytest.approx(math.atan2(5.0, 30.0))
    # slip is not judged at walking speed, reversing is
    slow = LossOfControl(cfg)
    assert slow.check(_sample(vx=2.0, vy=2.0)) is None
    assert slow.check(_sample(vx=-0.6)).status == LOSS_OF_CONTROL


OFF_ROAD_SCENARIO = """
name = "cannot_steer"
duration = 20.0
[road]
lanes = 2
segments = [{ type = "straight", length = 100.0 },
            { type = "arc", length = 1500.0, curvature = 0.0025 }]
[ego]
lane = 0
speed_kmh = 120.0
[controller]
max_steering_wheel_angle = 0.01
"""


@pytest.mark.slow
def test_a_car_that_cannot_steer_leaves_the_curve_and_the_run_says_so(tmp_path, capsys):
    path = tmp_path / "cannot_steer.toml"
    path.write_text(OFF_ROAD_SCENARIO)
    out = tmp_path / "run"
    assert main(["run", str(path), "--vehicle", "twotrack", "--out", str(out)]) == 1
    run = load_run(out)
    assert run.info["status"] == OFF_ROAD
    assert run.info["metrics"]["off_road"] == 1
    # R = 400 m, steering 0.01 / 13 rad: the ego drifts out of the curve to the right
    # (l < 0); the run ends the step the footprint is 0.5 m past the right edge (-1.75 m)
    assert run.timeseries["l"][-1] < -0.8
    assert run.info["metrics"]["road_edge_excess_max_m"] == pytest.approx(0.5, abs=0.05)
    assert "left the road" in capsys.readouterr().err


def _on_road(road: Road, s: float, l: float, dyaw: float = 0.0) -> EgoSample:
    x, y, th, k, _ = road.pose_at(s)
    out = VehicleOutputs(x=x - l * math.sin(th), y=y + l * math.cos(th), yaw=th + dyaw,
                         vx=5.0, vy=0.0, yaw_rate=0.0, ax=0.0, ay=0.0, road_wheel_angle=0.0)
    return EgoSample(0.0, out, s, l, th, k)


def test_on_a_town_corner_the_corners_are_projected_on_the_road():
    """A one-lane road (edges +-1.75 m) turning left at R = 6 m, the ego on its centre line
    heading along it: the front-left corner (2 m ahead, 0.9 m left) lies at
    6 - hypot(2, 5.1) = 0.5219 m, the rear-right one (3 m behind, 0.9 m right) at
    6 - hypot(3, 6.9) = -1.5240 m, so the footprint is 1.75 - 1.5240 = 0.2260 m inside the
    right edge; on a straight road it would be 0.85 m inside."""
    road = Road((Segment.straight(30.0), Segment.arc(20.0, 1.0 / 6.0),
                 Segment.straight(30.0)), 1, 3.5)
    mon = RoadDeparture(road, GEO, 0.5)
    sample = _on_road(road, 40.0, 0.0)
    offsets = sorted(mon.corner_offsets(sample))
    assert offsets == pytest.approx([6 - math.hypot(3, 6.9), 6 - math.hypot(2, 6.9),
                                     6 - math.hypot(3, 5.1), 6 - math.hypot(2, 5.1)],
                                    abs=1e-6)
    assert mon.edge_excess(sample) == pytest.approx(-(1.75 - (math.hypot(3, 6.9) - 6)),
                                                    abs=1e-6)
    straight = RoadDeparture(road, GEO, 0.5, exact_corner_radius=0.0)  # 0: never projected
    assert straight.edge_excess(sample) == pytest.approx(-0.85)


def test_projected_and_straight_corners_agree_on_a_gentle_curve():
    """On R = 1000 m both placements agree to (4.9 m)² / 2R = 0.012 m, turned or not."""
    road = Road((Segment.arc(400.0, 1e-3),), 2, 3.5)
    exact = RoadDeparture(road, GEO, 0.5, exact_corner_radius=1e6)
    straight = RoadDeparture(road, GEO, 0.5, exact_corner_radius=0.0)
    for l, dyaw in ((0.0, 0.0), (4.0, 0.2), (-0.5, -0.3)):
        sample = _on_road(road, 200.0, l, dyaw)
        assert exact.edge_excess(sample) == pytest.approx(straight.edge_excess(sample),
                                                          abs=0.013)
