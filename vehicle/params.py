"""BMW 5 Series (G30-like) parameter set for the two-track model.

One frozen record (:class:`VehicleParams`) with nested records per subsystem. Every value
carries its source or a one-line justification. The chassis data (mass, yaw inertia, axle
positions, axle cornering stiffness, steering ratio) are the IPG CarMaker single-track
"BMW5" set published in an open thesis, which is the calibrated set the paper's CarMaker
runs used; production-car data (BMW G30 technical data) fill in the rest.

The same numbers feed the C model of the FMU: :mod:`fmus.build` writes them into a generated
C header from :func:`flat_parameters`, so Python and C never hold two copies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, is_dataclass, replace

from vehicle.interface import VehicleGeometry

GRAVITY = 9.81  # [m/s^2] standard gravity (rounded as in the vehicle-dynamics literature)


@dataclass(frozen=True)
class ChassisParams:
    """Rigid-body data of the car (total mass, CoG position)."""

    mass: float = 1564.0  # [kg] IPG CarMaker single-track "BMW5" set (thesis)
    yaw_inertia: float = 2230.0  # [kg m^2] IPG CarMaker "BMW5" set (thesis)
    lf: float = 1.268  # [m] CoG to front axle, IPG CarMaker "BMW5" set
    lr: float = 1.620  # [m] CoG to rear axle, IPG CarMaker "BMW5" set (lf+lr = 2.888 m;
    #                    the production G30 has 2.975 m: we keep the calibrated set's axle
    #                    positions so yaw inertia and stiffness stay consistent with it)
    track_front: float = 1.605  # [m] G30 front track (BMW technical data, 17-18" wheels)
    track_rear: float = 1.630  # [m] G30 rear track (BMW technical data)
    cog_height: float = 0.55  # [m] typical sedan CoG height (0.50-0.60 m); chosen mid-range
    roll_stiffness_front_share: float = 0.55  # [-] front share of lateral load transfer;
    #                    passenger cars use 0.5-0.6 (stiffer front bar for understeer)
    load_transfer_time_constant: float = 0.05  # [s] first-order lag of the accelerations
    #                    used for load transfer: a stand-in for the roll/pitch DOFs
    #                    (body roll mode ~1.5-2 Hz, well damped)

    @property
    def wheelbase(self) -> float:
        """Wheelbase lf + lr [m]."""
        return self.lf + self.lr


@dataclass(frozen=True)
class SteeringParams:
    """Steering-wheel to road-wheel path: ratio, actuator lag and limits, Ackermann."""

    ratio: float = 13.0  # [-] IPG CarMaker "BMW5" set (thesis)
    actuator_time_constant: float = 0.04  # [s] first-order lag of the steering actuator
    #                    (EPS position loop bandwidth ~4 Hz)
    max_rate: float = 1.0  # [rad/s] road-wheel rate limit = 745 deg/s at the steering wheel,
    #                    above the 200-500 deg/s of ISO 7401 step inputs
    max_angle: float = 0.55  # [rad] mean road-wheel lock (31.5 deg), consistent with the
    #                    G30's 12.1 m kerb-to-kerb turning circle


@dataclass(frozen=True)
class TyreParams:
    """Pacejka Magic Formula coefficients (PAC2002 names in snake case: p_ky2 is pKy2;
    shifts and camber omitted).

    Coefficients are rounded from the passenger-car example set (205/60R15, Fz0 = 4 kN) of
    Pacejka, "Tyre and Vehicle Dynamics" (PAC2002 / MF-Tyre 5.2 format). The cornering
    stiffness is set per axle so that one tyre gives 35 kN/rad at its static load, i.e.
    2 x 35 = 70 kN/rad per axle as in the CarMaker set; its load dependence follows the
    PAC2002 form Ky ~ sin(2 atan(Fz / (p_ky2 Fz0))).
    """

    cornering_stiffness: float = 35000.0  # [N/rad] per tyre at nominal load (70 kN/axle)
    p_ky2: float = 2.13  # [-] load of the Ky maximum in units of Fz0 (Pacejka example: 2.13)
    p_cy1: float = 1.19  # [-] lateral shape factor (example set 1.193)
    p_dy1: float = 0.99  # [-] lateral peak friction at Fz0 (example set 0.990)
    p_dy2: float = -0.145  # [-] peak friction drop per unit load increase (example -0.145)
    p_ey1: float = -1.0  # [-] lateral curvature (example set -1.003)
    p_cx1: float = 1.685  # [-] longitudinal shape factor (example set 1.685)
    p_dx1: float = 1.21  # [-] longitudinal peak friction at Fz0 (example set 1.210)
    p_dx2: float = -0.037  # [-] longitudinal peak drop with load (example set -0.037)
    p_ex1: float = 0.344  # [-] longitudinal curvature (example set 0.344)
    p_kx1: float = 21.5  # [-] slip stiffness / Fz (example set 21.51)
    r_bx1: float = 13.0  # [-] combined slip: Fx reduction by slip angle (example 13.05)
    r_bx2: float = 9.7  # [-] combined slip: its decay with longitudinal slip (example 9.72)
    r_cx1: float = 1.0  # [-] combined slip shape (example 0.9995)
    r_by1: float = 10.6  # [-] combined slip: Fy reduction by longitudinal slip (example 10.62)
    r_by2: float = 7.9  # [-] combined slip: its decay with slip angle (example 7.88)
    r_cy1: float = 1.06  # [-] combined slip shape (example 1.059)
    mu_scale: float = 1.0  # [-] road friction scaling (lambda_mu): 1 = dry asphalt


@dataclass(frozen=True)
class WheelParams:
    """Wheel/tyre rotating data and the slip regularisation at low speed."""

    radius: float = 0.334  # [m] loaded radius of 245/45 R18 (unloaded 0.339 m)
    inertia: float = 1.2  # [kg m^2] 18" wheel + tyre + brake disc (+ drive-shaft share)
    slip_speed_min: float = 1.0  # [m/s] slip denominators max(|vx_wheel|, this): keeps the
    #                    slips finite and the 1 kHz step stable from standstill
    friction_omega_eps: float = 0.1  # [rad/s] brake/drag torque sign regularisation


@dataclass(frozen=True)
class DrivetrainParams:
    """Drive torque from the accelerator pedal; rear-wheel drive.

    RWD is the base layout of the G30 (520i/530i; xDrive is optional) and keeps the model
    simple: an open rear differential splits the torque equally.
    """

    max_wheel_torque: float = 4200.0  # [N m] total at the wheels: 350 N m (530i B48) x
    #                    4.714 (8HP 1st gear) x 2.813 (final drive) x 0.9
    max_power: float = 166000.0  # [W] at the wheels: 185 kW (530i) x 0.9 driveline efficiency
    power_omega_min: float = 1.0  # [rad/s] wheel speed floor of the power limit P / omega
    drag_torque: float = 20.0  # [N m] driveline spin losses at the driven wheels (coasting)
    rear_drive_share: float = 1.0  # [-] RWD: all drive torque on the rear axle


@dataclass(frozen=True)
class BrakeParams:
    """Brake torque from the brake pedal (the pedal's torque; ABS may lower it, see
    :class:`AbsParams`)."""

    max_torque: float = 7000.0  # [N m] total at pedal 1: above the ~5.1 kN m that lock all
    #                    wheels at mu = 1 (m g mu R), as real brakes are
    front_share: float = 0.65  # [-] typical front brake distribution of a sedan


@dataclass(frozen=True)
class AbsParams:
    """Anti-lock brakes: per-wheel brake-pressure modulation on the braking slip.

    Each wheel has a torque limit below the pedal's brake torque (the wheel cylinder
    pressure, in torque units). When the wheel's braking slip -kappa exceeds ``slip_dump``
    the limit drops ("dump", outlet valve open) at ``dump_rate``; within the band it holds;
    below ``slip_reapply`` it rises again at ``reapply_rate`` until it reaches the pedal's
    torque, which then passes unchanged. The slip thresholds bracket the tyre's peak (kappa
    0.145 at mu = 1, 0.073 at mu = 0.5), where the force is within 10 % of its maximum.
    Rates are per second relative to the wheel's full-pedal brake torque (a hydraulic unit
    dumps a front caliper's 100-150 bar in 50-100 ms and re-applies 3-5 times slower).
    Below ``min_speed`` ABS releases, as production systems do near standstill.
    ``enabled = False`` gives the unmodulated brake (the model before ABS) exactly.
    """

    enabled: bool = True  # [-] ABS on; off = pedal torque always passes
    slip_dump: float = 0.12  # [-] braking slip above which the pressure is dumped
    slip_reapply: float = 0.08  # [-] braking slip below which the pressure is re-applied
    dump_rate: float = 40.0  # [1/s] dump rate, fraction of full-pedal torque per second
    reapply_rate: float = 4.0  # [1/s] re-apply rate, fraction of full-pedal torque per second
    min_speed: float = 2.0  # [m/s] wheel speed below which ABS does not act (7 km/h)


@dataclass(frozen=True)
class TcsParams:
    """Traction control: the drive torque is limited while a driven wheel spins.

    One torque limit on the engine (a production TCS cuts engine torque by ignition and
    throttle), the same modulation as one ABS channel on the largest drive slip kappa of
    the driven wheels: above ``slip_cut`` the limit drops at ``cut_rate``, within the band
    it holds, below ``slip_restore`` it rises at ``restore_rate`` until it reaches the
    pedal's torque. Rates relative to the maximum wheel torque. ``enabled = False`` gives
    the unlimited drive (the model before TCS) exactly.
    """

    enabled: bool = True  # [-] TCS on; off = pedal torque always passes
    slip_cut: float = 0.12  # [-] drive slip above which the torque is cut
    slip_restore: float = 0.08  # [-] drive slip below which the torque is restored
    cut_rate: float = 80.0  # [1/s] cut rate, fraction of the maximum wheel torque per second
    restore_rate: float = 4.0  # [1/s] restore rate, fraction of the maximum wheel torque per s


@dataclass(frozen=True)
class ResistanceParams:
    """Aerodynamic drag and rolling resistance."""

    drag_coefficient: float = 0.27  # [-] G30 sedan cd 0.22-0.29 depending on version
    frontal_area: float = 2.35  # [m^2] G30 frontal area (width 1.868 x height 1.466 x 0.86)
    air_density: float = 1.2  # [kg/m^3] air at 20 degC
    rolling_coefficient: float = 0.012  # [-] passenger-car tyres on asphalt (0.010-0.015)
    rolling_speed_eps: float = 0.1  # [m/s] sign regularisation of rolling resistance


@dataclass(frozen=True)
class BodyParams:
    """Body dimensions (footprint)."""

    length: float = 4.936  # [m] G30 overall length (BMW technical data)
    width: float = 1.868  # [m] G30 width without mirrors (BMW technical data)
    front_overhang: float = 0.865  # [m] G30 front overhang (length - wheelbase split)
    #                    rear overhang follows as length - front overhang - wheelbase


@dataclass(frozen=True)
class VehicleParams:
    """Complete parameter set of the BMW-5-like two-track model."""

    chassis: ChassisParams = ChassisParams()
    steering: SteeringParams = SteeringParams()
    front_tyre: TyreParams = TyreParams()
    rear_tyre: TyreParams = TyreParams()
    wheel: WheelParams = WheelParams()
    drivetrain: DrivetrainParams = DrivetrainParams()
    brakes: BrakeParams = BrakeParams()
    abs: AbsParams = AbsParams()
    tcs: TcsParams = TcsParams()
    resistance: ResistanceParams = ResistanceParams()
    body: BodyParams = BodyParams()

    def nominal_load_front(self) -> float:
        """Static load of one front tyre [N] (its Magic Formula nominal load Fz0)."""
        c = self.chassis
        return c.mass * GRAVITY * c.lr / (2.0 * c.wheelbase)

    def nominal_load_rear(self) -> float:
        """Static load of one rear tyre [N] (its Magic Formula nominal load Fz0)."""
        c = self.chassis
        return c.mass * GRAVITY * c.lf / (2.0 * c.wheelbase)

    def geometry(self) -> VehicleGeometry:
        """Footprint relative to the CoG, as the Vehicle protocol exposes it."""
        c, b = self.chassis, self.body
        cg_to_front = c.lf + b.front_overhang
        return VehicleGeometry(
            length=b.length,
            width=b.width,
            cg_to_front=cg_to_front,
            cg_to_rear=b.length - cg_to_front,
            wheelbase=c.wheelbase,
            cg_to_front_axle=c.lf,
        )

    def validate(self) -> None:
        """Raise ValueError naming the first parameter that is not finite and positive
        where it must be."""
        for group_name, value in flat_parameters(self).items():
            if not math.isfinite(value):
                raise ValueError(f"vehicle parameter {group_name} is {value!r}; expected finite")
        positive = {
            "chassis.mass": self.chassis.mass,
            "chassis.yaw_inertia": self.chassis.yaw_inertia,
            "steering.ratio": self.steering.ratio,
            "front_tyre.mu_scale": self.front_tyre.mu_scale,
            "rear_tyre.mu_scale": self.rear_tyre.mu_scale,
            "wheel.radius": self.wheel.radius,
            "wheel.inertia": self.wheel.inertia,
        }
        for name, value in positive.items():
            if value <= 0.0:
                raise ValueError(f"vehicle parameter {name} is {value!r}; expected > 0")


def flat_parameters(params: VehicleParams) -> dict[str, float]:
    """All numeric fields as ``"group.field" -> value`` (the C header and tests use it)."""
    out: dict[str, float] = {}
    for group in fields(params):
        record = getattr(params, group.name)
        assert is_dataclass(record)
        for f in fields(record):
            out[f"{group.name}.{f.name}"] = float(getattr(record, f.name))
    return out


TUNABLE = ("mass", "steering_ratio", "mu", "abs", "tcs")
"""Names of the tunable parameters shared by the Python model and the FMU."""


def with_tunables(params: VehicleParams, values: dict[str, float]) -> VehicleParams:
    """Apply the tunable parameters ``mass`` [kg], ``steering_ratio`` [-], ``mu`` (tyre
    friction scaling, both axles), ``abs`` and ``tcs`` (1 on, 0 off) to ``params``; unknown
    names or switches other than 0 / 1 raise ValueError."""
    unknown = sorted(set(values) - set(TUNABLE))
    if unknown:
        raise ValueError(f"unknown vehicle parameter(s) {unknown}; expected some of {TUNABLE}")
    for name in ("abs", "tcs"):
        if name in values and values[name] not in (0, 1):
            raise ValueError(f"vehicle parameter {name} is {values[name]!r}; expected 0 (off) "
                             "or 1 (on)")  # fmt: skip
    out = params
    if "abs" in values:
        out = replace(out, abs=replace(out.abs, enabled=bool(values["abs"])))
    if "tcs" in values:
        out = replace(out, tcs=replace(out.tcs, enabled=bool(values["tcs"])))
    if "mass" in values:
        out = replace(out, chassis=replace(out.chassis, mass=float(values["mass"])))
    if "steering_ratio" in values:
        ratio = float(values["steering_ratio"])
        out = replace(out, steering=replace(out.steering, ratio=ratio))
    if "mu" in values:
        mu = float(values["mu"])
        out = replace(
            out,
            front_tyre=replace(out.front_tyre, mu_scale=mu),
            rear_tyre=replace(out.rear_tyre, mu_scale=mu),
        )
    out.validate()
    return out


BMW5 = VehicleParams()
"""The default BMW-5-like parameter set."""
