"""The scenario file's ``[vehicle]`` table: kind or FMU, mapping, parameters; the command
line's ``--vehicle`` overrides the kind and keeps the parameters."""

import json
from pathlib import Path

import pytest

from testbench import scenario as sc_mod
from testbench.cli import main
from testbench.scenario import ScenarioError, VehicleSpec
from vehicle.factory import make_vehicle

BASE = """
duration = 1.0
[road]
lanes = 2
segments = [{ type = "straight", length = 300.0 }]
[ego]
lane = 0
speed_kmh = 80.0
"""


def load(tmp_path: Path, text: str) -> sc_mod.Scenario:
    path = tmp_path / "case.toml"
    path.write_text(BASE + text)
    return sc_mod.load(str(path))


def test_without_a_vehicle_table_the_scenario_drives_the_shipped_fmu(tmp_path):
    assert load(tmp_path, "").vehicle == VehicleSpec("twotrack-fmu", None, {})


def test_kind_and_parameters_are_read(tmp_path):
    spec = load(tmp_path, '[vehicle]\nkind = "twotrack"\nparameters = { mu = 0.6, mass = 1800 }\n'
                ).vehicle
    assert (spec.kind, spec.fmu_map, dict(spec.parameters)) == (
        "twotrack", None, {"mu": 0.6, "mass": 1800.0})


def test_fmu_and_map_paths_are_relative_to_the_scenario_file(tmp_path):
    (tmp_path / "cars").mkdir()
    (tmp_path / "cars" / "my.fmu").write_bytes(b"")
    (tmp_path / "cars" / "map.toml").write_text("")
    spec = load(tmp_path, '[vehicle]\nfmu = "cars/my.fmu"\nmap = "cars/map.toml"\n'
                'parameters = { k_front = 2.0 }\n').vehicle
    assert spec.kind == str(tmp_path / "cars" / "my.fmu")
    assert spec.fmu_map == tmp_path / "cars" / "map.toml"
    assert dict(spec.parameters) == {"k_front": 2.0}  # a user FMU's variables, checked at load


@pytest.mark.parametrize(("text", "key", "expect"), [
    ('kind = "bicycle"', "vehicle.kind", "one of twotrack, twotrack-fmu"),
    ('kind = "twotrack"\nfmu = "a.fmu"', "vehicle.fmu", "either kind or fmu"),
    ('fmu = "missing.fmu"', "vehicle.fmu", "missing.fmu is not one"),
    ('kind = "twotrack"\nmap = "m.toml"', "vehicle.map", "with fmu"),
    ("parameters = { grip = 0.8 }", "vehicle.parameters.grip", "mass, steering_ratio, mu"),
    ("parameters = { mu = 0.0 }", "vehicle.parameters.mu", "expected > 0"),
    ('parameters = { mass = "heavy" }', "vehicle.parameters.mass", "expected a number"),
    ("colour = 1", "vehicle.colour", "unknown key"),
])
def test_vehicle_table_errors_name_file_key_and_expectation(tmp_path, text, key, expect):
    with pytest.raises(ScenarioError) as info:
        load(tmp_path, "[vehicle]\n" + text + "\n")
    assert info.value.key == key and expect in info.value.expectation
    assert info.value.file == str(tmp_path / "case.toml")


def test_command_line_vehicle_overrides_the_kind_and_keeps_the_parameters():
    spec = VehicleSpec("twotrack-fmu", None, {"mu": 0.7})
    assert spec.overridden(None, None) is spec
    assert spec.overridden("twotrack", None) == VehicleSpec("twotrack", None, {"mu": 0.7})
    assert spec.overridden(None, Path("m.toml")).fmu_map == Path("m.toml")


def test_the_parameters_reach_the_vehicle_model(tmp_path):
    spec = load(tmp_path, '[vehicle]\nkind = "twotrack"\nparameters = { mu = 0.5, mass = 1700 }\n'
                ).vehicle
    model = make_vehicle(spec.kind, spec.fmu_map, dict(spec.parameters))
    assert model.params.front_tyre.mu_scale == model.params.rear_tyre.mu_scale == 0.5
    assert model.params.chassis.mass == 1700.0


@pytest.mark.slow
def test_run_drives_the_scenarios_vehicle_with_its_parameters(tmp_path):
    """``testbench run`` without ``--vehicle`` uses the table and run.json records it."""
    path = tmp_path / "case.toml"
    path.write_text(BASE + '[vehicle]\nkind = "twotrack"\nparameters = { mu = 0.5 }\n')
    assert main(["run", str(path), "--out", str(tmp_path / "run")]) == 0
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["vehicle"] == "twotrack"
    assert info["config"]["scenario"]["vehicle"] == {"kind": "twotrack", "map": None,
                                                     "parameters": {"mu": 0.5}}
