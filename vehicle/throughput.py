"""Throughput of a vehicle model: communication steps per wall-clock second."""

from __future__ import annotations

import math
import statistics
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


def interleaved_medians(
    vehicles: dict[str, Vehicle], sim_seconds: float, repeats: int, dt: float = 0.01
) -> tuple[dict[str, float], dict[str, float]]:
    """Time each vehicle ``repeats`` times in turn (one warm-up run each first, which also
    compiles a Numba model), so that a noisy machine slows all alike. Returns the median
    steps per second of each, and the median per-round ratio of each to the first one."""
    if repeats < 1:
        raise ValueError(f"repeats is {repeats!r}; expected >= 1")
    names = list(vehicles)
    for vehicle in vehicles.values():
        steps_per_second(vehicle, min(sim_seconds, 0.5), dt)
    rates: dict[str, list[float]] = {name: [] for name in names}
    for _ in range(repeats):
        for name in names:
            rates[name].append(steps_per_second(vehicles[name], sim_seconds, dt))
    first = rates[names[0]]
    medians = {name: statistics.median(r) for name, r in rates.items()}
    ratios = {name: statistics.median(a / b for a, b in zip(r, first, strict=True))
              for name, r in rates.items()}  # fmt: skip
    return medians, ratios
