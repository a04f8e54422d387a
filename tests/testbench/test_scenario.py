"""Scenario files: the shipped ones parse, every validation error names file, key and
expectation."""

from pathlib import Path

import pytest

from testbench import scenario as sc_mod
from testbench.scenario import KMH, ScenarioError

BASE = """
duration = 20.0
[road]
lanes = 2
segments = [{ type = "straight", length = 800.0 }]
[ego]
lane = 0
speed_kmh = 108.0
[[targets]]
id = "TG1"
lane = 0
s0 = 40.0
speed_kmh = 90.0
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "case.toml"
    path.write_text(text)
    return path


def test_shipped_scenarios_have_the_paper_values():
    s1, s2, s3 = (sc_mod.load(n) for n in ("scenario1", "scenario2", "scenario3"))
    assert (s1.duration, s1.ego.set_speed, s1.targets[0].speed) == (75.0, 110 * KMH, 90 * KMH)
    assert (s2.duration, s2.ego.set_speed, s2.targets[0].speed) == (45.0, 100 * KMH, 80 * KMH)
    assert min(seg.k0 for seg in s2.segments) == pytest.approx(-1 / 500)
    assert s3.n_lanes == 3 and s3.ego.lane == 1 and len(s3.targets) == 4
    assert all(t.speed == pytest.approx(50 * KMH) for t in s3.targets)
    assert s1.rates == sc_mod.Rates(10.0, 100.0, 1000.0)
    assert set(sc_mod.shipped()) >= {"scenario1", "scenario2", "scenario3"}


def test_minimal_file_gets_defaults(tmp_path):
    sc = sc_mod.load(str(write(tmp_path, BASE)))
    assert sc.name == "case" and sc.seed == 0 and sc.lane_width == 3.5
    assert sc.targets[0].length == 4.9 and sc.targets[0].width == 1.9
    assert sc.ego.start_speed == pytest.approx(30.0)


@pytest.mark.parametrize(("text", "key", "expect"), [
    ("colour = 'red'\n" + BASE, "colour", "unknown key"),
    (BASE.replace("speed_kmh = 90.0", "speed_kmh = 'fast'"), "targets[0].speed_kmh",
     "expected a number"),
    (BASE.replace("speed_kmh = 90.0", "speed_kmh = -5.0"), "targets[0].speed_kmh",
     "[0, 250] km/h"),
    (BASE.replace("lane = 0\ns0 = 40.0", "lane = 4\ns0 = 40.0"), "targets[0].lane",
     "lane index 0..1"),
    (BASE.replace("s0 = 40.0", "s0 = 2.0"), "targets[0].s0", "overlap"),
    (BASE.replace("duration = 20.0", ""), "duration", "required"),
    (BASE.replace('type = "straight"', 'type = "spiral"'), "road.segments[0].type",
     "straight, arc, clothoid"),
    (BASE + "[rates]\ncontroller_hz = 95.0\n", "rates.controller_hz", "integer multiple"),
    (BASE + "[controller.stanley]\ngian = 2.0\n", "controller.stanley.gian", "unknown key"),
    (BASE + "[controller]\nsteering_ratio = 'x'\n", "controller.steering_ratio",
     "expected float"),
    (BASE + "[planner.proposed.mpc]\nhorizn = 3\n", "planner.proposed.mpc.horizn",
     "unknown key"),
    (BASE + "[[targets.lane_changes]]\nto_lane = 1\n", "targets[0].lane_changes[0].at_time",
     "exactly one trigger"),
])
def test_validation_errors_name_file_key_and_expectation(tmp_path, text, key, expect):
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        sc_mod.load(str(path))
    err = info.value
    assert err.file == str(path) and err.key == key
    assert expect in err.expectation
    assert str(err).startswith(f"{path}: {key}: ")


def test_overrides_are_applied_with_replace(tmp_path):
    sc = sc_mod.load(str(write(tmp_path, BASE + "[controller.stanley]\ngain = 2\n"
                                           "[planner.proposed.mpc]\nw_l = 5.0\n")))
    assert sc.controller.stanley.gain == 2.0
    from planner.config import ProposedConfig

    assert sc.planner_config("proposed", ProposedConfig()).mpc.w_l == 5.0


def test_unknown_scenario_name_is_an_error():
    with pytest.raises(ScenarioError, match="shipped name"):
        sc_mod.load("scenario9")
