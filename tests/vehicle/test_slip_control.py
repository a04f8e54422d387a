"""ABS and traction control: the channel logic by hand, real braking and throttle manoeuvres
(Python model and FMU), switching off, and no action in normal driving."""

import math

import numpy as np
import pytest

from vehicle.fmu_adapter import FmuVehicle
from vehicle.interface import VehicleModelError
from vehicle.manoeuvres import (
    brake_in_turn,
    full_throttle,
    ideal_braking_deceleration,
    mean_fully_developed_deceleration,
    steady_turn,
    step_steer,
    straight_brake,
)
from vehicle.params import BMW5, GRAVITY, with_tunables
from vehicle.twotrack import TwoTrackVehicle
from vehicle.twotrack_equations import modulated_limit

V100 = 100.0 / 3.6
SWA_R400 = 0.1634  # [rad] steering-wheel angle of R = 400 m at 100 km/h, mu = 1 (checked below)


def _car(mu: float = 1.0, abs_on: int = 1, tcs_on: int = 1) -> TwoTrackVehicle:
    return TwoTrackVehicle(with_tunables(BMW5, {"mu": mu, "abs": abs_on, "tcs": tcs_on}))


# -- the channel, branch by branch (limit, command, slip, slip before, 0.12 / 0.08 band,
#    rates 1000 / 100 N m/s, released 3000 N m, h = 1 ms)
@pytest.mark.parametrize(
    ("limit", "command", "slip", "before", "expected"),
    [
        (3000.0, 2000.0, 0.15, 0.14, 1999.0),  # lock tendency: dump from the pedal's torque
        (1500.0, 2000.0, 0.15, 0.14, 1499.0),  # dumping on
        (0.5, 2000.0, 0.15, 0.14, 0.0),  # not below zero
        (1500.0, 2000.0, 0.15, 0.16, 1500.0),  # above the band but recovering: hold
        (1500.0, 2000.0, 0.10, 0.11, 1500.0),  # in the band: hold
        (1500.0, 2000.0, 0.05, 0.06, 1500.1),  # recovered: re-apply
        (2000.0, 2000.0, 0.05, 0.06, 3000.0),  # reached the pedal's torque: released
        (3000.0, 2000.0, 0.10, 0.05, 3000.0),  # in the band, never dumped: stays released
    ],
)
def test_channel_dump_hold_reapply_release(limit, command, slip, before, expected):
    got = modulated_limit(limit, command, slip, before, 0.12, 0.08, 1000.0, 100.0, 3000.0, 1e-3)
    assert got == pytest.approx(expected, abs=1e-9)


# -- straight-line full brake from 100 km/h
@pytest.mark.parametrize("mu", [1.0, 0.5])
def test_full_brake_reaches_the_available_deceleration_without_locking(mu):
    car = _car(mu)
    run = straight_brake(car, V100, probe=lambda: car.wheel_slips)
    ideal = ideal_braking_deceleration(car.params)
    mfdd = mean_fully_developed_deceleration(run, V100)
    # measured 97 % (mu = 1) and 101 % (mu = 0.5) of the tyre-peak yardstick; above mu g,
    # since this tyre's longitudinal peak is 1.21 mu at nominal load
    assert mfdd >= 0.92 * ideal, (mfdd, ideal)
    assert mfdd >= mu * GRAVITY
    braking_slip = -run["probe"][run["vx"] > 0.1 * V100]  # ABS acts down to 7 km/h
    assert braking_slip.max() < 0.3  # measured 0.13 / 0.24 (the first cycle overshoots)
    assert np.median(braking_slip) < 0.12

    locked = _car(mu, abs_on=0)
    run_off = straight_brake(locked, V100, probe=lambda: locked.wheel_slips)
    slip_off = -run_off["probe"][run_off["vx"] > 0.1 * V100]
    assert (slip_off > 0.9).mean() > 0.8  # today's brake: the wheels lock
    assert mean_fully_developed_deceleration(run_off, V100) < 0.8 * mfdd  # 0.73 / 0.60
    assert run["x"][-1] < 0.85 * run_off["x"][-1]  # stopping distance 35 vs 45 m at mu = 1


# -- full brake in a steady R = 400 m turn at 100 km/h
def test_full_brake_in_a_turn_keeps_yaw_stable_and_spins_without_abs():
    results = {}
    for abs_on in (1, 0):
        run = brake_in_turn(_car(1.0, abs_on), V100, SWA_R400)
        before = int(np.searchsorted(run["t"], 4.0))
        assert run["vx"][before] / run["yaw_rate"][before] == pytest.approx(400.0, rel=0.02)
        beta = np.degrees(np.arctan2(run["vy"], run["vx"]))[before:]
        yaw_change = math.degrees(run["yaw"][-1] - run["yaw"][before])
        results[abs_on] = (np.abs(beta).max(), yaw_change)
    beta_abs, yaw_abs = results[1]
    beta_off, yaw_off = results[0]
    assert beta_abs < 2.0  # measured 0.9 deg
    assert 0.0 < yaw_abs < 10.0  # keeps turning the way it was steered (2.7 deg)
    assert beta_off > 30.0  # locked wheels: the car spins (64 deg side slip)
    assert yaw_off < -20.0  # and turns against the steering (-46 deg)


