"""The testbench as a system of FMUs: an SSP 1.0 system structure (typed records), its
``SystemStructure.ssd`` XML, and the ``.ssp`` archive.

Records: a :class:`System` of :class:`Component` s (an FMU, its parameter values) and
:class:`Connection` s (output to input, with an optional linear transformation). The XML
(:func:`ssd_xml`, read back by :func:`parse_ssd`) follows SSP 1.0
(``http://ssp-standard.org/SSP1/...``):

* ``ssd:SystemStructureDescription version="1.0"`` holding one ``ssd:System`` and an
  ``ssd:DefaultExperiment startTime="0.0" stopTime``; SSP 1.0 has no step size, so the fixed step is
  written as the Open Simulation Platform's annotation
  (``ssc:Annotation type="com.opensimulationplatform"`` / ``osp:FixedStepAlgorithm
  baseStepSize``), which libcosim reads;
* per component ``ssd:Component name source="resources/NAME.fmu"
  type="application/x-fmu-sharedlibrary"`` with ``ssd:Connectors`` (one ``ssd:Connector
  name kind`` with its type, ``ssc:Real`` etc., per connected variable and parameter: kind
  ``output`` for a connection's start, ``input`` for its end, ``parameter`` for a value) and
  its values inline as ``ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/
  ssv:ParameterSet version="1.0"`` (``ssv:Parameters/ssv:Parameter name`` with ``ssv:Real
  value`` etc.);
* ``ssd:Connections/ssd:Connection startElement startConnector endElement endConnector``
  with ``ssc:LinearTransformation factor offset`` inside when not the identity: the end's
  value is ``factor * start + offset``.

:func:`write_ssp` zips the XML and every component's FMU (under ``resources/``).
:func:`vehicle_output_connections`, :func:`vehicle_input_connections` and
:func:`vehicle_initial_parameters` turn a vehicle FMU's signal mapping
(:mod:`vehicle.fmu_map`: names, scales, offsets) into connections and parameter values, so
the mapping's conversions become the connections' linear transformations.
"""

from __future__ import annotations

import zipfile
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

from vehicle.fmu_map import DEFAULT_MAPPING, INPUT_NAMES, OUTPUT_NAMES, FmuMapping
from vehicle.interface import InitialState

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
SSD_FILE = "SystemStructure.ssd"
FMU_TYPE = "application/x-fmu-sharedlibrary"
OSP_ANNOTATION = "com.opensimulationplatform"

ParameterValue = float | int | bool | str


class SspError(ValueError):
    """A system structure is inconsistent, or an SSD file is not one this module reads."""


@dataclass(frozen=True)
class Parameter:
    """A parameter value of a component: FMU variable ``name``, ``value`` (its Python type
    gives the SSP type: float Real, int Integer, bool Boolean, str String)."""

    name: str
    value: ParameterValue

    @property
    def type(self) -> str:
        """The SSP type name: ``Real``, ``Integer``, ``Boolean`` or ``String``."""
        if isinstance(self.value, bool):
            return "Boolean"
        if isinstance(self.value, int):
            return "Integer"
        return "Real" if isinstance(self.value, float) else "String"


@dataclass(frozen=True)
class Component:
    """An FMU in the system: instance ``name``, the FMU file ``fmu`` (packed as
    ``resources/<file name>``) and its parameter values."""

    name: str
    fmu: Path
    parameters: tuple[Parameter, ...] = ()

    @property
    def source(self) -> str:
        """The component's ``source`` attribute: its FMU inside the archive."""
        return f"resources/{self.fmu.name}"


@dataclass(frozen=True)
class Connection:
    """Real output ``start_connector`` of component ``start_element`` to input
    ``end_connector`` of ``end_element``; the input receives ``factor * output + offset``."""

    start_element: str
    start_connector: str
    end_element: str
    end_connector: str
    factor: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class System:
    """A system of FMUs and its experiment: fixed communication step ``step_size`` [s] from
    0 to ``stop_time``."""

    name: str
    components: tuple[Component, ...]
    connections: tuple[Connection, ...]
    step_size: float
    stop_time: float

    def component(self, name: str) -> Component:
        """The component called ``name``."""
        for component in self.components:
            if component.name == name:
                return component
        raise SspError(f"system {self.name!r}: no component {name!r}")

    def validate(self) -> None:
        """Raise :class:`SspError` on a duplicate component or FMU file name, a connection to
        an unknown component, an input fed twice, or a bad experiment."""
        names = [c.name for c in self.components]
        files = [c.fmu.name for c in self.components]
        for label, values in (("component", names), ("FMU file", files)):
            twice = sorted({v for v in values if values.count(v) > 1})
            if twice:
                raise SspError(f"system {self.name!r}: {label} names must differ; "
                               f"{', '.join(twice)} appear twice")
        ends = [(c.end_element, c.end_connector) for c in self.connections]
        for c in self.connections:
            for element in (c.start_element, c.end_element):
                self.component(element)
            if ends.count((c.end_element, c.end_connector)) > 1:
                raise SspError(f"system {self.name!r}: input {c.end_element}.{c.end_connector} "
                               "has more than one connection")
        if not (self.step_size > 0.0 and self.stop_time > 0.0):
            raise SspError(f"system {self.name!r}: expected step_size > 0 and stop_time > 0, "
                           f"got {self.step_size}, {self.stop_time}")


