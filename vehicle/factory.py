"""Make a vehicle by kind: the Python two-track model, the project's FMU, or any FMU file."""

from __future__ import annotations

from pathlib import Path

from vehicle.fmu_adapter import FmuVehicle
from vehicle.fmu_map import load_mapping
from vehicle.interface import Vehicle
from vehicle.params import BMW5, with_tunables
from vehicle.twotrack import TwoTrackVehicle

KINDS = ("twotrack", "twotrack-fmu")


def make_vehicle(
    kind: str,
    fmu_map: Path | None = None,
    parameters: dict[str, float] | None = None,
) -> Vehicle:
    """``kind`` is ``"twotrack"`` (Python model), ``"twotrack-fmu"`` (the project's FMU,
    built on first use) or a path to a ``.fmu`` file.

    ``parameters``: for ``twotrack`` and ``twotrack-fmu`` the tunables ``mass``,
    ``steering_ratio``, ``mu``; for a user FMU, FMU variable names. ``fmu_map`` (a TOML
    mapping file, see :mod:`vehicle.fmu_map`) applies to FMUs only.
    """
    if kind == "twotrack":
        if fmu_map is not None:
            raise ValueError("--fmu-map applies to FMU vehicles; kind 'twotrack' is the Python "
                             "model")  # fmt: skip
        return TwoTrackVehicle(with_tunables(BMW5, parameters or {}))
    mapping = load_mapping(fmu_map) if fmu_map is not None else None
    if kind == "twotrack-fmu":
        from fmus.build import default_fmu_path

        if parameters:
            with_tunables(BMW5, parameters)  # same names and checks as the Python model
        return FmuVehicle(default_fmu_path(), mapping, parameters)
    path = Path(kind)
    if path.suffix.lower() != ".fmu":
        raise ValueError(f"unknown vehicle kind {kind!r}; expected one of {', '.join(KINDS)} or "
                         "a path to a .fmu file")  # fmt: skip
    if not path.is_file():
        raise ValueError(f"vehicle FMU {path} does not exist; expected a path to a .fmu file")
    return FmuVehicle(path, mapping, parameters)
