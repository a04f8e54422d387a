"""The traffic FMU through FMPy: a valid FMU that moves the targets exactly as
testbench.scenario.traffic.Traffic moves them in Python, cut-in included."""

from __future__ import annotations

import math
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from fmpy_driver import Driven

from testbench.cli import main
from testbench.fmi.traffic import (
    TARGET_FIELDS,
    build_traffic_fmu,
    default_ego_shape,
    target_variable,
)
from testbench.scenario import load
from testbench.scenario.traffic import MovingBox, Traffic

DT = 0.01
COMMONROAD = Path(__file__).parents[1] / "commonroad_fixtures"


def weaving(road, speed: float, s0: float = 0.0, lane: int = 1, weave: float = 0.3):
    """A scripted ego: ``ego(k)`` is (x, y, yaw, vx) at step ``k``, along ``lane`` from
    station ``s0`` at ``speed``, weaving ``weave`` [m] about the lane's centre."""

    def ego(k: int) -> tuple[float, float, float, float]:
        t = k * DT
        l = road.lane_center(lane) + weave * math.sin(0.5 * t)
        rx, ry, th, _, _ = road.pose_at(s0 + speed * t)
        return (rx - l * math.sin(th), ry + l * math.cos(th),
                th + 0.02 * math.cos(0.5 * t) * (weave > 0.0), speed)

    return ego


def python_traffic(scenario, n_steps: int, ego, mode: str | None = None) -> np.ndarray:
    """Traffic stepped as the built-in loop steps it: rows (step, target, x y yaw s l)."""
    road = scenario.road()
    traffic = Traffic(scenario.targets, road, mode or scenario.traffic)
    shape = default_ego_shape()
    hint = scenario.ego.s0
    rows = []
    for k in range(n_steps):
        x, y, yaw, vx = ego(k)
        s = road.locate(x, y, hint)[0]
        hint = s
        c = shape.centre_offset
        traffic.step(k * DT, DT, s, MovingBox(x + c * math.cos(yaw), y + c * math.sin(yaw),
                                              yaw, shape.length, shape.width, vx))
        rows.append([[t.x, t.y, t.yaw, t.s, t.l] for t in traffic.targets])
    return np.array(rows)


def fmu_traffic(path, n_targets: int, n_steps: int, ego, per_step: int = 1) -> np.ndarray:
    """The same through the FMU, ``per_step`` controller periods per communication step (a
    target out of the scene: NaN, as in Python)."""
    fmu = Driven(path)
    fields = ("x", "y", "yaw", "s", "l", "valid")
    names = [target_variable(i, f) for i in range(n_targets) for f in fields]
    try:
        fmu.slave.setupExperiment(startTime=0.0)
        fmu.slave.enterInitializationMode()
        fmu.set(dict(zip(("x", "y", "yaw", "vx"), ego(0), strict=True)))
        fmu.slave.exitInitializationMode()
        rows = []
        for k in range(0, n_steps, per_step):
            fmu.set(dict(zip(("x", "y", "yaw", "vx"), ego(k), strict=True)))
            fmu.slave.doStep(currentCommunicationPoint=k * DT,
                             communicationStepSize=per_step * DT)
            values = np.array(fmu.get(names)).reshape(n_targets, len(fields))
            values[values[:, -1] == 0.0, :-1] = np.nan
            rows.append(values[:, :-1])
    finally:
        fmu.close()
    return np.array(rows)


def test_fmpy_finds_no_problem_in_the_traffic_fmu(traffic_fmu):
    assert validate_fmu(str(traffic_fmu)) == []
    md = zipfile.ZipFile(traffic_fmu).read("modelDescription.xml").decode()
    assert md.count('causality="output"') == 1 + 32 * len(TARGET_FIELDS)  # ego_s, 32 slots


def test_the_fmu_moves_the_targets_as_traffic_does_cut_in_included(traffic_fmu):
    scenario = load("scenario3")
    road = scenario.road()
    n, ego = 1500, weaving(road, 40.0)  # it closes on TG4 (a cut-in below 10 m) after 13.4 s
    expected = python_traffic(scenario, n, ego)
    got = fmu_traffic(traffic_fmu, len(scenario.targets), n, ego)
    tg4 = [t.id for t in scenario.targets].index("TG4")
    lane_0, lane_1 = (road.lane_center(i) for i in (0, 1))
    assert expected[0, tg4, 4] == pytest.approx(lane_0)
    assert expected[-1, tg4, 4] > lane_0 + 0.3 * (lane_1 - lane_0)  # it is cutting in
    np.testing.assert_allclose(got, expected, rtol=0.0, atol=1e-9)


