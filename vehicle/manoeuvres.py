"""Open-loop test manoeuvres (ISO 7401 step steer, ISO 4138 steady-state circle) for any
Vehicle; used by the tests and handy for characterising a user FMU."""

from __future__ import annotations

import math

import numpy as np

from vehicle.interface import InitialState, Vehicle, VehicleInputs

DT = 0.01
"""Communication step of the manoeuvres [s]."""


def step_steer(
    vehicle: Vehicle,
    v0: float,
    swa_final: float,
    duration: float = 4.0,
    rate: float = math.radians(400.0),
) -> dict[str, np.ndarray]:
    """ISO 7401-style step steer from ``v0`` [m/s]: a steering-wheel ramp at ``rate``
    [rad/s] from t = 0.5 s to ``swa_final`` [rad], light constant throttle (0.12) that
    roughly holds the speed. Returns arrays t, swa, yaw_rate, ay, rwa (road-wheel angle),
    vx, vy, ax per 10 ms step."""
    vehicle.reset(InitialState(0.0, 0.0, 0.0, v0))
    rows = []
    n = round(duration / DT)
    for k in range(1, n + 1):
        t = k * DT
        swa = math.copysign(min(abs(swa_final), max(0.0, t - 0.5) * rate), swa_final)
        o = vehicle.step(t, VehicleInputs(swa, 0.12, 0.0))
        rows.append((t, swa, o.yaw_rate, o.ay, o.road_wheel_angle, o.vx, o.vy, o.ax))
    a = np.array(rows)
    keys = ("t", "swa", "yaw_rate", "ay", "rwa", "vx", "vy", "ax")
    return {k: a[:, i] for i, k in enumerate(keys)}


def steady_turn(
    vehicle: Vehicle, speed: float, swa: float, duration: float = 8.0
) -> tuple[float, float, float, float]:
    """ISO 4138-style steady state: hold the steering-wheel angle ``swa`` [rad] and the
    speed ``speed`` [m/s] (proportional throttle) for ``duration`` [s]; returns the means of
    (vx, yaw_rate, ay, road_wheel_angle) over the last second."""
    vehicle.reset(InitialState(0.0, 0.0, 0.0, speed))
    vx = speed
    acc: list[tuple[float, float, float, float]] = []
    n = round(duration / DT)
    for k in range(1, n + 1):
        throttle = min(1.0, max(0.0, 0.1 + 0.5 * (speed - vx)))
        o = vehicle.step(k * DT, VehicleInputs(swa, throttle, 0.0))
        vx = o.vx
        if k * DT > duration - 1.0:
            acc.append((o.vx, o.yaw_rate, o.ay, o.road_wheel_angle))
    vx_m, r_m, ay_m, rwa_m = (float(x) for x in np.mean(np.array(acc), axis=0))
    return vx_m, r_m, ay_m, rwa_m
