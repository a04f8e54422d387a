"""Two-track model: ISO-style manoeuvres, longitudinal plausibility, robustness, errors."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vehicle.interface import InitialState, VehicleInputError, VehicleInputs, VehicleModelError
from vehicle.manoeuvres import DT, steady_turn, step_steer
from vehicle.params import BMW5, GRAVITY, flat_parameters, with_tunables
from vehicle.twotrack import TwoTrackVehicle

V100 = 100.0 / 3.6


def _first_crossing(t, y, level):
    idx = int(np.argmax(y >= level))
    assert y[idx] >= level
    return t[idx]


def test_steady_state_understeer_gradient_iso4138():
    car = TwoTrackVehicle()
    big_l = BMW5.chassis.wheelbase
    ay, excess = [], []
    for swa_deg in (4.0, 8.0, 12.0, 16.0):
        vx, r, a, rwa = steady_turn(car, V100, math.radians(swa_deg))
        ay.append(a)
        excess.append(rwa - big_l * r / vx)  # road-wheel angle above the kinematic L/R
    assert min(ay) > 0.5 and max(ay) < 4.5  # linear range
    slope = np.polyfit(ay, excess, 1)[0]
    k_deg = math.degrees(slope)
    # documented passenger-car range 0.1-0.4 deg/(m/s^2) at the road wheel
    assert 0.1 <= k_deg <= 0.4, k_deg


def test_r500_at_100kmh_needs_more_than_kinematic_steer():
    car = TwoTrackVehicle()
    # secant search of the steering-wheel angle that gives R = vx / r = 500 m
    target = 1.0 / 500.0

    def curvature(swa):
        vx, r, _, _ = steady_turn(car, V100, swa, duration=6.0)
        return r / vx

    a, b = 0.01, 0.06
    ca, cb = curvature(a) - target, curvature(b) - target
    for _ in range(4):
        a, b, ca = b, b - cb * (b - a) / (cb - ca), cb
        cb = curvature(b) - target
    vx, r, ay, rwa = steady_turn(car, V100, b, duration=6.0)
    assert vx / r == pytest.approx(500.0, rel=0.01)
    assert ay == pytest.approx(V100**2 / 500.0, rel=0.02)
    assert rwa > BMW5.chassis.wheelbase / 500.0 * 1.05


def test_step_steer_iso7401_response_time_and_overshoot():
    car = TwoTrackVehicle()
    res = step_steer(car, V100, math.radians(25.0))
    t, r, rwa = res["t"], res["yaw_rate"], res["rwa"]
    r_ss, rwa_ss = r[-50:].mean(), rwa[-50:].mean()
    assert 3.0 < res["ay"][-50:].mean() < 5.0  # a mid-range step as ISO 7401 asks (4 m/s^2)
    t50_input = _first_crossing(t, rwa, 0.5 * rwa_ss)
    t90_yaw = _first_crossing(t, r, 0.9 * r_ss)
    response = t90_yaw - t50_input
    assert 0.15 <= response <= 0.5, response
    overshoot = (r.max() - r_ss) / r_ss
    assert 0.0 <= overshoot < 0.30


def test_integration_converges_with_smaller_substep():
    coarse = step_steer(TwoTrackVehicle(), V100, math.radians(25.0), duration=2.5)
    fine = step_steer(TwoTrackVehicle(substep=2.5e-4), V100, math.radians(25.0), duration=2.5)
    peak = np.abs(fine["yaw_rate"]).max()
    assert np.abs(coarse["yaw_rate"] - fine["yaw_rate"]).max() < 0.01 * peak
    assert np.abs(coarse["ay"] - fine["ay"]).max() < 0.05


def test_lateral_acceleration_includes_centripetal_part():
    res = step_steer(TwoTrackVehicle(), V100, math.radians(20.0), duration=3.0)
    vy_dot = np.gradient(res["vy"], DT)
    ay_kin = vy_dot + res["vx"] * res["yaw_rate"]
    assert np.abs(ay_kin[150:-1] - res["ay"][150:-1]).max() < 0.05


def test_coast_down_from_100kmh():
    car = TwoTrackVehicle()
    car.reset(InitialState(0.0, 0.0, 0.0, V100))
    o = car.step(1.0, VehicleInputs(0.0, 0.0, 0.0))
    decel = (V100 - o.vx) / 1.0
    # road load of a 1.6 t sedan: 0.3-0.6 m/s^2 at 100 km/h (measured: ~0.32)
    assert 0.3 <= decel <= 0.6, decel
    p = BMW5
    res = p.resistance
    f_expected = (
        0.5 * res.air_density * res.drag_coefficient * res.frontal_area * V100**2
        + res.rolling_coefficient * p.chassis.mass * GRAVITY
    )
    assert decel > f_expected / p.chassis.mass * 0.9  # at least aero + rolling resistance


def test_full_throttle_80_to_120_kmh_takes_a_few_seconds():
    car = TwoTrackVehicle()
    car.reset(InitialState(0.0, 0.0, 0.0, 80.0 / 3.6))
    t = 0.0
    vx = 80.0 / 3.6
    while vx < 120.0 / 3.6 and t < 15.0:
        t += DT
        vx = car.step(t, VehicleInputs(0.0, 1.0, 0.0)).vx
    # 185 kW / 1564 kg: about 4 s (a 530i does 80-120 km/h in ~4-5 s in gear)
    assert 2.5 <= t <= 6.0, t


def test_full_lock_at_30_mps_stays_bounded():
    car = TwoTrackVehicle()
    car.reset(InitialState(0.0, 0.0, 0.0, 30.0))
    peak_ay = 0.0
    for k in range(1, 501):
        o = car.step(k * DT, VehicleInputs(4.0 * math.pi, 0.0, 0.0))
        peak_ay = max(peak_ay, abs(o.ay))
        assert o.first_non_finite() is None
    assert peak_ay < 1.3 * GRAVITY  # bounded by tyre friction
    assert o.road_wheel_angle == pytest.approx(BMW5.steering.max_angle, rel=0.02)
    assert 0.0 < o.vx < 30.0


def test_launch_from_standstill_and_brake_to_stop():
    car = TwoTrackVehicle()
    car.reset(InitialState(0.0, 0.0, 0.0, 0.0))
    t = 0.0
    for _ in range(300):
        t += DT
        o = car.step(t, VehicleInputs(0.0, 0.5, 0.0))
    assert 5.0 < o.vx < 12.0
    for _ in range(500):
        t += DT
        o = car.step(t, VehicleInputs(0.0, 0.0, 1.0))
        assert o.vx > -0.05
        assert abs(o.ax) < 1.3 * GRAVITY
    assert abs(o.vx) < 0.05
    assert all(abs(w) < 0.5 for w in car.wheel_speeds)


def test_reset_sets_initial_state_and_wheel_speeds():
    car = TwoTrackVehicle()
    o = car.reset(InitialState(3.0, -2.0, 0.5, 20.0))
    assert (o.x, o.y, o.yaw, o.vx, o.vy, o.yaw_rate) == (3.0, -2.0, 0.5, 20.0, 0.0, 0.0)
    assert car.wheel_speeds == pytest.approx([20.0 / BMW5.wheel.radius] * 4)
    o = car.step(1.0, VehicleInputs(0.0, 0.0, 0.0))
    assert math.atan2(o.y + 2.0, o.x - 3.0) == pytest.approx(0.5, abs=1e-9)


def test_non_grid_t_end_is_reached_exactly():
    car = TwoTrackVehicle()
    car.reset(InitialState(0.0, 0.0, 0.0, 10.0))
    o = car.step(0.0125, VehicleInputs(0.0, 0.0, 0.0))
    assert car.t == 0.0125
    assert o.x == pytest.approx(0.125, rel=1e-3)


@pytest.mark.parametrize(
    ("inputs", "signal"),
    [
        (VehicleInputs(math.nan, 0.0, 0.0), "steering_wheel_angle"),
        (VehicleInputs(0.0, 1.5, 0.0), "accel_pedal"),
        (VehicleInputs(0.0, 0.0, -0.1), "brake_pedal"),
        (VehicleInputs(20.0, 0.0, 0.0), "steering_wheel_angle"),
    ],
)
def test_bad_input_names_the_signal(inputs, signal):
    car = TwoTrackVehicle()
    car.reset(InitialState(0.0, 0.0, 0.0, 10.0))
    with pytest.raises(VehicleInputError, match=signal):
        car.step(0.01, inputs)


def test_non_finite_state_raises_with_state_and_time():
    car = TwoTrackVehicle(with_tunables(BMW5, {"mass": 1e-300}))
    car.reset(InitialState(0.0, 0.0, 0.0, 20.0))
    with pytest.raises(VehicleModelError, match=r"state \w+ became .* at t = 0\.010 s"):
        car.step(0.01, VehicleInputs(0.0, 0.0, 0.0))


def test_tunables_and_parameter_errors():
    p = with_tunables(BMW5, {"mass": 2000.0, "steering_ratio": 15.0, "mu": 0.5})
    assert (p.chassis.mass, p.steering.ratio, p.front_tyre.mu_scale, p.rear_tyre.mu_scale) == (
        2000.0, 15.0, 0.5, 0.5)  # fmt: skip
    with pytest.raises(ValueError, match="unknown vehicle parameter"):
        with_tunables(BMW5, {"massa": 1.0})
    with pytest.raises(ValueError, match=r"chassis\.mass"):
        with_tunables(BMW5, {"mass": -1.0})
    assert len(flat_parameters(BMW5)) > 40


def test_geometry_matches_body_dimensions():
    g = TwoTrackVehicle().geometry
    assert g.cg_to_front + g.cg_to_rear == pytest.approx(4.936)
    assert g.width == 1.868
    assert g.wheelbase == pytest.approx(BMW5.chassis.lf + BMW5.chassis.lr)
    assert g.cg_to_front_axle == BMW5.chassis.lf


def test_fmu_runs_do_not_load_numba():
    """Start-up: Numba (0.3 s to import) loads only when a Python vehicle is made."""
    code = ("import sys; from vehicle.factory import make_vehicle; "
            "make_vehicle('twotrack-fmu').close(); print('numba' in sys.modules); "
            "make_vehicle('twotrack'); print('numba' in sys.modules)")  # fmt: skip
    root = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=root, check=True).stdout.split()  # fmt: skip
    assert out == ["False", "True"]
