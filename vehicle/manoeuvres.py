"""Open-loop test manoeuvres (ISO 7401 step steer, ISO 4138 steady-state circle, straight and
in-turn braking, full throttle) for any Vehicle, and the braking yardsticks (MFDD, the ideal
deceleration); used by the tests and handy for characterising a user FMU."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from vehicle.interface import InitialState, Vehicle, VehicleInputs, VehicleOutputs
from vehicle.params import GRAVITY, VehicleParams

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


Probe = Callable[[], Sequence[float]]
"""Extra signals sampled after every step (e.g. the Python model's wheel slips)."""


def _record(
    vehicle: Vehicle, v0: float, duration: float,
    inputs: Callable[[float, VehicleOutputs], VehicleInputs], probe: Probe | None,
    stop_speed: float = -math.inf,
) -> dict[str, np.ndarray]:  # fmt: skip
    """Run from ``v0`` straight ahead for ``duration`` [s] (or until vx < ``stop_speed``),
    with ``inputs(t, outputs before the step)``: arrays t, x, y, yaw, vx, vy, yaw_rate, ax,
    ay per 10 ms step, and ``probe`` (one row per step) when given."""
    o = vehicle.reset(InitialState(0.0, 0.0, 0.0, v0))
    rows, extra = [], []
    for k in range(1, round(duration / DT) + 1):
        t = k * DT
        o = vehicle.step(t, inputs(t, o))
        rows.append((t, o.x, o.y, o.yaw, o.vx, o.vy, o.yaw_rate, o.ax, o.ay))
        if probe is not None:
            extra.append(tuple(probe()))
        if o.vx < stop_speed:
            break
    a = np.array(rows)
    keys = ("t", "x", "y", "yaw", "vx", "vy", "yaw_rate", "ax", "ay")
    out = {k: a[:, i] for i, k in enumerate(keys)}
    if probe is not None:
        out["probe"] = np.array(extra)
    return out


def straight_brake(
    vehicle: Vehicle, v0: float, pedal: float = 1.0, probe: Probe | None = None
) -> dict[str, np.ndarray]:
    """Brake with ``pedal`` from ``v0`` [m/s] in a straight line until vx < 0.5 m/s (at most
    20 s); arrays as :func:`_record`."""
    return _record(vehicle, v0, 20.0, lambda _t, _o: VehicleInputs(0.0, 0.0, pedal), probe, 0.5)


def full_throttle(
    vehicle: Vehicle, v0: float, duration: float, probe: Probe | None = None
) -> dict[str, np.ndarray]:
    """Full throttle from ``v0`` [m/s] straight ahead for ``duration`` [s]."""
    return _record(vehicle, v0, duration, lambda _t, _o: VehicleInputs(0.0, 1.0, 0.0), probe)


def brake_in_turn(
    vehicle: Vehicle, v0: float, swa: float, settle: float = 4.0, pedal: float = 1.0,
    probe: Probe | None = None,
) -> dict[str, np.ndarray]:  # fmt: skip
    """ISO 7975-style braking in a turn: hold the steering-wheel angle ``swa`` [rad] and
    the speed ``v0`` [m/s] (proportional throttle, as :func:`steady_turn`) for ``settle``
    [s], then brake with ``pedal``, steering held, until vx < 1 m/s (at most 15 s more).
    Arrays as :func:`_record`; the braking starts after t = ``settle``."""

    def inputs(t: float, o: VehicleOutputs) -> VehicleInputs:
        if t <= settle + 1e-9:
            return VehicleInputs(swa, min(1.0, max(0.0, 0.1 + 0.5 * (v0 - o.vx))), 0.0)
        return VehicleInputs(swa, 0.0, pedal)

    return _record(vehicle, v0, settle + 15.0, inputs, probe, 1.0)


def mean_fully_developed_deceleration(run: dict[str, np.ndarray], v0: float) -> float:
    """MFDD of a stop from ``v0`` (UN ECE R13-H): (vb^2 - ve^2) / (2 (se - sb)) between
    vb = 0.8 v0 and ve = 0.1 v0, with the distances s interpolated at those speeds [m/s^2]."""
    vb, ve = 0.8 * v0, 0.1 * v0
    v, x = run["vx"], run["x"]
    if not (v[0] > vb and v[-1] < ve):
        raise ValueError(f"the run goes from {v[0]:.2f} to {v[-1]:.2f} m/s; expected it to "
                         f"cross {vb:.2f} and {ve:.2f} m/s")  # fmt: skip
    sb, se = np.interp([-vb, -ve], -v, x)  # vx falls monotonically in a stop
    return float((vb**2 - ve**2) / (2.0 * (se - sb)))


def ideal_braking_deceleration(p: VehicleParams) -> float:
    """The deceleration [m/s^2] with every wheel at its tyre's longitudinal peak or, where
    lower, at its full-pedal brake torque: the yardstick of an ABS. Quasi-static load
    transfer m h a / L, peak D = mu (p_dx1 + p_dx2 dfz) Fz per tyre; no road loads."""
    c, br = p.chassis, p.brakes
    axles = (
        (p.front_tyre, p.nominal_load_front(), 0.5 * br.max_torque * br.front_share, -1.0),
        (p.rear_tyre, p.nominal_load_rear(), 0.5 * br.max_torque * (1.0 - br.front_share), 1.0),
    )
    decel = GRAVITY
    for _ in range(100):  # fixed point: a contraction, the load transfer share is < 0.2
        transfer = 0.5 * c.mass * c.cog_height * decel / c.wheelbase
        force = 0.0
        for tyre, fz0, brake_torque, sign in axles:
            fz = fz0 - sign * transfer
            peak = tyre.mu_scale * (tyre.p_dx1 + tyre.p_dx2 * (fz - fz0) / fz0) * fz
            force += 2.0 * min(peak, brake_torque / p.wheel.radius)
        decel = force / c.mass
    return decel
