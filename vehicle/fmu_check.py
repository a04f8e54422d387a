"""Check that an FMU can serve as the testbench vehicle under a signal mapping, or as its
counterpart: a driver (the testbench's planner FMU, or a user's) whose inputs are the
vehicle's outputs and whose outputs are the vehicle's inputs."""

from __future__ import annotations

from pathlib import Path

from fmpy import read_model_description

from vehicle.fmu_map import DEFAULT_MAPPING, FmuMapping

_EXPECTED = {
    # kind: (causalities, variabilities)
    "input": (("input",), ("continuous", "discrete")),
    "output": (("output",), ("continuous", "discrete")),
    "initial": (("parameter",), ("fixed", "tunable")),
}


_COUNTERPART = {"input": "output", "output": "input"}


def check_fmu(path: Path, mapping: FmuMapping | None = None,
              counterpart: bool = False) -> list[str]:
    """Human-readable problems that stop ``path`` from working as the vehicle, or with
    ``counterpart`` as the vehicle's counterpart (empty: ok).

    Checks that the file is a readable FMI 2.0 co-simulation FMU and that every mapped
    signal exists as a Real variable of the right causality and variability: for a
    counterpart, each vehicle output as an input and each vehicle input as an output (the
    initial-state parameters are the vehicle's alone).
    """
    mapping = mapping or DEFAULT_MAPPING
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as exc:  # FMPy raises zip, XML and its own errors alike
        return [f"{path}: cannot read the FMU ({type(exc).__name__}: {exc})"]
    problems: list[str] = []
    if md.fmiVersion != "2.0":
        problems.append(f"{path}: FMI version is {md.fmiVersion}; expected 2.0")
    if md.coSimulation is None:
        problems.append(f"{path}: the FMU does not support co-simulation; expected an FMI 2.0 "
                        "co-simulation FMU")  # fmt: skip
    if problems:
        return problems
    variables = {v.name: v for v in md.modelVariables}
    for vehicle_kind, signal, smap in mapping.signals():
        if counterpart and vehicle_kind == "initial":
            continue
        kind = _COUNTERPART[vehicle_kind] if counterpart else vehicle_kind
        label = f"{kind} {signal}"
        var = variables.get(smap.name)
        if var is None:
            problems.append(f"{label}: FMU variable '{smap.name}' is missing")
            continue
        causalities, variabilities = _EXPECTED[kind]
        if var.causality not in causalities:
            problems.append(f"{label}: FMU variable '{smap.name}' has causality "
                            f"'{var.causality}'; expected {' or '.join(causalities)}")  # fmt: skip
        if var.variability not in variabilities:
            problems.append(f"{label}: FMU variable '{smap.name}' has variability "
                            f"'{var.variability}'; expected "
                            f"{' or '.join(variabilities)}")  # fmt: skip
        if var.type != "Real":
            problems.append(f"{label}: FMU variable '{smap.name}' has type '{var.type}'; "
                            "expected Real")  # fmt: skip
    return problems
