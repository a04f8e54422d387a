"""Fixtures of the testbench tests."""

from collections.abc import Callable

import pytest
from paper_runs import PaperRun, simulate


@pytest.fixture(scope="session")
def paper_run() -> Callable[..., PaperRun]:
    """``paper_run(scenario, planner, controller, vehicle)``: the run of
    :func:`paper_runs.simulate`, simulated once per session and shared by the tests."""
    done: dict[tuple[str, ...], PaperRun] = {}

    def run(*combination: str) -> PaperRun:
        if combination not in done:
            done[combination] = simulate(*combination)
        return done[combination]

    return run
