"""The vehicle protocol's input check: the quick acceptance agrees with the full check."""

import math

import numpy as np

from vehicle.interface import VehicleInputError, VehicleInputs


def _full_check(inputs: VehicleInputs, limit: float) -> str | None:
    """Reference: every signal tested one by one, as the module documents; the message of
    the first failure, or None."""
    for name in ("steering_wheel_angle", "accel_pedal", "brake_pedal"):
        value = getattr(inputs, name)
        if not math.isfinite(value):
            return f"input {name} is {value!r}; expected a finite number"
    if abs(inputs.steering_wheel_angle) > limit:
        return (f"input steering_wheel_angle is {inputs.steering_wheel_angle:.4g} rad; "
                f"expected |value| <= {limit:.4g} rad")
    for name in ("accel_pedal", "brake_pedal"):
        value = getattr(inputs, name)
        if not 0.0 <= value <= 1.0:
            return f"input {name} is {value!r}; expected 0 <= value <= 1"
    return None


def _verdict(inputs: VehicleInputs, limit: float) -> str | None:
    try:
        inputs.validate(limit)
    except VehicleInputError as exc:
        return str(exc)
    return None


def test_validate_agrees_with_the_signal_by_signal_check():
    rng = np.random.default_rng(3)
    specials = [math.nan, math.inf, -math.inf, 0.0, -0.0, 1.0, -1.0, 1.0 + 1e-16, 4 * math.pi]
    outcomes = set()
    for _ in range(20000):
        values = [float(v) for v in rng.uniform(-0.3, 1.3, 3) * rng.choice([1.0, 20.0], 3)]
        for i in np.flatnonzero(rng.random(3) < 0.15):
            values[i] = specials[rng.integers(len(specials))]
        limit = float(rng.choice([4.0 * math.pi, 1.0, math.inf]))
        inputs = VehicleInputs(*values)
        expected = _full_check(inputs, limit)
        assert _verdict(inputs, limit) == expected
        outcomes.add(expected.split(";")[0].split(" is ")[0] if expected else None)
    assert {None, "input steering_wheel_angle", "input accel_pedal",
            "input brake_pedal"} <= outcomes
