"""Fixtures of the testbench tests."""

from collections.abc import Callable

import pytest
from paper_runs import simulate

from testbench.cosim import SimResult
from testbench.scenario import Scenario


@pytest.fixture(scope="session")
def paper_run() -> Callable[[str, str, str, str], tuple[Scenario, SimResult]]:
    """``paper_run(scenario, planner, controller, vehicle)``: the run of
    :func:`paper_runs.simulate`, simulated once per session and shared by the tests."""
    done: dict[tuple[str, str, str, str], tuple[Scenario, SimResult]] = {}

    def run(*combination: str) -> tuple[Scenario, SimResult]:
        if combination not in done:
            done[combination] = simulate(*combination)
        return done[combination]

    return run