def test_replayed_targets_react_to_the_ego_in_the_fmu_as_in_python(fmu_dir):
    file = COMMONROAD / "DEU_IV21-3_1_T-1.xml"
    fmu = build_traffic_fmu(fmu_dir / "reactive.fmu", str(file), "reactive", max_targets=4)
    scenario = load(str(file))
    # the ego crawls in the middle lane ahead of car-6, which brakes for it when reactive
    n, ego = 300, weaving(scenario.road(), 3.0, s0=45.0, weave=0.0)
    expected = python_traffic(scenario, n, ego, "reactive")
    replayed = python_traffic(scenario, n, ego, "replay")
    assert np.nanmax(np.abs(expected - replayed)) > 5.0
    np.testing.assert_allclose(fmu_traffic(fmu, 4, n, ego), expected, rtol=0.0, atol=1e-9)


def test_a_long_communication_step_runs_the_controller_periods_inside(traffic_fmu):
    scenario = load("scenario3")
    n, ego = 200, weaving(scenario.road(), 30.0)
    five = fmu_traffic(traffic_fmu, len(scenario.targets), n, ego, per_step=5)
    assert five.shape[0] == n // 5
    # the FMU holds the ego's inputs over 5 periods, as this ego does
    held = python_traffic(scenario, n, lambda k: ego(k - k % 5))
    np.testing.assert_allclose(five, held[4::5], rtol=0.0, atol=1e-9)


def test_target_velocity_is_its_speed_along_its_heading(traffic_fmu):
    fmu = Driven(traffic_fmu)
    try:
        fmu.slave.setupExperiment(startTime=0.0)
        fmu.slave.enterInitializationMode()
        fmu.set({"x": 0.0, "y": 0.0, "yaw": 0.0, "vx": 20.0})
        fmu.slave.exitInitializationMode()
        for k in range(3):
            fmu.slave.doStep(currentCommunicationPoint=k * DT, communicationStepSize=DT)
        vx, vy, vs, valid, spare = fmu.get([target_variable(0, "vx"), target_variable(0, "vy"),
                                            target_variable(0, "vs"),
                                            target_variable(0, "valid"),
                                            target_variable(31, "valid")])
    finally:
        fmu.close()
    assert (vx, vy, valid, spare) == (pytest.approx(50 / 3.6), pytest.approx(0.0, abs=1e-12),
                                      1.0, 0.0)
    assert vs == pytest.approx(vx)  # a straight road: the station rate is the speed


def test_a_bad_scenario_file_fails_initialisation_with_its_message(traffic_fmu, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(load("scenario1").name.join(['name = "', '"\nduration = -1.0\n']))
    fmu = Driven(traffic_fmu)
    try:
        fmu.slave.setupExperiment(startTime=0.0)
        fmu.slave.enterInitializationMode()
        fmu.slave.setString([fmu.refs["scenario_file"]], [str(bad)])
        with pytest.raises(FMICallException):
            fmu.slave.exitInitializationMode()
    finally:
        fmu.slave.freeInstance()
    errors = [m for m in fmu.log if m.startswith("3: ")]  # fmi2Error, the slave's own line
    assert errors and errors[0].startswith(f"3: {bad}: ")
    assert "expected" in errors[0]


def test_the_fmu_finds_the_project_from_its_recorded_environment(traffic_fmu, tmp_path):
    """A Python without site (no .pth files: the editable install is invisible) that sees
    FMPy but not the project loads the FMU: the slave adds the recorded environment."""
    paths = [p for p in sys.path if p.endswith(("site-packages", ".zip", "lib-dynload"))
             or p.rstrip("/").endswith(f"python{sys.version_info.major}."
                                        f"{sys.version_info.minor}")]
    script = (
        "import sys\n"
        f"sys.path[:] = {paths!r}\n"
        "try:\n    import testbench\nexcept ImportError:\n    pass\n"
        "else:\n    raise SystemExit('the project is importable without the FMU')\n"
        "from fmpy import simulate_fmu\n"
        f"r = simulate_fmu({str(traffic_fmu)!r}, stop_time=0.05, step_size=0.01,\n"
        "                 output_interval=0.01, output=['target[0].x'])\n"
        "print(r['target[0].x'][-1])\n"
    )
    done = subprocess.run([sys.executable, "-S", "-c", script], cwd=tmp_path,
                          capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 0, done.stderr
    assert float(done.stdout.split()[-1]) == pytest.approx(60.0 + 5 * DT * 50 / 3.6)


def test_the_command_line_builds_the_fmu_or_names_the_bad_input(tmp_path, capsys):
    out = tmp_path / "t.fmu"
    assert main(["fmu", "build-traffic", "scenario2", "--max-targets", "3",
                 "--out", str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    md = zipfile.ZipFile(out).read("modelDescription.xml").decode()
    assert 'name="target[2].valid"' in md and 'name="target[3].x"' not in md
    assert main(["fmu", "build-traffic", "scenario3", "--max-targets", "2",
                 "--out", str(out)]) == 2
    assert "has 4 targets; expected --max-targets >= 4" in capsys.readouterr().err
