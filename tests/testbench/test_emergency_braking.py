"""Emergency braking (AEB) beyond the driver's 7 m/s²: when it starts, how far the car stops."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.records import Plan, PlanStatus, RefinedPath, StageTimes
from testbench.config.controller import ControllerConfig, EmergencyConfig
from testbench.config.overrides import OverrideError, apply_overrides
from testbench.driver.gap_keeping import EgoLongitudinal, LeaderSelector
from testbench.driver.speed_control import Leader, SpeedController, braking_distance
from testbench.scenario.road import Road, Segment
from testbench.scenario.traffic import Target, TargetSpec
from vehicle.interface import InitialState, VehicleInputs
from vehicle.params import BMW5
from vehicle.twotrack import TwoTrackVehicle

CONFIG = ControllerConfig()
DT = 0.01
GAP_B471 = 21.1  # [m] C-DEU_B471-1_3_T-1: a standing obstacle ahead of the ego at 17 m/s


def test_braking_distance_at_the_drivers_limits_by_hand():
    # 17 m/s, from no braking at 12 m/s³ to 7 m/s²: ramp 7/12 s sheds 12 (7/12)² / 2 =
    # 2.0417 m/s over 17 (7/12) - 12 (7/12)³ / 6 = 9.5197 m; then 14.9583² / 14 = 15.9823 m
    assert braking_distance(17.0, 0.0, 7.0, 12.0) == pytest.approx(25.5020, abs=1e-4)
    # stopped within the ramp: t = sqrt(2 x 2 / 12), 2 t - 12 t³ / 6 = 0.7698 m
    t = math.sqrt(4.0 / 12.0)
    assert braking_distance(2.0, 0.0, 7.0, 12.0) == pytest.approx(2.0 * t - 2.0 * t**3)
    # already braking at the limit: v² / (2 a); beyond it counts as at it
    assert braking_distance(17.0, 7.0, 7.0, 12.0) == pytest.approx(289.0 / 14.0)
    assert braking_distance(17.0, 9.0, 7.0, 12.0) == pytest.approx(289.0 / 14.0)


def _stop(emergency: EmergencyConfig, gap0: float = GAP_B471, v0: float = 17.0
          ) -> tuple[float, float]:
    """The Python two-track model driven by the speed controller from ``v0`` towards a
    standing obstacle ``gap0`` ahead in its path: (distance travelled until it stops or
    reaches the obstacle, speed then)."""
    vehicle = TwoTrackVehicle(BMW5)
    out = vehicle.reset(InitialState(0.0, 0.0, 0.0, v0))
    ctl = SpeedController(CONFIG.speed, CONFIG.gap, 8.3, emergency)
    t = 0.0
    while out.vx > 0.05 and out.x < gap0:
        ahead = (Leader(gap0 - out.x, 0.0),)
        accel, brake = ctl.pedals(out.vx, out.ax, DT, ahead, 0.0, ahead)
        t += DT
        out = vehicle.step(t, VehicleInputs(0.0, accel, brake))
    return out.x, out.vx


def _full_brake_stop(pedal_rate: float, v0: float = 17.0) -> float:
    """The same car's stopping distance with the brake pedal rising at ``pedal_rate`` from
    the first step on (what emergency braking asks of it)."""
    vehicle = TwoTrackVehicle(BMW5)
    out = vehicle.reset(InitialState(0.0, 0.0, 0.0, v0))
    k = 0
    while out.vx > 0.05:
        k += 1
        out = vehicle.step(k * DT, VehicleInputs(0.0, 0.0, min(1.0, pedal_rate * DT * k)))
    return out.x


def test_emergency_braking_stops_where_the_car_can_and_the_driver_alone_cannot():
    emergency = EmergencyConfig()
    # the B471 start: the driver's 7 m/s² behind its ramp need 25.5 m > 21.1 - 1 m, so the
    # pedal goes to full at once, and the car stops as far as its ABS full-brake stop
    distance, _ = _stop(emergency)
    assert distance == pytest.approx(_full_brake_stop(emergency.pedal_rate), abs=0.01)
    assert 14.0 < distance < 14.6  # 11.1 m/s² (ABS on mu = 1) after the 0.2 s pedal rise
    # switched off, the driver's limits hit the obstacle at about 7.5 m/s
    distance, speed = _stop(EmergencyConfig(enabled=False))
    assert distance >= GAP_B471
    assert 6.5 < speed < 8.5


def test_no_emergency_where_the_drivers_braking_suffices():
    # 17 m/s towards a standing car 30 m ahead: 25.5 m at the driver's limits < 29 m
    ctl = SpeedController(CONFIG.speed, CONFIG.gap, 8.3)
    ctl.pedals(17.0, 0.0, DT, (Leader(30.0, 0.0),), 0.0, (Leader(30.0, 0.0),))
    assert not ctl.emergency
    # 26 m: 25.5 > 25, emergency; and it holds while the obstacle is still closed in on,
    # also once the driver's braking would suffice again
    ahead = (Leader(26.0, 0.0),)
    ctl.pedals(17.0, 0.0, DT, ahead, 0.0, ahead)
    assert ctl.emergency
    far = (Leader(40.0, 0.0),)
    ctl.pedals(10.0, -11.0, DT, far, 0.0, far)
    assert ctl.emergency and ctl.command == -11.0
    # released once nothing in the path is closed in on: the command resumes from there
    ctl.pedals(10.0, -11.0, DT, far, 0.0, (Leader(40.0, 10.0),))
    assert not ctl.emergency
    assert ctl.command == pytest.approx(-11.0 + CONFIG.speed.jerk_limit * DT)


def _plan(stop_s: float | None = None) -> Plan:
    s = np.linspace(0.0, 50.0, 11)
    z = np.zeros_like(s)
    return Plan("test", PlanStatus.BLOCKED if stop_s else PlanStatus.OK, "", None, None, None,
                RefinedPath(s, z, z.copy(), z.copy(), z.copy()), StageTimes(),
                stop_request=stop_s is not None, stop_s=stop_s)


def test_only_targets_on_the_path_can_start_an_emergency():
    road = Road((Segment.straight(2000.0),), 2, 3.5)
    ego = EgoLongitudinal(s=0.0, speed=17.0, front=2.1, half_width=0.934)
    ahead = Target(TargetSpec("ahead", 0, 26.0, 0.0, 6.0, 3.0), road)
    beside = Target(TargetSpec("beside", 1, 26.0, 0.0, 6.0, 1.9), road)
    selector = LeaderSelector(CONFIG.gap)
    leaders = selector.leaders(0.0, _plan(), [ahead, beside], ego)
    assert [ld.gap for ld in leaders] == [pytest.approx(20.9)]
    assert selector.in_path == leaders
    # a car in the next lane that explains the planner's stop is braked for, not an emergency
    beside = Target(TargetSpec("beside", 1, 50.0, 0.0, 6.0, 1.9), road)
    selector = LeaderSelector(CONFIG.gap)
    assert [ld.gap for ld in selector.leaders(0.0, _plan(stop_s=48.0), [beside], ego)] == [
        pytest.approx(44.9)]
    assert selector.in_path == []


def test_emergency_braking_is_configured_from_the_controller_table():
    config = apply_overrides(CONFIG, {"emergency": {"enabled": False, "pedal_rate": 8.0}})
    assert config.emergency == EmergencyConfig(enabled=False, pedal_rate=8.0)
    with pytest.raises(OverrideError, match=r"emergency\.pedal_rate"):
        apply_overrides(CONFIG, {"emergency": {"pedal_rate": 0.0}})
