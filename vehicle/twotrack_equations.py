"""Equations of the two-track (four-wheel) model of the BMW-5-like car, in plain-float Python.

States: world pose (x, y, yaw), body velocities (vx, vy, yaw rate r), four wheel spin
speeds, the mean road-wheel angle delta (steering actuator state), the two accelerations
ax_lt, ay_lt used for load transfer, and the ABS / TCS controller states: four brake-torque
limits, the drive-torque limit and the five channels' slips one substep earlier.

Equations (body frame at the CoG, x forward, y left; wheel i at (x_i, y_i)):

* steering: delta_cmd = clip(swa / ratio, +-max_angle); d(delta)/dt =
  clip((delta_cmd - delta) / tau, +-max_rate); Ackermann front wheels
  tan(delta_fl) = L tan(delta) / (L - tf/2 tan(delta)), tan(delta_fr) = L tan(delta) /
  (L + tf/2 tan(delta)); the output road_wheel_angle is their mean.
* loads (quasi-static, accelerations lagged by a first-order filter, a roll/pitch stand-in):
  Fz = Fz_static -+ m h ax_lt / (2L) -+ m h ay_lt phi_axle / t_axle.
* slips at each wheel (wheel-frame contact velocity vwx, vwy, regularised denominator
  v_d = max(|vwx|, v_min)): kappa = (R omega - vwx) / v_d, alpha = atan(-vwy / v_d).
* tyres: :func:`tyre_forces`, Pacejka's Magic Formula with load-dependent peak and
  combined slip (see there).
* body: m (dvx/dt - r vy) = sum Fx - F_aero - F_roll, m (dvy/dt + r vx) = sum Fy,
  Izz dr/dt = sum (x_i Fy_i - y_i Fx_i); outputs ax = dvx/dt - r vy, ay = dvy/dt + r vx.
* wheels: Iw domega/dt = T_drive - T_fric sat(omega) - R Fx with T_fric the brake plus
  driveline drag torque and sat(w) = w / (|w| + eps).
* drive: T = min(pedal min(T_max, P_max / max(omega_rear, omega_min)), T_tcs), split
  equally on the rear wheels (RWD, open differential); brakes: min(pedal T_brake_max
  phi_b / 2, T_abs_i) per wheel (front share phi_b). The limits T_abs_i (one per wheel, on
  its braking slip -kappa_i, active above the ABS minimum wheel speed) and T_tcs (on the
  largest drive slip of the driven wheels) follow :func:`modulated_limit` (see there) from
  the slips at the start of the substep; with ABS / TCS off they stay released and the
  pedal torques pass exactly.

Integration: fixed substeps (1 ms; a shorter last one when a step's end is not on the grid).
Forces are evaluated once per substep; body velocities, steering and load-transfer filters
advance by explicit Euler, the pose by semi-implicit (symplectic) Euler with the new
velocities, and each wheel spin by a linearly implicit Euler step
omega += h f / (1 + h J) with J = (R^2 dFx/dkappa / v_d + T_fric eps / (|omega| + eps)^2) / Iw,
the analytic stiffness of the wheel equation. That keeps the stiff wheel modes (|J h| >> 1 at
low speed) stable down to standstill, while the body modes (|lambda h| < 0.3) are well
resolved; the FMU in ``fmus/bmw5`` implements the identical scheme in C.

Everything here is a function of floats, named tuples and one float64 state array, written
with the math module only: :class:`vehicle.twotrack.TwoTrackVehicle` runs it interpreted or,
by default, compiled by Numba (:mod:`vehicle.twotrack_compiled`) from this same source. The
tyre, the ABS / TCS channel and the substep share this one file on purpose: Numba's on-disk
cache is invalidated by changes of the compiled function's own file only.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from vehicle.params import GRAVITY, TyreParams, VehicleParams

# -- tyre: Pacejka Magic Formula -------------------------------------------------------------

class TyreCoefficients(NamedTuple):
    """Magic Formula coefficients of one tyre with nominal load ``fz0`` [N] (names as in
    :class:`vehicle.params.TyreParams`; ``ky_norm`` = Ky0 / sin(2 atan(1 / p_ky2)))."""

    fz0: float
    ky_norm: float
    p_ky2: float
    p_cy1: float
    p_dy1: float
    p_dy2: float
    p_ey1: float
    p_cx1: float
    p_dx1: float
    p_dx2: float
    p_ex1: float
    p_kx1: float
    r_bx1: float
    r_bx2: float
    r_cx1: float
    r_by1: float
    r_by2: float
    r_cy1: float
    mu_scale: float


def tyre_coefficients(p: TyreParams, fz0: float) -> TyreCoefficients:
    """The coefficient record of a tyre of parameters ``p`` and nominal load ``fz0`` [N]."""
    if not fz0 > 0.0:
        raise ValueError(f"tyre nominal load fz0 is {fz0!r}; expected > 0 N")
    return TyreCoefficients(
        fz0=fz0,
        ky_norm=p.cornering_stiffness / math.sin(2.0 * math.atan(1.0 / p.p_ky2)),
        p_ky2=p.p_ky2, p_cy1=p.p_cy1, p_dy1=p.p_dy1, p_dy2=p.p_dy2, p_ey1=p.p_ey1,
        p_cx1=p.p_cx1, p_dx1=p.p_dx1, p_dx2=p.p_dx2, p_ex1=p.p_ex1, p_kx1=p.p_kx1,
        r_bx1=p.r_bx1, r_bx2=p.r_bx2, r_cx1=p.r_cx1,
        r_by1=p.r_by1, r_by2=p.r_by2, r_cy1=p.r_cy1,
        mu_scale=p.mu_scale,
    )  # fmt: skip


def lateral_stiffness(t: TyreCoefficients, fz: float) -> float:
    """Cornering stiffness dFy/dalpha at zero slip [N/rad] for load ``fz`` [N]."""
    return t.ky_norm * math.sin(2.0 * math.atan(fz / (t.p_ky2 * t.fz0)))


def tyre_forces(
    t: TyreCoefficients, kappa: float, alpha: float, fz: float
) -> tuple[float, float, float]:
    """Combined-slip forces for longitudinal slip ``kappa`` [-], slip angle ``alpha``
    [rad] (positive alpha gives positive Fy) and load ``fz`` [N].

    PAC2002 form without shifts and camber. Pure slip (Pacejka, "Tyre and Vehicle
    Dynamics", eqs. 4.E1-4.E30 simplified): F = D sin(C atan(B s - E (B s - atan(B s))))
    with a load-dependent peak D = mu_scale (pD1 + pD2 dfz) Fz, dfz = (Fz - Fz0) / Fz0;
    lateral stiffness Ky(Fz) = Ky0 sin(2 atan(Fz / (p_ky2 Fz0))) / sin(2 atan(1 / p_ky2))
    (normalised so that Ky(Fz0) = Ky0), longitudinal slip stiffness Kx = p_kx1 Fz, and
    B = K / (C D). Combined slip: the PAC2002 cosine weighting functions (eqs. 4.E50 /
    4.E58 without shifts), Fx = Gxa Fx0 with Gxa = cos(r_cx1 atan(Bxa alpha)),
    Bxa = r_bx1 cos(atan(r_bx2 kappa)), and Fy = Gyk Fy0 with
    Gyk = cos(r_cy1 atan(Byk kappa)), Byk = r_by1 cos(atan(r_by2 alpha)).

    Returns ``(fx, fy, dfx_dkappa)`` [N, N, N]: the last is the slope of ``fx`` with
    respect to ``kappa`` (clamped at >= 0), used by the semi-implicit wheel update.
    """
    if fz <= 0.0:
        return 0.0, 0.0, 0.0
    dfz = (fz - t.fz0) / t.fz0
    # pure longitudinal slip
    cx = t.p_cx1
    dx = t.mu_scale * (t.p_dx1 + t.p_dx2 * dfz) * fz
    bx = t.p_kx1 * fz / (cx * dx)
    bk = bx * kappa
    phx = bk - t.p_ex1 * (bk - math.atan(bk))
    thx = cx * math.atan(phx)
    fx0 = dx * math.sin(thx)
    dphx = bx - t.p_ex1 * (bx - bx / (1.0 + bk * bk))
    dfx0 = dx * math.cos(thx) * cx / (1.0 + phx * phx) * dphx
    # pure lateral slip
    cy = t.p_cy1
    dy = t.mu_scale * (t.p_dy1 + t.p_dy2 * dfz) * fz
    ky = t.ky_norm * math.sin(2.0 * math.atan(fz / (t.p_ky2 * t.fz0)))
    by = ky / (cy * dy)
    ba = by * alpha
    fy0 = dy * math.sin(cy * math.atan(ba - t.p_ey1 * (ba - math.atan(ba))))
    # combined slip: cosine weighting, cos(atan(x)) = 1 / sqrt(1 + x^2)
    bxa = t.r_bx1 / math.sqrt(1.0 + (t.r_bx2 * kappa) ** 2)
    gxa = math.cos(t.r_cx1 * math.atan(bxa * alpha))
    byk = t.r_by1 / math.sqrt(1.0 + (t.r_by2 * alpha) ** 2)
    gyk = math.cos(t.r_cy1 * math.atan(byk * kappa))
    slope = gxa * dfx0
    return gxa * fx0, gyk * fy0, slope if slope > 0.0 else 0.0


# -- ABS / TCS: one torque-limit channel ----------------------------------------------------

def modulated_limit(
    limit: float,
    command: float,
    slip: float,
    slip_before: float,
    slip_high: float,
    slip_low: float,
    rate_down: float,
    rate_up: float,
    released: float,
    h: float,
) -> float:
    """The torque limit of one ABS / TCS channel after a substep of ``h`` [s].

    A channel is one wheel's brake (ABS) or the engine's drive torque (TCS). Its state is
    a torque limit the actuator applies below the driver's command, applied =
    min(command, limit); ``released`` (the largest torque the pedal can ask for) means "not
    regulating". With the channel's ``slip`` (braking slip -kappa for ABS, drive slip kappa
    for TCS) at the substep's start and ``slip_before``, its value one substep earlier:

    * slip > ``slip_high`` and not falling: lock / spin tendency; the limit drops from what
      the wheel got, min(limit, command), at ``rate_down`` (pressure dump / torque cut),
      not below 0;
    * slip > ``slip_high`` and falling: the wheel recovers, hold (what production systems
      detect from the wheel's re-acceleration; dumping on would under-brake);
    * else, limit >= command: not regulating, ``released`` (the driver's torque passes, and
      a later lock tendency starts from it);
    * else, slip > ``slip_low``: within the band, hold;
    * else: recovered, the limit rises at ``rate_up`` (re-apply / restore) until it
      reaches the command, which ends the regulation.

    The three phases (dump / hold / re-apply) of a production ABS hydraulic unit on slip
    thresholds; the cycle frequency follows from the rates and the wheel dynamics.
    Torques in N m, rates in N m/s; ``fmus/bmw5/bmw5_model.c`` has the same function.
    """
    if slip > slip_high:
        if slip < slip_before:
            return min(limit, command)
        return max(0.0, min(limit, command) - h * rate_down)
    if limit >= command:
        return released
    if slip > slip_low:
        return limit
    return limit + h * rate_up


# -- the two-track model ------------------------------------------------------------------

# layout of the state array
X, Y, YAW, VX, VY, YAW_RATE = 0, 1, 2, 3, 4, 5
OMEGA = 6  # wheel spin speeds FL, FR, RL, RR at 6..9 [rad/s]
DELTA = 10  # mean road-wheel angle of the steering actuator [rad]
AX, AY = 11, 12  # accelerations of the last substep (outputs) [m/s^2]
AX_LT, AY_LT = 13, 14  # lagged accelerations for load transfer [m/s^2]
BRAKE_LIMIT = 15  # ABS brake-torque limits FL, FR, RL, RR at 15..18 [N m]
DRIVE_LIMIT = 19  # TCS drive-torque limit (total at the wheels) [N m]
SLIP_BEFORE = 20  # the channels' slips one substep earlier: braking slips -kappa FL..RR at
#                   20..23, the largest drive slip at 24 [-]
N_STATES = 25

SUBSTEP = 1e-3
"""Default integration substep [s] (1 kHz)."""

STATE_NAMES = (
    "x", "y", "yaw", "vx", "vy", "yaw_rate",
    "omega_fl", "omega_fr", "omega_rl", "omega_rr", "delta",
)  # fmt: skip
"""The integrated states checked for finiteness after each step (indices 0..10)."""


class ModelConstants(NamedTuple):
    """The parameters in the form the substep reads them (see :func:`model_constants`)."""

    mass: float
    yaw_inertia: float
    lf: float
    lr: float
    wheelbase: float
    track_front: float
    track_rear: float
    mass_cog_height: float  # m h [kg m]
    roll_share_front: float
    load_transfer_tau: float
    fz_static_front: float  # one tyre [N]
    fz_static_rear: float
    steering_ratio: float
    steering_tau: float
    steering_max_rate: float
    steering_max_angle: float
    radius: float
    wheel_inertia: float
    slip_speed_min: float
    friction_omega_eps: float
    max_wheel_torque: float
    max_power: float
    power_omega_min: float
    drag_torque: float
    rear_drive_share: float
    brake_max_torque: float
    brake_front_share: float
    brake_full_front: float  # full-pedal brake torque of one front / rear wheel [N m]
    brake_full_rear: float
    abs_enabled: bool
    abs_slip_dump: float
    abs_slip_reapply: float
    abs_dump_rate: float  # [1/s]
    abs_reapply_rate: float
    abs_min_speed: float
    tcs_enabled: bool
    tcs_slip_cut: float
    tcs_slip_restore: float
    tcs_cut_rate: float
    tcs_restore_rate: float
    aero: float  # 0.5 rho cd A [kg/m]
    rolling_force: float  # c_r m g [N]
    rolling_speed_eps: float
    tyre_front: TyreCoefficients
    tyre_rear: TyreCoefficients


def model_constants(p: VehicleParams) -> ModelConstants:
    """The substep's constants from the parameter record (derived values computed once)."""
    c, st, wh, dt_, br, ab, tc, rs = (p.chassis, p.steering, p.wheel, p.drivetrain,
                                      p.brakes, p.abs, p.tcs, p.resistance)  # fmt: skip
    m, big_l = c.mass, c.wheelbase
    return ModelConstants(
        mass=m, yaw_inertia=c.yaw_inertia, lf=c.lf, lr=c.lr, wheelbase=big_l,
        track_front=c.track_front, track_rear=c.track_rear,
        mass_cog_height=m * c.cog_height, roll_share_front=c.roll_stiffness_front_share,
        load_transfer_tau=c.load_transfer_time_constant,
        fz_static_front=m * GRAVITY * c.lr / (2.0 * big_l),
        fz_static_rear=m * GRAVITY * c.lf / (2.0 * big_l),
        steering_ratio=st.ratio, steering_tau=st.actuator_time_constant,
        steering_max_rate=st.max_rate, steering_max_angle=st.max_angle,
        radius=wh.radius, wheel_inertia=wh.inertia, slip_speed_min=wh.slip_speed_min,
        friction_omega_eps=wh.friction_omega_eps,
        max_wheel_torque=dt_.max_wheel_torque, max_power=dt_.max_power,
        power_omega_min=dt_.power_omega_min, drag_torque=dt_.drag_torque,
        rear_drive_share=dt_.rear_drive_share,
        brake_max_torque=br.max_torque, brake_front_share=br.front_share,
        brake_full_front=0.5 * 1.0 * br.max_torque * br.front_share,
        brake_full_rear=0.5 * 1.0 * br.max_torque * (1.0 - br.front_share),
        abs_enabled=bool(ab.enabled), abs_slip_dump=ab.slip_dump,
        abs_slip_reapply=ab.slip_reapply, abs_dump_rate=ab.dump_rate,
        abs_reapply_rate=ab.reapply_rate, abs_min_speed=ab.min_speed,
        tcs_enabled=bool(tc.enabled), tcs_slip_cut=tc.slip_cut,
        tcs_slip_restore=tc.slip_restore, tcs_cut_rate=tc.cut_rate,
        tcs_restore_rate=tc.restore_rate,
        aero=0.5 * rs.air_density * rs.drag_coefficient * rs.frontal_area,
        rolling_force=rs.rolling_coefficient * m * GRAVITY,
        rolling_speed_eps=rs.rolling_speed_eps,
        tyre_front=tyre_coefficients(p.front_tyre, p.nominal_load_front()),
        tyre_rear=tyre_coefficients(p.rear_tyre, p.nominal_load_rear()),
    )  # fmt: skip


def initial_state(c: ModelConstants, x0: float, y0: float, yaw0: float, vx0: float) -> np.ndarray:
    """State at (x0, y0, yaw0) rolling at vx0 with free-rolling wheels, straight steering,
    ABS and TCS released."""
    s = np.zeros(N_STATES)
    s[X], s[Y], s[YAW], s[VX] = x0, y0, yaw0, vx0
    s[OMEGA : OMEGA + 4] = vx0 / c.radius
    s[BRAKE_LIMIT : BRAKE_LIMIT + 2] = c.brake_full_front
    s[BRAKE_LIMIT + 2 : BRAKE_LIMIT + 4] = c.brake_full_rear
    s[DRIVE_LIMIT] = c.max_wheel_torque
    return s


def ackermann(c: ModelConstants, delta: float) -> tuple[float, float]:
    """Left and right front-wheel angles for mean steer ``delta`` (100 % Ackermann)."""
    big_l = c.wheelbase
    td = math.tan(delta)
    half = 0.5 * c.track_front * td
    return math.atan(big_l * td / (big_l - half)), math.atan(big_l * td / (big_l + half))


def advance(
    s: np.ndarray, c: ModelConstants, h: float, t: float, t_end: float, swa: float, acc: float,
    brk: float,
) -> None:
    """Advance the state ``s`` in place from ``t`` to ``t_end`` [s] with the steering-wheel
    angle ``swa`` [rad] and the pedals ``acc``, ``brk`` [0..1] held: full substeps of ``h``
    [s] and a shorter last one when ``t_end`` is not on their grid."""
    n_full = int((t_end - t) / h + 1e-9)
    for _ in range(n_full):
        substep(s, c, h, swa, acc, brk)
    rest = t_end - (t + n_full * h)
    if rest > 1e-9:
        substep(s, c, rest, swa, acc, brk)


def wheel_slips(
    s: np.ndarray, c: ModelConstants, cos_d: tuple[float, float, float, float],
    sin_d: tuple[float, float, float, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per wheel FL, FR, RL, RR, with the wheels' steer angles given by their cosines and
    sines: the contact-point velocity along the wheel vwx [m/s], the slip denominator
    v_d = max(|vwx|, v_min) [m/s], the longitudinal slip kappa [-] and the slip angle
    alpha [rad]."""
    vx, vy, r = s[VX], s[VY], s[YAW_RATE]
    tf, tr = c.track_front, c.track_rear
    vcx = (vx - 0.5 * tf * r, vx + 0.5 * tf * r, vx - 0.5 * tr * r, vx + 0.5 * tr * r)
    vyf, vyr = vy + c.lf * r, vy - c.lr * r
    vcy = (vyf, vyf, vyr, vyr)
    vwx = np.empty(4)
    vd = np.empty(4)
    kappa = np.empty(4)
    alpha = np.empty(4)
    for i in range(4):
        vwx[i] = vcx[i] * cos_d[i] + vcy[i] * sin_d[i]
        vwy = vcy[i] * cos_d[i] - vcx[i] * sin_d[i]
        vd[i] = max(abs(vwx[i]), c.slip_speed_min)
        kappa[i] = (c.radius * s[OMEGA + i] - vwx[i]) / vd[i]
        alpha[i] = math.atan(-vwy / vd[i])
    return vwx, vd, kappa, alpha


def substep(s: np.ndarray, c: ModelConstants, h: float, swa: float, acc: float,
            brk: float) -> None:  # fmt: skip
    """One integration substep of length ``h`` [s] with the inputs held (see the module
    docstring for the equations)."""
    big_l, lf, lr, tf, tr = c.wheelbase, c.lf, c.lr, c.track_front, c.track_rear
    rad, iw, eps = c.radius, c.wheel_inertia, c.friction_omega_eps
    vx, vy, r, delta = s[VX], s[VY], s[YAW_RATE], s[DELTA]

    # steering actuator and Ackermann angles
    dcmd = swa / c.steering_ratio
    dcmd = max(-c.steering_max_angle, min(c.steering_max_angle, dcmd))
    ddelta = max(-c.steering_max_rate,
                 min(c.steering_max_rate, (dcmd - delta) / c.steering_tau))  # fmt: skip
    dfl, dfr = ackermann(c, delta)

    # wheel loads: static + lagged longitudinal / lateral transfer
    mh = c.mass_cog_height
    dlong = 0.5 * mh * s[AX_LT] / big_l
    dlat_f = mh * s[AY_LT] * c.roll_share_front / tf
    dlat_r = mh * s[AY_LT] * (1.0 - c.roll_share_front) / tr
    fzf, fzr = c.fz_static_front, c.fz_static_rear
    loads = (fzf - dlong - dlat_f, fzf - dlong + dlat_f,
             fzr + dlong - dlat_r, fzr + dlong + dlat_r)  # fmt: skip

    # contact-point velocities (wheel frame) and slips per wheel, at the substep's start
    cos_d = (math.cos(dfl), math.cos(dfr), 1.0, 1.0)
    sin_d = (math.sin(dfl), math.sin(dfr), 0.0, 0.0)
    vwx, vd, kappa, alpha = wheel_slips(s, c, cos_d, sin_d)

    # drive torque (pedal, torque and power limits) under the TCS limit
    omega_drive = max(0.5 * (s[OMEGA + 2] + s[OMEGA + 3]), c.power_omega_min)
    drive = acc * min(c.max_wheel_torque, c.max_power / omega_drive)
    if c.tcs_enabled:
        drive_slip = max(kappa[2], kappa[3]) if c.rear_drive_share > 0.0 else -1.0
        if c.rear_drive_share < 1.0:
            drive_slip = max(drive_slip, kappa[0], kappa[1])
        s[DRIVE_LIMIT] = modulated_limit(
            s[DRIVE_LIMIT], drive, drive_slip, s[SLIP_BEFORE + 4], c.tcs_slip_cut,
            c.tcs_slip_restore,
            c.tcs_cut_rate * c.max_wheel_torque, c.tcs_restore_rate * c.max_wheel_torque,
            c.max_wheel_torque, h,
        )  # fmt: skip
        drive = min(drive, s[DRIVE_LIMIT])
        s[SLIP_BEFORE + 4] = drive_slip
    drive_f = 0.5 * drive * (1.0 - c.rear_drive_share)
    drive_r = 0.5 * drive * c.rear_drive_share

    # brake torques (pedal under the ABS limits) and driveline drag
    brake_f = 0.5 * brk * c.brake_max_torque * c.brake_front_share
    brake_r = 0.5 * brk * c.brake_max_torque * (1.0 - c.brake_front_share)
    drag_r = 0.5 * c.drag_torque
    brakes = (brake_f, brake_f, brake_r, brake_r)
    full = (c.brake_full_front, c.brake_full_front, c.brake_full_rear, c.brake_full_rear)
    frictions = np.empty(4)
    for i in range(4):
        brake = brakes[i]
        if c.abs_enabled:
            limit = full[i]
            if abs(vwx[i]) > c.abs_min_speed:
                limit = modulated_limit(
                    s[BRAKE_LIMIT + i], brake, -kappa[i], s[SLIP_BEFORE + i], c.abs_slip_dump,
                    c.abs_slip_reapply, c.abs_dump_rate * full[i], c.abs_reapply_rate * full[i],
                    full[i], h,
                )  # fmt: skip
            s[BRAKE_LIMIT + i] = limit
            s[SLIP_BEFORE + i] = -kappa[i]
            brake = min(brake, limit)
        frictions[i] = brake + drag_r if i >= 2 else brake
    drives = (drive_f, drive_f, drive_r, drive_r)

    # tyre forces (body frame) and the wheel spins
    fxb = np.empty(4)
    fyb = np.empty(4)
    for i in range(4):
        tyre = c.tyre_front if i < 2 else c.tyre_rear
        fx, fy, kx = tyre_forces(tyre, kappa[i], alpha[i], loads[i])
        fxb[i] = fx * cos_d[i] - fy * sin_d[i]
        fyb[i] = fx * sin_d[i] + fy * cos_d[i]
        # linearly implicit Euler on the wheel spin (stiff at low speed)
        w = s[OMEGA + i]
        aw = abs(w) + eps
        torque = drives[i] - frictions[i] * w / aw - rad * fx
        jac = (rad * rad * kx / vd[i] + frictions[i] * eps / (aw * aw)) / iw
        s[OMEGA + i] = w + h * (torque / iw) / (1.0 + h * jac)

    # body: forces, accelerations, explicit Euler on velocities
    f_aero = c.aero * vx * abs(vx)
    f_roll = c.rolling_force * vx / (abs(vx) + c.rolling_speed_eps)
    f_res = f_aero + f_roll
    ax = (fxb[0] + fxb[1] + fxb[2] + fxb[3] - f_res) / c.mass
    ay = (fyb[0] + fyb[1] + fyb[2] + fyb[3]) / c.mass
    mz = (lf * (fyb[0] + fyb[1]) - lr * (fyb[2] + fyb[3])
          + 0.5 * tf * (fxb[1] - fxb[0]) + 0.5 * tr * (fxb[3] - fxb[2]))  # fmt: skip
    s[AX_LT] += h * (ax - s[AX_LT]) / c.load_transfer_tau
    s[AY_LT] += h * (ay - s[AY_LT]) / c.load_transfer_tau
    s[AX], s[AY] = ax, ay
    vx_new = vx + h * (ax + r * vy)
    vy_new = vy + h * (ay - r * vx)
    r_new = r + h * mz / c.yaw_inertia
    s[VX], s[VY], s[YAW_RATE] = vx_new, vy_new, r_new
    s[DELTA] = delta + h * ddelta
    # pose: semi-implicit Euler with the updated velocities
    cy, sy = math.cos(s[YAW]), math.sin(s[YAW])
    s[X] += h * (vx_new * cy - vy_new * sy)
    s[Y] += h * (vx_new * sy + vy_new * cy)
    s[YAW] += h * r_new
