"""The twelve regression cases (tests/testbench/regression_cases/README.md) in closed loop:
both planners, both drivers, FMU vehicle, full length. None may collide, leave the road or
lose control (the monitors end such a run with its own status)."""

from __future__ import annotations

from pathlib import Path

import pytest

from testbench import scenario as scenarios
from testbench.run import execute
from vehicle.factory import make_vehicle

CASES = sorted((Path(__file__).parent / "regression_cases").glob("case_*.toml"))
# Still failing on this branch, for reasons outside the driver (README section
# "Reliability"): the baseline starts a lane change to pass a braking cut-in while a faster
# car approaches in the target lane, is blocked, and brakes during the swerve; with Stanley
# the car behind hits it. 372: while the proposed planner overtakes in the left lane, T4
# changes lanes into it 36 m ahead, 12 m/s slower; the quintic lane change is predicted too
# late (the planner branch predicts lane-changing targets). Needs the planner branch (and
# ABS from the vehicle branch).
OTHER_BRANCHES = {("case_074", "baseline", "stanley"), ("case_372", "proposed", "pure-pursuit"),
                  ("case_372", "proposed", "stanley")}


def _params():
    for case in CASES:
        for planner in ("proposed", "baseline"):
            for controller in ("pure-pursuit", "stanley"):
                marks = [pytest.mark.xfail(reason="needs the planner and vehicle branches",
                                           strict=True)] if (
                    (case.stem, planner, controller) in OTHER_BRANCHES) else []
                yield pytest.param(case, planner, controller, marks=marks,
                                   id=f"{case.stem}-{planner}-{controller}")


@pytest.mark.slow
@pytest.mark.parametrize(("case", "planner", "controller"), list(_params()))
def test_regression_case_is_survived(case, planner, controller, tmp_path):
    scenario = scenarios.load(str(case))
    vehicle = make_vehicle("twotrack-fmu", None)
    try:
        outcome = execute(scenario, planner, vehicle, "twotrack-fmu", controller, tmp_path)
    finally:
        vehicle.close()
    m = outcome.metrics
    assert outcome.status == "completed", outcome.message
    assert m["collisions"] == 0 and m["off_road"] == 0 and m["loss_of_control"] == 0
    assert m["sim_time_s"] == pytest.approx(scenario.duration)
    assert m["min_gap_m"] > 0.3
    assert m["road_edge_excess_max_m"] < 0.0  # the footprint stayed on the road
