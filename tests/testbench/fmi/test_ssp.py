"""The SSP writer: valid SSP 1.0 (the standard's schemas, as FMPy ships them), read back as
written, with a vehicle FMU's signal mapping as the connections' linear transformations."""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

import fmpy
import pytest
from lxml import etree

from testbench.fmi import ssp
from vehicle.fmu_map import load_mapping
from vehicle.interface import InitialState

MAP = Path(__file__).parents[2] / "vehicle" / "fixtures" / "bicycle_map.toml"
SCHEMA = Path(fmpy.__file__).parent / "ssp" / "schema" / "SystemStructureDescription.xsd"


def a_system(vehicle: Path, traffic: Path) -> ssp.System:
    mapping = load_mapping(MAP)
    connections = (
        ssp.vehicle_output_connections("vehicle", "traffic", ("x", "y", "yaw", "vx"), mapping)
        + ssp.vehicle_input_connections("planner", {"steering_wheel_angle": "swa",
                                                    "accel_pedal": "accel"}, "vehicle", mapping))
    return ssp.System("testbench", (
        ssp.Component("vehicle", vehicle,
                      ssp.vehicle_initial_parameters(InitialState(1.0, 2.0, 0.1, 20.0), mapping)),
        ssp.Component("traffic", traffic, (ssp.Parameter("scenario_file", "scenario3"),
                                           ssp.Parameter("ego_width", 1.8))),
        ssp.Component("planner", Path("planner.fmu"), (ssp.Parameter("seed", 3),
                                                       ssp.Parameter("verbose", True))),
    ), connections, step_size=0.01, stop_time=12.5)


def test_the_ssd_is_valid_ssp_1_0_and_reads_back_as_written():
    system = a_system(Path("bicycle.fmu"), Path("traffic.fmu"))
    xml = ssp.ssd_xml(system)
    schema = etree.XMLSchema(etree.parse(str(SCHEMA)))
    root = etree.fromstring(xml)
    assert schema.validate(root), schema.error_log
    assert root.tag == f"{{{ssp.NS['ssd']}}}SystemStructureDescription"
    assert root.get("version") == "1.0"
    assert ssp.parse_ssd(xml, Path()) == system


def test_the_mapping_becomes_the_connections_transformations():
    system = a_system(Path("bicycle.fmu"), Path("traffic.fmu"))
    root = etree.fromstring(ssp.ssd_xml(system))
    rows = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
             c.get("endConnector")): c.find("ssc:LinearTransformation", ssp.NS)
            for c in root.iterfind(".//ssd:Connection", ssp.NS)}
    yaw = rows[("vehicle", "psi_deg", "traffic", "yaw")]
    assert float(yaw.get("factor")) == math.pi / 180.0 and float(yaw.get("offset")) == 0.0
    assert float(rows[("vehicle", "u_kmh", "traffic", "vx")].get("factor")) == 1.0 / 3.6
    assert rows[("vehicle", "pos_x", "traffic", "x")] is None  # the identity: none written
    # the road-wheel angle input: swa / steering ratio, in degrees
    steer = rows[("planner", "swa", "vehicle", "delta_deg")]
    assert float(steer.get("factor")) == pytest.approx(180.0 / math.pi / 13.0, rel=1e-15)
    assert ("planner", "accel", "vehicle", "throttle") in rows
    params = {p.name: p.value for p in system.component("vehicle").parameters}
    assert params == {"X_init": 1.0, "Y_init": 2.0, "u_init_kmh": pytest.approx(72.0),
                      "psi_init_deg": pytest.approx(0.1 * 180 / math.pi)}
    kinds = {(c.getparent().getparent().get("name"), c.get("name")): c.get("kind")
             for c in root.iterfind(".//ssd:Connector", ssp.NS)}
    assert kinds[("vehicle", "psi_deg")] == "output"
    assert kinds[("traffic", "yaw")] == "input"
    assert kinds[("traffic", "scenario_file")] == "parameter"
    types = {p.get("name"): p[0].tag.rpartition("}")[2]
             for p in root.iterfind(".//ssv:Parameter", ssp.NS)}
    assert types["scenario_file"] == "String" and types["seed"] == "Integer"
    assert types["verbose"] == "Boolean" and types["ego_width"] == "Real"


def test_the_archive_holds_the_ssd_and_every_fmu(tmp_path):
    for name in ("bicycle.fmu", "traffic.fmu", "planner.fmu"):
        (tmp_path / name).write_bytes(name.encode())
    system = a_system(tmp_path / "bicycle.fmu", tmp_path / "traffic.fmu")
    system = ssp.System(system.name, tuple(
        ssp.Component(c.name, tmp_path / c.fmu.name, c.parameters) for c in system.components),
        system.connections, system.step_size, system.stop_time)
    out = ssp.write_ssp(system, tmp_path / "out" / "system.ssp")
    with zipfile.ZipFile(out) as archive:
        assert sorted(archive.namelist()) == ["SystemStructure.ssd", "resources/bicycle.fmu",
                                              "resources/planner.fmu", "resources/traffic.fmu"]
        assert archive.read("resources/traffic.fmu") == b"traffic.fmu"
        back = ssp.parse_ssd(archive.read(ssp.SSD_FILE), tmp_path)
    assert back == system


@pytest.mark.parametrize(("change", "message"), [
    (lambda s: (s.components[0], s.components[0]), "component names must differ"),
    (lambda s: (*s.components, ssp.Component("other", Path("x/traffic.fmu"))), "FMU file"),
])
def test_an_inconsistent_system_is_refused(change, message):
    system = a_system(Path("bicycle.fmu"), Path("traffic.fmu"))
    bad = ssp.System(system.name, change(system), system.connections, 0.01, 1.0)
    with pytest.raises(ssp.SspError, match=message):
        ssp.ssd_xml(bad)


def test_an_input_fed_twice_or_an_unknown_component_is_refused():
    system = a_system(Path("bicycle.fmu"), Path("traffic.fmu"))
    twice = ssp.System(system.name, system.components,
                       (*system.connections, system.connections[0]), 0.01, 1.0)
    with pytest.raises(ssp.SspError, match="more than one connection"):
        ssp.ssd_xml(twice)
    unknown = ssp.System(system.name, system.components,
                         (ssp.Connection("nowhere", "a", "traffic", "x"),), 0.01, 1.0)
    with pytest.raises(ssp.SspError, match="no component 'nowhere'"):
        ssp.ssd_xml(unknown)
