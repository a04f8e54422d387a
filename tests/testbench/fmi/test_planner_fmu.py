"""The planner FMU (testbench.fmi.planner): valid FMI 2.0, the same commands as the built-in
loop's driver when fed the loop's own signals, and bad input handled by FMI statuses."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from fmpy_driver import Driven

from testbench.fmi.planner import (
    COMMANDS,
    TARGET_INPUTS,
    VEHICLE_OUTPUTS,
    PlannerBuild,
    build_planner_fmu,
    target_input,
)
from testbench.fmi.traffic import TARGET_FIELDS, TrafficStepper, ego_shape
from testbench.run import make_planner
from testbench.scenario import load
from testbench.sim.cosim import CoSimulation
from vehicle.fmu_check import check_fmu
from vehicle.params import BMW5
from vehicle.twotrack import TwoTrackVehicle

MAX_TARGETS = 4


@pytest.fixture(scope="module")
def planner_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("planner_fmu") / "planner.fmu"
    return build_planner_fmu(PlannerBuild(max_targets=MAX_TARGETS, path_points=5), out)


@contextmanager
def _started(fmu: Path, scenario_file: str) -> Iterator[Driven]:
    """An instance of the planner FMU in initialisation mode, its scenario set; freed when
    the block ends (an instance left to the interpreter's exit is freed while it shuts
    down, which corrupts the heap now and then)."""
    driven = Driven(fmu, "planner")
    try:
        driven.slave.setupExperiment(startTime=0.0)
        driven.slave.enterInitializationMode()
        driven.slave.setString([driven.refs["scenario_file"]], [scenario_file])
        yield driven
    finally:
        driven.slave.freeInstance()


def test_planner_fmu_is_valid(planner_fmu: Path) -> None:
    assert validate_fmu(str(planner_fmu)) == []
    names = {v.name: v for v in read_model_description(str(planner_fmu)).modelVariables}
    assert {f"target[{MAX_TARGETS - 1}].{f}" for f in TARGET_INPUTS} <= set(names)
    assert f"target[{MAX_TARGETS}].x" not in names
    assert all(names[n].causality == "output" for n in COMMANDS)
    assert all(names[n].causality == "input" for n in VEHICLE_OUTPUTS)


def _slots(stepper: TrafficStepper) -> dict[str, float]:
    values: dict[str, float] = {}
    for slot, row in enumerate(stepper.slots()):
        by_field = dict(zip(TARGET_FIELDS, row, strict=True))
        values.update({target_input(slot, f): by_field[f] for f in TARGET_INPUTS})
    return values


def test_planner_fmu_gives_the_loops_commands(planner_fmu: Path) -> None:
    """Fed the built-in loop's own vehicle outputs and targets step by step, the FMU (the
    same controller behind FMI, targets from world poses) commands what the loop's driver
    commanded, over 9 s of scenario 1 with its planning cycles."""
    scenario = replace(load("scenario1"), duration=9.0)
    planner, _ = make_planner("proposed", scenario, BMW5.geometry())
    vehicle = TwoTrackVehicle(BMW5)
    result = CoSimulation(scenario, planner, vehicle, "stanley").run()
    assert result.status == "completed"
    log = result.log
    geo = vehicle.geometry
    traffic = TrafficStepper(scenario, ego_shape(geo), MAX_TARGETS)
    with _started(planner_fmu, "scenario1") as fmu:
        fmu.slave.exitInitializationMode()
        dt = 1.0 / scenario.rates.controller_hz
        got = []
        for k in range(log["t"].size):
            fmu.set({name: float(log[name][k]) for name in VEHICLE_OUTPUTS})
            fmu.set(_slots(traffic))
            fmu.slave.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
            got.append(fmu.get(list(COMMANDS)))
            traffic.advance(k * dt, dt, *(float(log[n][k]) for n in ("x", "y", "yaw", "vx")))
        got_arr = np.array(got)
        want = np.column_stack([log[n] for n in COMMANDS])
        assert got_arr.shape == want.shape == (901, 3)
        assert np.abs(got_arr - want).max() < 1e-9
        assert log["l"][-1] - log["l"][0] > 2.0  # the window covers most of a lane change
        fmu.slave.terminate()


def test_planner_fmu_survives_nan_states_and_garbage_targets(planner_fmu: Path) -> None:
    """A NaN vehicle state makes the FMU brake with its steering held (a warning, not an
    error); garbage in slots marked invalid changes nothing."""
    with _started(planner_fmu, "scenario1") as fmu:
        fmu.slave.exitInitializationMode()
        sc = load("scenario1")
        start = sc.initial_state(sc.road())
        state = dict.fromkeys(VEHICLE_OUTPUTS, 0.0) | {"x": start.x0, "y": start.y0,
                                                       "yaw": start.yaw0, "vx": start.vx0}
        garbage = {target_input(i, f): math.nan if f != "valid" else 0.0
                   for i in range(MAX_TARGETS) for f in TARGET_INPUTS}
        garbage[target_input(0, "x")] = 1e300
        dt = 0.01
        clean = []
        for k in range(20):
            fmu.set(state | garbage)
            fmu.slave.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
            clean.append(fmu.get(list(COMMANDS)))
        steer = clean[-1][0]
        brakes = []
        for k in range(20, 40):
            fmu.set(state | {"yaw_rate": math.nan})
            fmu.slave.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
            brakes.append(fmu.get(list(COMMANDS)))
        assert all(b[0] == steer and b[1] == 0.0 for b in brakes)
        assert brakes[-1][2] > 0.1  # braking, on the speed controller's ramp
        assert any("yaw_rate" in m and "not finite" in m for m in fmu.log)
        assert [m for m in fmu.log if "not finite" in m] == [fmu.log[-1]]  # once


def test_planner_fmu_refuses_a_bad_scenario_at_initialisation(planner_fmu: Path,
                                                              tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    shutil.copyfile(Path(load("scenario1").path), bad)
    bad.write_text(bad.read_text().replace("duration", "duratoin", 1))
    with _started(planner_fmu, str(bad)) as fmu:
        with pytest.raises(FMICallException) as raised:
            fmu.slave.exitInitializationMode()
        # pythonfmu turns every exception of a slave into fmi2Fatal; the slave's message first
        assert raised.value.status == 4
        assert any(str(bad) in m and "duration: missing" in m for m in fmu.log), fmu.log


def test_fmu_check_accepts_the_planner_fmu_as_the_vehicles_counterpart(
        planner_fmu: Path, vehicle_fmu: Path, tmp_path: Path) -> None:
    """``testbench fmu check --role planner``: the planner FMU takes every vehicle output in
    and gives every vehicle input out; the vehicle FMU is no counterpart, nor the planner
    FMU a vehicle."""
    assert check_fmu(planner_fmu, counterpart=True) == []
    as_vehicle = check_fmu(planner_fmu)
    assert len([p for p in as_vehicle if "has causality 'output'; expected input" in p]) == 3
    wrong = check_fmu(vehicle_fmu, counterpart=True)
    assert len([p for p in wrong if "expected output" in p]) == 3
    assert len([p for p in wrong if "expected input" in p]) == len(VEHICLE_OUTPUTS)
    out = tmp_path / "built.fmu"
    cli = [sys.executable, "-m", "testbench.cli", "fmu"]
    subprocess.run([*cli, "build-planner", "--planner", "baseline", "--max-targets", "2",
                    "--out", str(out)], check=True, capture_output=True)
    names = {v.name for v in read_model_description(str(out)).modelVariables}
    assert "target[1].valid" in names and "target[2].valid" not in names
    checked = subprocess.run([*cli, "check", str(out), "--role", "planner"],
                             capture_output=True, text=True)
    assert checked.returncode == 0 and checked.stdout.strip() == f"{out}: OK"