def _q(prefix: str, name: str) -> str:
    return f"{{{NS[prefix]}}}{name}"


def _number(value: float) -> str:
    return repr(float(value))


def _text(value: ParameterValue) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return _number(value)
    return str(value)


def _connectors(system: System, component: Component) -> list[tuple[str, str, str]]:
    """(name, kind, type) of every connector of ``component``, in a stable order."""
    found: dict[str, tuple[str, str]] = {}
    for c in system.connections:
        if c.start_element == component.name:
            found.setdefault(c.start_connector, ("output", "Real"))
        if c.end_element == component.name:
            found.setdefault(c.end_connector, ("input", "Real"))
    for p in component.parameters:
        found.setdefault(p.name, ("parameter", p.type))
    return [(name, kind, kind_type) for name, (kind, kind_type) in found.items()]


def ssd_xml(system: System) -> bytes:
    """``SystemStructure.ssd`` of ``system`` (module docstring), UTF-8."""
    system.validate()
    for prefix, uri in NS.items():
        ElementTree.register_namespace(prefix, uri)
    root = ElementTree.Element(_q("ssd", "SystemStructureDescription"),
                               {"version": "1.0", "name": system.name})
    sys_el = ElementTree.SubElement(root, _q("ssd", "System"), {"name": system.name})
    elements = ElementTree.SubElement(sys_el, _q("ssd", "Elements"))
    for component in system.components:
        comp = ElementTree.SubElement(elements, _q("ssd", "Component"), {
            "name": component.name, "source": component.source, "type": FMU_TYPE})
        connectors = ElementTree.SubElement(comp, _q("ssd", "Connectors"))
        for name, kind, kind_type in _connectors(system, component):
            connector = ElementTree.SubElement(connectors, _q("ssd", "Connector"),
                                               {"name": name, "kind": kind})
            ElementTree.SubElement(connector, _q("ssc", kind_type))
        if component.parameters:
            bindings = ElementTree.SubElement(comp, _q("ssd", "ParameterBindings"))
            binding = ElementTree.SubElement(bindings, _q("ssd", "ParameterBinding"))
            values = ElementTree.SubElement(binding, _q("ssd", "ParameterValues"))
            pset = ElementTree.SubElement(values, _q("ssv", "ParameterSet"),
                                          {"version": "1.0", "name": component.name})
            params = ElementTree.SubElement(pset, _q("ssv", "Parameters"))
            for p in component.parameters:
                param = ElementTree.SubElement(params, _q("ssv", "Parameter"), {"name": p.name})
                ElementTree.SubElement(param, _q("ssv", p.type), {"value": _text(p.value)})
    if system.connections:
        connections = ElementTree.SubElement(sys_el, _q("ssd", "Connections"))
        for c in system.connections:
            conn = ElementTree.SubElement(connections, _q("ssd", "Connection"), {
                "startElement": c.start_element, "startConnector": c.start_connector,
                "endElement": c.end_element, "endConnector": c.end_connector})
            if (c.factor, c.offset) != (1.0, 0.0):
                ElementTree.SubElement(conn, _q("ssc", "LinearTransformation"), {
                    "factor": _number(c.factor), "offset": _number(c.offset)})
    experiment = ElementTree.SubElement(root, _q("ssd", "DefaultExperiment"), {
        "startTime": "0.0", "stopTime": _number(system.stop_time)})
    annotations = ElementTree.SubElement(experiment, _q("ssd", "Annotations"))
    annotation = ElementTree.SubElement(annotations, _q("ssc", "Annotation"),
                                        {"type": OSP_ANNOTATION})
    algorithm = ElementTree.SubElement(annotation, _q("osp", "Algorithm"))
    ElementTree.SubElement(algorithm, _q("osp", "FixedStepAlgorithm"),
                           {"baseStepSize": _number(system.step_size)})
    ElementTree.indent(root)
    return ElementTree.tostring(root, encoding="UTF-8", xml_declaration=True)


def _parameter(element: ElementTree.Element) -> Parameter:
    name = element.get("name", "")
    for kind_type, convert in (("Real", float), ("Integer", int),
                               ("Boolean", lambda v: v in ("true", "1")), ("String", str)):
        typed = element.find(f"ssv:{kind_type}", NS)
        if typed is not None:
            return Parameter(name, convert(typed.get("value", "")))
    raise SspError(f"parameter {name!r}: expected an ssv:Real, Integer, Boolean or String value")


