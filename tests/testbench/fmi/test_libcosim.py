"""libcosim runs the vehicle FMU and the traffic FMU from an SSP archive: the vehicle moves
as the testbench's own FMU adapter moves it, the traffic as Traffic stepped in Python with
that vehicle, one macro step after each vehicle output (libcosim's Jacobi transfer), and a
user FMU's units reach the traffic through the connections' linear transformations."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from fmus.build import build_fmu_from_sources
from testbench.fmi import ssp
from testbench.fmi.libcosim import run_system
from testbench.fmi.traffic import default_ego_shape, target_variable
from testbench.scenario import load
from testbench.scenario.traffic import MovingBox, Traffic
from vehicle.fmu_adapter import FmuVehicle
from vehicle.fmu_map import OUTPUT_NAMES, load_mapping
from vehicle.interface import InitialState, VehicleInputs

FIXTURES = Path(__file__).parents[2] / "vehicle" / "fixtures"
DT = 0.01
SWA, ACCEL = 0.3, 0.35  # constant inputs: a gentle accelerating left turn
EGO = ("x", "y", "yaw", "vx")


def start_of(scenario) -> InitialState:
    road = scenario.road()
    rx, ry, th, _, _ = road.pose_at(scenario.ego.s0)
    l0 = road.lane_center(scenario.ego.lane)
    return InitialState(rx - l0 * math.sin(th), ry + l0 * math.cos(th), th,
                        scenario.ego.start_speed)


def system_of(vehicle: Path, traffic: Path, initial: InitialState, duration: float,
              mapping=None, inputs: tuple[ssp.Parameter, ...] = ()) -> ssp.System:
    return ssp.System("testbench", (
        ssp.Component("vehicle", vehicle,
                      ssp.vehicle_initial_parameters(initial, mapping) + inputs),
        ssp.Component("traffic", traffic, (ssp.Parameter("scenario_file", "scenario3"),)),
    ), ssp.vehicle_output_connections("vehicle", "traffic", EGO, mapping), DT, duration)


def test_libcosim_moves_vehicle_and_traffic_as_the_testbench_does(vehicle_fmu, traffic_fmu):
    scenario = load("scenario3")
    initial, n = start_of(scenario), 300
    inputs = (ssp.Parameter("steering_wheel_angle", SWA), ssp.Parameter("accel_pedal", ACCEL))
    n_t = len(scenario.targets)
    targets = [target_variable(i, f) for i in range(n_t) for f in ("x", "y", "yaw", "s", "l")]
    observed = run_system(system_of(vehicle_fmu, traffic_fmu, initial, n * DT, inputs=inputs),
                          {"vehicle": list(OUTPUT_NAMES), "traffic": [*EGO, *targets]})
    np.testing.assert_allclose(observed.time, np.arange(1, n + 1) * DT, rtol=0, atol=1e-15)

    adapter = FmuVehicle(vehicle_fmu)
    try:
        first = adapter.reset(initial)
        states = [first] + [adapter.step((k + 1) * DT, VehicleInputs(SWA, ACCEL, 0.0))
                            for k in range(n)]
    finally:
        adapter.close()
    for name in OUTPUT_NAMES:  # the same FMU, the same inputs: the same numbers
        np.testing.assert_array_equal(observed[f"vehicle.{name}"],
                                      [getattr(o, name) for o in states[1:]], err_msg=name)
    assert states[-1].vx > states[0].vx + 1.0 and abs(states[-1].yaw - states[0].yaw) > 0.1
    for name in EGO:  # during step k the traffic held the vehicle's output at t_k
        np.testing.assert_array_equal(observed[f"traffic.{name}"],
                                      [getattr(o, name) for o in states[:-1]], err_msg=name)

    road = scenario.road()
    traffic = Traffic(scenario.targets, road, scenario.traffic)
    ego, hint, expected = default_ego_shape(), scenario.ego.s0, []
    for k in range(n):
        o = states[k]
        hint = road.locate(o.x, o.y, hint)[0]
        c = ego.centre_offset
        traffic.step(k * DT, DT, hint, MovingBox(o.x + c * math.cos(o.yaw),
                                                 o.y + c * math.sin(o.yaw), o.yaw,
                                                 ego.length, ego.width, o.vx))
        expected.append([v for t in traffic.targets for v in (t.x, t.y, t.yaw, t.s, t.l)])
    got = np.column_stack([observed[f"traffic.{name}"] for name in targets])
    np.testing.assert_allclose(got, np.array(expected), rtol=0.0, atol=1e-9)


def test_a_user_fmus_units_reach_the_traffic_through_linear_transformations(traffic_fmu,
                                                                               fmu_dir):
    bicycle = build_fmu_from_sources(FIXTURES / "bicycle_fmu", "bicycle",
                                     fmu_dir / "bicycle.fmu")
    mapping = load_mapping(FIXTURES / "bicycle_map.toml")
    initial = InitialState(5.0, -1.0, 0.05, 15.0)
    raw = [m.name for m in mapping.outputs[:4]]  # pos_x, pos_y, psi_deg, u_kmh
    inputs = (ssp.Parameter(mapping.inputs[1].name, 0.4),)  # throttle
    observed = run_system(system_of(bicycle, traffic_fmu, initial, 0.5, mapping, inputs),
                          {"vehicle": raw, "traffic": list(EGO)})
    for signal, fmu_name in zip(EGO, raw, strict=True):
        m = mapping.outputs[OUTPUT_NAMES.index(signal)]
        converted = m.scale * observed[f"vehicle.{fmu_name}"] + m.offset
        np.testing.assert_allclose(observed[f"traffic.{signal}"][1:], converted[:-1],
                                   rtol=1e-15, atol=1e-12, err_msg=signal)
    # the first step holds the initial state, which went in through the mapping's parameters
    first = [observed[f"traffic.{s}"][0] for s in EGO]
    assert first == pytest.approx([5.0, -1.0, 0.05, 15.0], rel=1e-12)
    assert observed["vehicle.u_kmh"][-1] > 15.0 * 3.6 + 1.0  # km/h, accelerating


def test_a_step_an_fmu_refuses_stops_the_run_with_libcosims_error(vehicle_fmu, traffic_fmu):
    # (an FMU failing its initialisation aborts the process: libcosim 0.0.6 initialises on
    # a thread pool that does not catch the error, so that case is not tried here)
    system = system_of(vehicle_fmu, traffic_fmu, InitialState(0.0, 0.0, 0.0, 10.0), 0.1)
    system = ssp.System(system.name, system.components, system.connections, 0.015, 0.1)
    observed = run_system(system, {"vehicle": ["x"]})
    assert observed.error is not None
    assert re.search(r"(?s)step 1 .*traffic.*whole multiple", observed.error)
    assert observed.time.size == observed["vehicle.x"].size == 0
