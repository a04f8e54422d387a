"""The FMU build: caching, validation, standalone simulation, generated parameters."""

import math
import re

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from fmus.build import FmuBuildError, build_fmu, build_fmu_from_sources, params_header
from vehicle.interface import InitialState, VehicleInputs
from vehicle.params import BMW5, flat_parameters
from vehicle.twotrack import TwoTrackVehicle


def test_fmu_validates_without_problems(bmw_fmu):
    assert validate_fmu(str(bmw_fmu)) == []
    md = read_model_description(str(bmw_fmu))
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    units = {v.name: v.unit for v in md.modelVariables}
    assert units["yaw_rate"] == "rad/s" and units["ay"] == "m/s2" and units["mass"] == "kg"
    tunable = {v.name for v in md.modelVariables if v.variability == "tunable"}
    assert tunable == {"mass", "steering_ratio", "mu", "abs", "tcs"}


def test_standalone_simulation_matches_python_model(bmw_fmu):
    swa = math.radians(30.0)
    signals = np.array([(0.0, swa, 0.12, 0.0), (3.0, swa, 0.12, 0.0)],
                       dtype=[("time", float), ("steering_wheel_angle", float),
                              ("accel_pedal", float), ("brake_pedal", float)])  # fmt: skip
    res = simulate_fmu(str(bmw_fmu), start_values={"vx0": 27.0}, stop_time=3.0,
                       output_interval=0.01, input=signals)  # fmt: skip
    car = TwoTrackVehicle()
    car.reset(InitialState(0.0, 0.0, 0.0, 27.0))
    o = car.step(3.0, VehicleInputs(swa, 0.12, 0.0))
    last = res[-1]
    assert last["time"] == pytest.approx(3.0)
    for name in ("x", "y", "yaw", "vx", "vy", "yaw_rate", "ay", "road_wheel_angle"):
        assert last[name] == pytest.approx(getattr(o, name), rel=1e-6, abs=1e-9), name


def test_generated_header_holds_every_parameter_exactly():
    text = params_header()
    flat = flat_parameters(BMW5)
    for key, value in flat.items():
        group, field = key.split(".")
        m = re.search(rf"\.{group} = \{{[^}}]*\.{field} = ([^,}}]+)", text)
        assert m is not None, key
        assert float(m.group(1)) == value, key


def test_build_is_cached_and_forced(tmp_path):
    first = build_fmu(tmp_path)
    stamp = first.stat().st_mtime_ns
    assert build_fmu(tmp_path).stat().st_mtime_ns == stamp
    hash_text = first.with_suffix(".fmu.sha256").read_text()
    assert build_fmu(tmp_path, force=True).with_suffix(".fmu.sha256").read_text() == hash_text


def test_compiler_failure_reports_command_and_stderr(tmp_path):
    src = tmp_path / "broken"
    src.mkdir()
    (src / "model.c").write_text("int broken( {\n")
    (src / "modelDescription.xml").write_text("<fmiModelDescription/>")
    with pytest.raises(FmuBuildError, match=r"(?s)command: .*gcc.*compiler stderr:.*model\.c"):
        build_fmu_from_sources(src, "broken", tmp_path / "out" / "broken.fmu")


def test_missing_sources_are_reported(tmp_path):
    with pytest.raises(FmuBuildError, match=r"modelDescription\.xml"):
        build_fmu_from_sources(tmp_path, "none", tmp_path / "none.fmu")
