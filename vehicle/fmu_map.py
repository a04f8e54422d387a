"""Mapping between the testbench's vehicle signals and the variables of an FMU.

A mapping file is TOML. Each signal maps to an FMU variable ``name`` with a linear
conversion:

* inputs and initial-state parameters: ``value_fmu = scale * value_testbench + offset``
* outputs: ``value_testbench = scale * value_fmu + offset``

so ``scale = 57.29577951308232`` converts radians to an FMU in degrees on an input, and
``scale = 0.017453292519943295`` converts an FMU output in degrees back to radians. A signal
may be a table ``{ name = "...", scale = 1.0, offset = 0.0 }`` or just the name string.

Example::

    [inputs]
    steering_wheel_angle = { name = "delta_sw_deg", scale = 57.29577951308232 }
    # or drive the road-wheel angle instead (value_testbench = swa / steering_ratio):
    # road_wheel_angle = { name = "delta_deg", scale = 57.29577951308232, steering_ratio = 13.0 }
    accel_pedal = "throttle"
    brake_pedal = "brake"

    [outputs]   # all nine of x, y, yaw, vx, vy, yaw_rate, ax, ay, road_wheel_angle
    vx = { name = "v_kmh", scale = 0.2777777777777778 }
    ...

    [initial]   # x0, y0, yaw0, vx0 (FMU parameters)
    vx0 = { name = "v0_kmh", scale = 3.6 }
    ...

    [geometry]  # optional; any of the VehicleGeometry fields, the rest from the BMW 5 set
    length = 4.5
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields, replace
from pathlib import Path

from vehicle.interface import VehicleGeometry
from vehicle.params import BMW5

INPUT_NAMES = ("steering_wheel_angle", "accel_pedal", "brake_pedal")
OUTPUT_NAMES = ("x", "y", "yaw", "vx", "vy", "yaw_rate", "ax", "ay", "road_wheel_angle")
INITIAL_NAMES = ("x0", "y0", "yaw0", "vx0")


class VehicleConfigError(ValueError):
    """A mapping file (or mapping) is invalid; the message names file, key and expectation."""


@dataclass(frozen=True)
class SignalMap:
    """One testbench signal mapped to the FMU variable ``name`` (linear conversion)."""

    name: str
    scale: float = 1.0
    offset: float = 0.0

    def apply(self, value: float) -> float:
        """``scale * value + offset`` (direction as documented in the module docstring)."""
        return self.scale * value + self.offset


@dataclass(frozen=True)
class FmuMapping:
    """Signal mapping of an FMU: ``inputs`` in :data:`INPUT_NAMES` order, ``outputs`` in
    :data:`OUTPUT_NAMES` order, ``initial`` in :data:`INITIAL_NAMES` order.

    When ``road_wheel_ratio`` is set, the first input is the FMU's road-wheel angle and
    receives ``steering_wheel_angle / road_wheel_ratio`` (before its scale and offset).
    ``geometry`` overrides the footprint (None: the BMW 5 footprint).
    """

    inputs: tuple[SignalMap, SignalMap, SignalMap]
    outputs: tuple[SignalMap, ...]
    initial: tuple[SignalMap, SignalMap, SignalMap, SignalMap]
    road_wheel_ratio: float | None = None
    geometry: VehicleGeometry | None = None
    source: str = "<default>"

    def __post_init__(self) -> None:
        if len(self.outputs) != len(OUTPUT_NAMES):
            raise VehicleConfigError(
                f"{self.source}: {len(self.outputs)} outputs mapped; expected "
                f"{len(OUTPUT_NAMES)} ({', '.join(OUTPUT_NAMES)})"
            )

    def signals(self) -> list[tuple[str, str, SignalMap]]:
        """``(kind, testbench name, map)`` for every mapped signal; kind is ``input``,
        ``output`` or ``initial``. The steering input is named ``road_wheel_angle`` when
        the FMU takes the road-wheel angle."""
        first = "road_wheel_angle" if self.road_wheel_ratio is not None else INPUT_NAMES[0]
        names = (first, *INPUT_NAMES[1:])
        return (
            [("input", n, s) for n, s in zip(names, self.inputs, strict=True)]
            + [("output", n, s) for n, s in zip(OUTPUT_NAMES, self.outputs, strict=True)]
            + [("initial", n, s) for n, s in zip(INITIAL_NAMES, self.initial, strict=True)]
        )


DEFAULT_MAPPING = FmuMapping(
    inputs=(SignalMap("steering_wheel_angle"), SignalMap("accel_pedal"),
            SignalMap("brake_pedal")),
    outputs=tuple(SignalMap(n) for n in OUTPUT_NAMES),
    initial=(SignalMap("x0"), SignalMap("y0"), SignalMap("yaw0"), SignalMap("vx0")),
)  # fmt: skip
"""Identity mapping: the FMU uses the testbench names and SI units (the project's FMU)."""


def _number(source: str, key: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise VehicleConfigError(f"{source}: key {key} is {value!r}; expected a finite number")
    return float(value)


def _signal(source: str, key: str, value: object, extra: tuple[str, ...] = ()) -> SignalMap:
    if isinstance(value, str):
        value = {"name": value}
    if not isinstance(value, dict):
        raise VehicleConfigError(
            f"{source}: key {key} is {value!r}; expected a variable name or a table "
            "{ name = ..., scale = ..., offset = ... }"
        )
    unknown = sorted(set(value) - {"name", "scale", "offset", *extra})
    if unknown:
        raise VehicleConfigError(
            f"{source}: key {key} has unknown entries {unknown}; expected name, scale, offset"
        )
    name = value.get("name")
    if not isinstance(name, str) or not name:
        raise VehicleConfigError(f"{source}: key {key}.name is {name!r}; expected a non-empty "
                                 "FMU variable name")  # fmt: skip
    scale = _number(source, f"{key}.scale", value.get("scale", 1.0))
    if scale == 0.0:
        raise VehicleConfigError(f"{source}: key {key}.scale is 0; expected a non-zero factor")
    return SignalMap(name, scale, _number(source, f"{key}.offset", value.get("offset", 0.0)))


def _table(source: str, data: dict, key: str, required: bool = True) -> dict:
    value = data.get(key, None if required else {})
    if not isinstance(value, dict):
        raise VehicleConfigError(f"{source}: key [{key}] is {value!r}; expected a table")
    return value


def _require(source: str, table: dict, section: str, names: tuple[str, ...]) -> None:
    missing = [n for n in names if n not in table]
    if missing:
        raise VehicleConfigError(
            f"{source}: missing key(s) {', '.join(f'{section}.{n}' for n in missing)}; "
            f"expected all of {', '.join(names)}"
        )
    unknown = sorted(set(table) - set(names))
    if unknown:
        raise VehicleConfigError(
            f"{source}: unknown key(s) {', '.join(f'{section}.{n}' for n in unknown)}; "
            f"expected only {', '.join(names)}"
        )


def mapping_from_dict(data: dict, source: str = "<mapping>") -> FmuMapping:
    """Build a mapping from parsed TOML ``data``; ``source`` names the file in errors."""
    unknown = sorted(set(data) - {"inputs", "outputs", "initial", "geometry"})
    if unknown:
        raise VehicleConfigError(f"{source}: unknown section(s) {unknown}; expected inputs, "
                                 "outputs, initial, geometry")  # fmt: skip
    inputs = _table(source, data, "inputs")
    has_swa = "steering_wheel_angle" in inputs
    has_rwa = "road_wheel_angle" in inputs
    if has_swa == has_rwa:
        raise VehicleConfigError(
            f"{source}: key inputs must hold exactly one of steering_wheel_angle or "
            f"road_wheel_angle; found {'both' if has_swa else 'neither'}"
        )
    ratio: float | None = None
    if has_rwa:
        entry = inputs["road_wheel_angle"]
        raw = entry.get("steering_ratio") if isinstance(entry, dict) else None
        if raw is None:
            raise VehicleConfigError(f"{source}: key inputs.road_wheel_angle.steering_ratio is "
                                     "missing; expected the steering ratio (> 0)")  # fmt: skip
        ratio = _number(source, "inputs.road_wheel_angle.steering_ratio", raw)
        if ratio <= 0.0:
            raise VehicleConfigError(f"{source}: key inputs.road_wheel_angle.steering_ratio is "
                                     f"{ratio!r}; expected > 0")  # fmt: skip
    steer_key = "road_wheel_angle" if has_rwa else "steering_wheel_angle"
    _require(source, inputs, "inputs", (steer_key, *INPUT_NAMES[1:]))
    steer = _signal(source, f"inputs.{steer_key}", inputs[steer_key], ("steering_ratio",))
    accel = _signal(source, "inputs.accel_pedal", inputs["accel_pedal"])
    brake = _signal(source, "inputs.brake_pedal", inputs["brake_pedal"])

    outputs = _table(source, data, "outputs")
    _require(source, outputs, "outputs", OUTPUT_NAMES)
    initial = _table(source, data, "initial")
    _require(source, initial, "initial", INITIAL_NAMES)
    x0, y0, yaw0, vx0 = (_signal(source, f"initial.{n}", initial[n]) for n in INITIAL_NAMES)

    geometry = None
    geo = _table(source, data, "geometry", required=False)
    if geo:
        allowed = tuple(f.name for f in fields(VehicleGeometry))
        unknown = sorted(set(geo) - set(allowed))
        if unknown:
            raise VehicleConfigError(f"{source}: unknown key(s) geometry.{unknown}; expected "
                                     f"some of {', '.join(allowed)}")  # fmt: skip
        values = {k: _number(source, f"geometry.{k}", v) for k, v in geo.items()}
        for k, v in values.items():
            if v <= 0.0:
                raise VehicleConfigError(f"{source}: key geometry.{k} is {v!r}; expected > 0")
        geometry = replace(BMW5.geometry(), **values)

    return FmuMapping(
        inputs=(steer, accel, brake),
        outputs=tuple(_signal(source, f"outputs.{n}", outputs[n]) for n in OUTPUT_NAMES),
        initial=(x0, y0, yaw0, vx0),
        road_wheel_ratio=ratio,
        geometry=geometry,
        source=source,
    )


def load_mapping(path: Path) -> FmuMapping:
    """Read a TOML mapping file; errors are :class:`VehicleConfigError` naming the file."""
    try:
        with Path(path).open("rb") as fh:
            data = tomllib.load(fh)
    except OSError as exc:
        raise VehicleConfigError(f"{path}: cannot read the mapping file ({exc.strerror})") from exc
    except tomllib.TOMLDecodeError as exc:
        raise VehicleConfigError(f"{path}: not valid TOML ({exc})") from exc
    return mapping_from_dict(data, str(path))
