"""Swapping vehicles: mapping files, check_fmu, the adapter, the factory, a foreign FMU."""

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from vehicle.factory import make_vehicle
from vehicle.fmu_adapter import FmuVehicle
from vehicle.fmu_check import check_fmu
from vehicle.fmu_map import (
    DEFAULT_MAPPING,
    OUTPUT_NAMES,
    SignalMap,
    VehicleConfigError,
    load_mapping,
    mapping_from_dict,
)
from vehicle.interface import InitialState, VehicleInputError, VehicleInputs, VehicleModelError
from vehicle.manoeuvres import steady_turn, step_steer
from vehicle.twotrack import TwoTrackVehicle

MAP = Path(__file__).parent / "fixtures" / "bicycle_map.toml"
DEG = math.pi / 180.0


def test_mapping_file_is_parsed_with_scales_and_ratio():
    m = load_mapping(MAP)
    assert m.road_wheel_ratio == 13.0
    assert m.inputs[0] == SignalMap("delta_deg", 1.0 / DEG)
    assert m.inputs[1] == SignalMap("throttle")
    assert dict(zip(OUTPUT_NAMES, m.outputs, strict=True))["vx"].apply(36.0) == pytest.approx(10.0)
    assert m.initial[3].apply(10.0) == pytest.approx(36.0)
    assert m.geometry is not None and m.geometry.length == 4.5 and m.geometry.width == 1.8
    assert [s[1] for s in m.signals()][:3] == ["road_wheel_angle", "accel_pedal", "brake_pedal"]


def _base() -> dict:
    return {
        "inputs": {"steering_wheel_angle": "a", "accel_pedal": "b", "brake_pedal": "c"},
        "outputs": {n: n for n in OUTPUT_NAMES},
        "initial": {n: n for n in ("x0", "y0", "yaw0", "vx0")},
    }


@pytest.mark.parametrize(
    ("edit", "pattern"),
    [
        (lambda d: d["outputs"].pop("yaw_rate"), r"outputs\.yaw_rate"),
        (lambda d: d["inputs"].update(road_wheel_angle="r"), "exactly one of"),
        (lambda d: d["outputs"].update(vx={"name": "v", "scale": "fast"}), r"outputs\.vx\.scale"),
        (lambda d: d["outputs"].update(vx={"name": "v", "scale": 0}), r"outputs\.vx\.scale"),
        (lambda d: d["initial"].update(vx0=3), r"initial\.vx0"),
        (lambda d: d.update(extra={}), "unknown section"),
        (lambda d: d.update(geometry={"length": -1.0}), r"geometry\.length"),
    ],
)
def test_mapping_errors_name_the_key(edit, pattern):
    data = _base()
    edit(data)
    with pytest.raises(VehicleConfigError, match=pattern) as err:
        mapping_from_dict(data, "my_map.toml")
    assert "my_map.toml" in str(err.value)