# -- full throttle from 20 km/h, 166 kW rear-wheel drive
@pytest.mark.parametrize("mu", [1.0, 0.5])
def test_traction_control_keeps_rear_slip_bounded(mu):
    v0 = 20.0 / 3.6
    car = _car(mu)
    run = full_throttle(car, v0, 3.0, probe=lambda: car.wheel_slips)
    rear = run["probe"][:, 2:]
    late = run["t"] > 0.3  # after the first cut of a torque step no engine can follow
    assert rear.max() < 0.6  # measured 0.19 / 0.50
    assert rear[late].max() < 0.2  # measured 0.08 / 0.12
    spinning = _car(mu, tcs_on=0)
    run_off = full_throttle(spinning, v0, 3.0, probe=lambda: spinning.wheel_slips)
    assert np.median(run_off["probe"][late, 2:]) > 1.0  # without TCS they spin (2.0 / 8.6)
    assert run["vx"][-1] > run_off["vx"][-1] + 3.0  # TCS accelerates better (+6.1 / +4.3 m/s)


# -- no action in normal driving: bit for bit the model without ABS / TCS
def test_abs_and_tcs_do_not_act_in_normal_driving():
    on, off = _car(), _car(abs_on=0, tcs_on=0)
    for manoeuvre in (
        lambda car: step_steer(car, V100, math.radians(25.0), duration=3.0),
        lambda car: straight_brake(car, V100, pedal=0.4),  # 5.3 m/s^2
        lambda car: full_throttle(car, 80.0 / 3.6, 3.0),
    ):
        a, b = manoeuvre(on), manoeuvre(off)
        for key in a:
            assert np.array_equal(a[key], b[key]), key
    swa = math.radians(12.0)
    assert steady_turn(on, V100, swa, 6.0) == steady_turn(off, V100, swa, 6.0)
    assert on.brake_limits == (BMW5.brakes.max_torque * 0.5 * BMW5.brakes.front_share,) * 2 + (
        BMW5.brakes.max_torque * 0.5 * (1.0 - BMW5.brakes.front_share),) * 2  # fmt: skip
    assert on.drive_limit == BMW5.drivetrain.max_wheel_torque


# -- the Python model and the C FMU on the same manoeuvres
def test_python_and_fmu_agree_with_abs_and_tcs_acting(bmw_fmu):
    manoeuvres = {
        "brake mu 0.5": (0.5, lambda car: straight_brake(car, V100)),
        "brake in turn": (1.0, lambda car: brake_in_turn(car, V100, SWA_R400, settle=1.0)),
        "throttle mu 0.5": (0.5, lambda car: full_throttle(car, 20.0 / 3.6, 2.0)),
    }
    for name, (mu, manoeuvre) in manoeuvres.items():
        fmu = FmuVehicle(bmw_fmu, parameters={"mu": mu})
        try:
            a = manoeuvre(fmu)
        finally:
            fmu.close()
        b = manoeuvre(_car(mu))
        for key in a:
            # measured: identical to the last bit; 1e-9 leaves room for other compilers
            assert np.abs(a[key] - b[key]).max() <= 1e-9, (name, key)


def test_compiled_and_interpreted_equations_agree():
    runs = [straight_brake(TwoTrackVehicle(with_tunables(BMW5, {"mu": 0.5}), compiled=flag), V100)
            for flag in (True, False)]  # fmt: skip
    for key in runs[0]:
        assert np.abs(runs[0][key] - runs[1][key]).max() <= 1e-12, key


def test_fmu_switches_and_rejects_other_values(bmw_fmu):
    off = FmuVehicle(bmw_fmu, parameters={"abs": 0.0, "mu": 0.5})
    try:
        run = straight_brake(off, V100)
    finally:
        off.close()
    reference = straight_brake(_car(0.5, abs_on=0), V100)
    assert np.abs(run["x"] - reference["x"]).max() <= 1e-9
    bad = FmuVehicle(bmw_fmu, parameters={"tcs": 0.5})
    try:
        with pytest.raises(VehicleModelError, match=r"tcs is 0\.5; expected 0 \(off\) or 1"):
            straight_brake(bad, V100)
    finally:
        bad.close()


def test_switch_tunables_are_checked():
    assert not with_tunables(BMW5, {"abs": 0}).abs.enabled
    assert with_tunables(BMW5, {"tcs": 1.0}).tcs.enabled
    with pytest.raises(ValueError, match=r"abs is 2; expected 0 \(off\) or 1 \(on\)"):
        with_tunables(BMW5, {"abs": 2})
