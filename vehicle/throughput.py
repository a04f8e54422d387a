"""Throughput of a vehicle model: communication steps per wall-clock second."""

from __future__ import annotations

import math
import time

from vehicle.interface import InitialState, Vehicle, VehicleInputs

_MILD = VehicleInputs(steering_wheel_angle=math.radians(10.0), accel_pedal=0.15, brake_pedal=0.0)
"""Constant mild inputs: 10 deg at the steering wheel, light throttle."""


def steps_per_second(vehicle: Vehicle, sim_seconds: float, dt: float = 0.01) -> float:
    """Reset ``vehicle`` at 25 m/s and time ``sim_seconds`` of ``dt`` steps with mild
    constant inputs; returns steps per wall second (one step = ``dt`` simulated)."""
    if not (sim_seconds > 0.0 and dt > 0.0):
        raise ValueError(f"sim_seconds {sim_seconds!r} and dt {dt!r} must both be > 0")
    n = max(1, round(sim_seconds / dt))
    vehicle.reset(InitialState(0.0, 0.0, 0.0, 25.0))
    start = time.perf_counter()
    for k in range(1, n + 1):
        vehicle.step(k * dt, _MILD)
    return n / (time.perf_counter() - start)
