"""Short closed-loop runs (18 s of scenario 1's situation) with each vehicle kind."""

from pathlib import Path

import numpy as np
import pytest

from testbench import scenario as sc_mod
from testbench.metrics import TIMING_METRICS
from testbench.run import execute
from testbench.runfolder import REQUIRED_METRICS, load_run
from vehicle.factory import make_vehicle

SHORT = """
name = "short_overtake"
duration = 18.0
[road]
lanes = 2
segments = [{ type = "straight", length = 900.0 }]
[ego]
lane = 0
speed_kmh = 110.0
[[targets]]
id = "TG1"
lane = 0
s0 = 45.0
speed_kmh = 90.0
"""


@pytest.fixture(scope="module")
def short_scenario(tmp_path_factory):
    path = tmp_path_factory.mktemp("sc") / "short.toml"
    path.write_text(SHORT)
    return sc_mod.load(str(path))


def _run(scenario, kind, controller, out: Path):
    vehicle = make_vehicle(kind)
    try:
        return execute(scenario, "proposed", vehicle, kind, controller, out)
    finally:
        vehicle.close()


@pytest.mark.slow
@pytest.mark.parametrize(("kind", "controller"), [("twotrack", "stanley"),
                                                  ("twotrack-fmu", "pure-pursuit")])
def test_overtakes_without_collision(short_scenario, tmp_path, kind, controller):
    outcome = _run(short_scenario, kind, controller, tmp_path / kind)
    assert outcome.status == "completed", outcome.message
    run = load_run(tmp_path / kind)
    assert set(REQUIRED_METRICS) <= set(run.info["metrics"])
    ts = run.timeseries
    assert len(ts["t"]) == 1801 and ts["t"][1] - ts["t"][0] == pytest.approx(0.01)
    assert np.max(ts["l"]) > 2.5  # a lane change to the left lane happened
    ego_end = ts["s"][-1]
    target_end = run.targets["s"][-1]
    assert ego_end > target_end + 5.0  # the ego ended ahead of the target
    m = run.info["metrics"]
    assert m["min_gap_m"] > 1.0  # speed-dependent longitudinal and 1 m lateral margins
    assert max(abs(m["lat_acc_max"]), abs(m["lat_acc_min"])) < 2.5  # a gentle overtake
    assert m["tracking_error_max_m"] < 0.5
    assert m["tracking_error_median_m"] > 0.0  # measured before each replan: not trivially 0
    assert len(run.plans) == 181  # cycles at t = 0, 0.1, ..., 18 s


@pytest.mark.slow
def test_same_seed_same_metrics(short_scenario, tmp_path):
    a = _run(short_scenario, "twotrack", "stanley", tmp_path / "a").metrics
    b = _run(short_scenario, "twotrack", "stanley", tmp_path / "b").metrics
    strip = lambda m: {k: v for k, v in m.items() if k not in TIMING_METRICS}  # noqa: E731
    assert strip(a) == strip(b)