def parse_ssd(data: bytes, resources: Path) -> System:
    """The :class:`System` of a ``SystemStructure.ssd`` written by :func:`ssd_xml`; each
    component's ``fmu`` is the file of its ``source``'s name in the folder ``resources``
    (where the archive's ``resources/`` was unpacked, or where the FMUs are)."""
    root = ElementTree.fromstring(data)
    sys_el = root.find("ssd:System", NS)
    experiment = root.find("ssd:DefaultExperiment", NS)
    step = root.find(".//osp:FixedStepAlgorithm", NS)
    if sys_el is None or experiment is None or step is None:
        raise SspError("expected ssd:System and ssd:DefaultExperiment with an "
                       "osp:FixedStepAlgorithm annotation")
    components = []
    for comp in sys_el.findall("ssd:Elements/ssd:Component", NS):
        source = comp.get("source", "")
        components.append(Component(comp.get("name", ""), resources / Path(source).name, tuple(
            _parameter(p) for p in comp.findall(
                "ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/"
                "ssv:ParameterSet/ssv:Parameters/ssv:Parameter", NS))))
    connections = []
    for conn in sys_el.findall("ssd:Connections/ssd:Connection", NS):
        linear = conn.find("ssc:LinearTransformation", NS)
        factor = float(linear.get("factor", "1.0")) if linear is not None else 1.0
        offset = float(linear.get("offset", "0.0")) if linear is not None else 0.0
        connections.append(Connection(conn.get("startElement", ""),
                                      conn.get("startConnector", ""),
                                      conn.get("endElement", ""), conn.get("endConnector", ""),
                                      factor, offset))
    return System(sys_el.get("name", ""), tuple(components), tuple(connections),
                  step_size=float(step.get("baseStepSize", "nan")),
                  stop_time=float(experiment.get("stopTime", "nan")))


def write_ssp(system: System, out_path: Path) -> Path:
    """The ``.ssp`` archive of ``system`` at ``out_path``: ``SystemStructure.ssd`` and every
    component's FMU as ``resources/<file name>``."""
    xml = ssd_xml(system)
    for component in system.components:
        if not component.fmu.is_file():
            raise SspError(f"component {component.name!r}: FMU {component.fmu} not found")
    out_path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out_path, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr(SSD_FILE, xml)
        for component in system.components:
            archive.write(component.fmu, component.source)
    return out_path


def vehicle_output_connections(vehicle: str, to: str, signals: Iterable[str],
                               mapping: FmuMapping | None = None,
                               names: Mapping[str, str] | None = None) -> tuple[Connection, ...]:
    """Connections from the vehicle component ``vehicle`` to component ``to`` for each
    vehicle output of ``signals`` (names of :data:`vehicle.fmu_map.OUTPUT_NAMES`): from the
    FMU variable the mapping names, converted as the mapping says (``testbench value =
    scale * FMU value + offset``), to ``to``'s input ``names[signal]`` (default: the
    signal's own name). ``mapping`` None: the shipped FMU's."""
    m = mapping or DEFAULT_MAPPING
    by_name = dict(zip(OUTPUT_NAMES, m.outputs, strict=True))
    names = names or {}
    return tuple(Connection(vehicle, by_name[s].name, to, names.get(s, s),
                            by_name[s].scale, by_name[s].offset) for s in signals)


def vehicle_input_connections(source: str, outputs: Mapping[str, str], vehicle: str,
                              mapping: FmuMapping | None = None) -> tuple[Connection, ...]:
    """Connections into the vehicle component ``vehicle`` from component ``source``, whose
    output ``outputs[signal]`` carries each vehicle input ``signal`` (of
    :data:`vehicle.fmu_map.INPUT_NAMES`), converted as the mapping says (``FMU value =
    scale * testbench value + offset``; a road-wheel angle input receives the steering-wheel
    angle divided by the mapping's ``steering_ratio`` first)."""
    m = mapping or DEFAULT_MAPPING
    found = []
    for signal, target in zip(INPUT_NAMES, m.inputs, strict=True):
        if signal not in outputs:
            continue
        ratio = m.road_wheel_ratio if signal == "steering_wheel_angle" else None
        factor = target.scale / ratio if ratio is not None else target.scale
        found.append(Connection(source, outputs[signal], vehicle, target.name, factor,
                                target.offset))
    return tuple(found)


def vehicle_initial_parameters(initial: InitialState,
                               mapping: FmuMapping | None = None) -> tuple[Parameter, ...]:
    """The vehicle FMU's initial-state parameter values for ``initial`` (``FMU value = scale
    * testbench value + offset``)."""
    m = mapping or DEFAULT_MAPPING
    values = (initial.x0, initial.y0, initial.yaw0, initial.vx0)
    return tuple(Parameter(s.name, s.apply(v)) for s, v in zip(m.initial, values, strict=True))
