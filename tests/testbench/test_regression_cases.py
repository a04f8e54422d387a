"""The twelve regression cases (tests/testbench/regression_cases/README.md) in closed loop:
both planners, both drivers, FMU vehicle, full length. None may collide, leave the road or
lose control (the monitors end such a run with its own status)."""

from __future__ import annotations

from pathlib import Path

import pytest
from run_helpers import run_into

from testbench import scenario as scenarios

CASES = sorted((Path(__file__).parent / "regression_cases").glob("case_*.toml"))


def _params():
    for case in CASES:
        for planner in ("proposed", "baseline"):
            for controller in ("pure-pursuit", "stanley"):
                yield pytest.param(case, planner, controller,
                                   id=f"{case.stem}-{planner}-{controller}")


@pytest.mark.slow
@pytest.mark.parametrize(("case", "planner", "controller"), list(_params()))
def test_regression_case_is_survived(case, planner, controller, tmp_path):
    scenario = scenarios.load(str(case))
    outcome = run_into(tmp_path, scenario, planner, controller=controller)
    m = outcome.metrics
    assert outcome.status == "completed", outcome.message
    assert m["collisions"] == 0 and m["off_road"] == 0 and m["loss_of_control"] == 0
    assert m["sim_time_s"] == pytest.approx(scenario.duration)
    assert m["min_gap_m"] > 0.3
    assert m["road_edge_excess_max_m"] < 0.0  # the footprint stayed on the road