def test_mapping_file_errors_name_the_file(tmp_path):
    with pytest.raises(VehicleConfigError, match="cannot read"):
        load_mapping(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[inputs\n")
    with pytest.raises(VehicleConfigError, match=r"bad\.toml: not valid TOML"):
        load_mapping(bad)


def test_check_fmu_accepts_matching_fmus(bmw_fmu, bicycle_fmu):
    assert check_fmu(bmw_fmu) == []
    assert check_fmu(bicycle_fmu, load_mapping(MAP)) == []


def test_check_fmu_names_missing_and_wrong_signals(bicycle_fmu):
    problems = check_fmu(bicycle_fmu)  # default names do not exist in the bicycle FMU
    assert any(p.startswith("input steering_wheel_angle:") and "missing" in p for p in problems)
    assert len(problems) == 16
    m = load_mapping(MAP)
    outputs = list(m.outputs)
    outputs[OUTPUT_NAMES.index("yaw_rate")] = SignalMap("throttle")  # an input, not an output
    wrong = check_fmu(bicycle_fmu, replace(m, outputs=tuple(outputs)))
    assert wrong == ["output yaw_rate: FMU variable 'throttle' has causality 'input'; "
                     "expected output"]  # fmt: skip


def test_check_fmu_reports_unreadable_files(tmp_path):
    junk = tmp_path / "junk.fmu"
    junk.write_bytes(b"not a zip")
    problems = check_fmu(junk)
    assert len(problems) == 1 and "cannot read the FMU" in problems[0]


def test_foreign_fmu_runs_through_mapping(bicycle_fmu):
    car = make_vehicle(str(bicycle_fmu), MAP)
    try:
        o = car.reset(InitialState(1.0, 2.0, 0.3, 25.0))
        # exact unit round trips: km/h and degrees on the way in and out
        assert (o.x, o.y) == (1.0, 2.0)
        assert o.yaw == pytest.approx(0.3, rel=1e-12)
        assert o.vx == pytest.approx(25.0, rel=1e-12)
        assert car.geometry.length == 4.5
        o = car.step(0.01, VehicleInputs(0.26, 0.0, 0.0))
        assert o.road_wheel_angle == pytest.approx(0.02, rel=1e-12)  # 0.26 / 13 through degrees
    finally:
        car.close()


def test_foreign_linear_fmu_agrees_with_twotrack_in_linear_range(bicycle_fmu):
    bike = make_vehicle(str(bicycle_fmu), MAP)
    try:
        vx_b, r_b, ay_b, _ = steady_turn(bike, 25.0, math.radians(10.0), duration=6.0)
    finally:
        bike.close()
    vx_t, r_t, ay_t, _ = steady_turn(TwoTrackVehicle(), 25.0, math.radians(10.0), duration=6.0)
    assert vx_b == pytest.approx(vx_t, rel=0.01)
    # same axle stiffness (70 kN/rad), mass and axle positions: the linear model differs only
    # by the tyre load sensitivity and load transfer of the two-track model
    assert r_b == pytest.approx(r_t, rel=0.08)
    assert ay_b == pytest.approx(ay_t, rel=0.08)


def test_failing_do_step_names_fmu_time_and_status(bicycle_fmu):
    car = FmuVehicle(bicycle_fmu, load_mapping(MAP))
    try:
        car.reset(InitialState(0.0, 0.0, 0.0, 20.0))
        car.step(0.01, VehicleInputs(0.0, 0.0, 0.0))
        # 12 rad / 13 = 53 deg road-wheel: outside the fixture's 45 deg validity
        with pytest.raises(VehicleModelError) as err:
            car.step(0.02, VehicleInputs(12.0, 0.0, 0.0))
        msg = str(err.value)
        assert "bicycle.fmu" in msg and "t = 0.010 s" in msg and "fmi2Error" in msg
        assert "delta_deg beyond 45 deg" in msg
    finally:
        car.close()


def test_bmw_fmu_non_finite_state_fails_do_step(bmw_fmu):
    car = FmuVehicle(bmw_fmu, parameters={"mass": 1e-300})
    try:
        car.reset(InitialState(0.0, 0.0, 0.0, 20.0))
        with pytest.raises(VehicleModelError, match=r"bmw5_twotrack\.fmu: fmi2DoStep returned "
                           r"fmi2Error at t = 0\.000 s.*became non-finite"):  # fmt: skip
            car.step(0.01, VehicleInputs(0.0, 0.0, 0.0))
    finally:
        car.close()


def test_fmu_vehicle_validates_inputs(bmw_fmu):
    car = FmuVehicle(bmw_fmu)
    try:
        car.reset(InitialState(0.0, 0.0, 0.0, 20.0))
        with pytest.raises(VehicleInputError, match="accel_pedal"):
            car.step(0.01, VehicleInputs(0.0, math.nan, 0.0))
    finally:
        car.close()


def test_python_and_fmu_agree_on_step_steer(bmw_fmu):
    fmu = FmuVehicle(bmw_fmu)
    try:
        a = step_steer(fmu, 100.0 / 3.6, math.radians(25.0))
    finally:
        fmu.close()
    b = step_steer(TwoTrackVehicle(), 100.0 / 3.6, math.radians(25.0))
    peak = np.abs(b["yaw_rate"]).max()
    assert np.abs(a["yaw_rate"] - b["yaw_rate"]).max() <= 0.01 * peak
    assert np.abs(a["ay"] - b["ay"]).max() <= 0.05
    assert np.abs(a["rwa"] - b["rwa"]).max() <= 1e-6


def test_fmu_reset_restarts_and_tunables_apply():
    car = make_vehicle("twotrack-fmu", parameters={"mu": 0.3})
    try:
        car.reset(InitialState(0.0, 0.0, 0.0, 20.0))
        for k in range(1, 201):
            o = car.step(k * 0.01, VehicleInputs(4.0, 0.0, 0.0))
        assert abs(o.ay) < 0.4 * 9.81  # friction-limited at mu = 0.3
        o = car.reset(InitialState(5.0, 0.0, 0.0, 10.0))
        assert (o.x, o.vx, o.yaw_rate) == (5.0, 10.0, 0.0)
    finally:
        car.close()


def test_factory_errors_name_expected_kinds(tmp_path):
    with pytest.raises(ValueError, match="twotrack, twotrack-fmu"):
        make_vehicle("bicycle")
    with pytest.raises(ValueError, match="does not exist"):
        make_vehicle(str(tmp_path / "none.fmu"))
    with pytest.raises(ValueError, match="unknown vehicle parameter"):
        make_vehicle("twotrack", parameters={"wings": 2.0})


def test_default_mapping_is_identity():
    assert all(s.name == n and s.scale == 1.0 and s.offset == 0.0
               for _, n, s in DEFAULT_MAPPING.signals())  # fmt: skip


def test_outputs_are_the_mapping_applied_to_the_raw_values(bicycle_fmu):
    """The adapter's inlined conversion is SignalMap.apply to the last bit."""
    car = make_vehicle(str(bicycle_fmu), MAP)
    try:
        car.reset(InitialState(1.0, 2.0, 0.3, 25.0))
        rng = np.random.default_rng(4)
        for k in range(200):
            out = car.step(0.01 * (k + 1), VehicleInputs(float(rng.uniform(-0.3, 0.3)),
                                                         float(rng.uniform(0.0, 0.5)), 0.0))
            raw = car._slave.getReal(car._out_refs)
            expected = [m.apply(v) for m, v in zip(car.mapping.outputs, raw, strict=True)]
            assert [getattr(out, name) for name in OUTPUT_NAMES] == expected
    finally:
        car.close()
