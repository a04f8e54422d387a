"""Two-track (four-wheel) vehicle model of the BMW-5-like car, in plain-float Python.

States: world pose (x, y, yaw), body velocities (vx, vy, yaw rate r), four wheel spin
speeds, the mean road-wheel angle delta (steering actuator state) and the two accelerations
ax_lt, ay_lt used for load transfer.

Equations (body frame at the CoG, x forward, y left; wheel i at (x_i, y_i)):

* steering: delta_cmd = clip(swa / ratio, +-max_angle); d(delta)/dt =
  clip((delta_cmd - delta) / tau, +-max_rate); Ackermann front wheels
  tan(delta_fl) = L tan(delta) / (L - tf/2 tan(delta)), tan(delta_fr) = L tan(delta) /
  (L + tf/2 tan(delta)); the output road_wheel_angle is their mean.
* loads (quasi-static, accelerations lagged by a first-order filter, a roll/pitch stand-in):
  Fz = Fz_static -+ m h ax_lt / (2L) -+ m h ay_lt phi_axle / t_axle.
* slips at each wheel (wheel-frame contact velocity vwx, vwy, regularised denominator
  v_d = max(|vwx|, v_min)): kappa = (R omega - vwx) / v_d, alpha = atan(-vwy / v_d).
* tyres: :class:`vehicle.tyre.MagicFormulaTyre` (combined slip, load-dependent peak).
* body: m (dvx/dt - r vy) = sum Fx - F_aero - F_roll, m (dvy/dt + r vx) = sum Fy,
  Izz dr/dt = sum (x_i Fy_i - y_i Fx_i); outputs ax = dvx/dt - r vy, ay = dvy/dt + r vx.
* wheels: Iw domega/dt = T_drive - T_fric sat(omega) - R Fx with T_fric the brake plus
  driveline drag torque and sat(w) = w / (|w| + eps).
* drive: T = pedal min(T_max, P_max / max(omega_rear, omega_min)), split equally on the rear
  wheels (RWD, open differential); brakes: pedal T_brake_max, front share phi_b.

Integration: fixed 1 ms substeps (a shorter last one when ``t_end`` is not on the 1 ms grid).
Forces are evaluated once per substep; body velocities, steering and load-transfer filters
advance by explicit Euler, the pose by semi-implicit (symplectic) Euler with the new
velocities, and each wheel spin by a linearly implicit Euler step
omega += h f / (1 + h J) with J = (R^2 dFx/dkappa / v_d + T_fric eps / (|omega| + eps)^2) / Iw,
the analytic stiffness of the wheel equation. That keeps the stiff wheel modes (|J h| >> 1 at
low speed) stable down to standstill, while the body modes (|lambda h| < 0.3) are well
resolved; the FMU in ``fmus/bmw5`` implements the identical scheme in C.
"""

from __future__ import annotations

import math

from vehicle.interface import (
    InitialState,
    VehicleGeometry,
    VehicleInputs,
    VehicleModelError,
    VehicleOutputs,
)
from vehicle.params import BMW5, GRAVITY, VehicleParams
from vehicle.tyre import MagicFormulaTyre

SUBSTEP = 1e-3
"""Internal fixed integration step [s] (1 kHz)."""

_STATE_NAMES = (
    "x", "y", "yaw", "vx", "vy", "yaw_rate",
    "omega_fl", "omega_fr", "omega_rl", "omega_rr", "delta",
)  # fmt: skip


class TwoTrackVehicle:
    """The two-track model behind the Vehicle protocol (inputs held over each ``step``)."""

    name = "twotrack"

    def __init__(self, params: VehicleParams = BMW5, substep: float = SUBSTEP) -> None:
        params.validate()
        if not substep > 0.0:
            raise ValueError(f"substep is {substep!r}; expected > 0 s")
        self.params = params
        self.geometry: VehicleGeometry = params.geometry()
        self._h = substep
        self._tyre_f = MagicFormulaTyre(params.front_tyre, params.nominal_load_front())
        self._tyre_r = MagicFormulaTyre(params.rear_tyre, params.nominal_load_rear())
        self.reset(InitialState(0.0, 0.0, 0.0, 0.0))

    # -- protocol ---------------------------------------------------------------------------
    def reset(self, initial: InitialState) -> VehicleOutputs:
        """Start at ``initial`` rolling at vx0 with free-rolling wheels, straight steering."""
        for name in ("x0", "y0", "yaw0", "vx0"):
            value = getattr(initial, name)
            if not math.isfinite(value):
                raise ValueError(f"initial state {name} is {value!r}; expected finite")
        self.t = 0.0
        self._x, self._y, self._yaw = initial.x0, initial.y0, initial.yaw0
        self._vx, self._vy, self._r = initial.vx0, 0.0, 0.0
        omega = initial.vx0 / self.params.wheel.radius
        self._omega = [omega, omega, omega, omega]
        self._delta = 0.0
        self._ax = self._ay = 0.0
        self._ax_lt = self._ay_lt = 0.0
        return self.outputs()

    def step(self, t_end: float, inputs: VehicleInputs) -> VehicleOutputs:
        """Advance to ``t_end`` [s] with ``inputs`` held, in 1 ms substeps."""
        inputs.validate()
        if not t_end >= self.t - 1e-12:
            raise ValueError(f"t_end {t_end!r} s is before the model time {self.t!r} s")
        h = self._h
        remaining = t_end - self.t
        n_full = int(remaining / h + 1e-9)
        for _ in range(n_full):
            self._substep(h, inputs)
        rest = t_end - (self.t + n_full * h)
        if rest > 1e-9:
            self._substep(rest, inputs)
        self.t = t_end
        self._check_finite()
        return self.outputs()

    def close(self) -> None:
        """Nothing to release for the Python model."""

    # -- outputs ----------------------------------------------------------------------------
    def outputs(self) -> VehicleOutputs:
        """Current outputs; ax, ay are those of the last substep (0 right after reset)."""
        dfl, dfr = self._ackermann(self._delta)
        return VehicleOutputs(
            x=self._x,
            y=self._y,
            yaw=self._yaw,
            vx=self._vx,
            vy=self._vy,
            yaw_rate=self._r,
            ax=self._ax,
            ay=self._ay,
            road_wheel_angle=0.5 * (dfl + dfr),
        )

    @property
    def wheel_speeds(self) -> tuple[float, float, float, float]:
        """Wheel spin speeds FL, FR, RL, RR [rad/s]."""
        return tuple(self._omega)  # type: ignore[return-value]

    def _ackermann(self, delta: float) -> tuple[float, float]:
        """Left and right front-wheel angles for mean steer ``delta`` (100 % Ackermann)."""
        c = self.params.chassis
        big_l = c.wheelbase
        td = math.tan(delta)
        half = 0.5 * c.track_front * td
        return math.atan(big_l * td / (big_l - half)), math.atan(big_l * td / (big_l + half))

    def _check_finite(self) -> None:
        values = (self._x, self._y, self._yaw, self._vx, self._vy, self._r, *self._omega,
                  self._delta)  # fmt: skip
        for name, value in zip(_STATE_NAMES, values, strict=True):
            if not math.isfinite(value):
                raise VehicleModelError(
                    f"{self.name}: state {name} became {value!r} at t = {self.t:.3f} s"
                )

    # -- one integration substep ------------------------------------------------------------
    def _substep(self, h: float, inputs: VehicleInputs) -> None:
        p = self.params
        c, st, wh = p.chassis, p.steering, p.wheel
        dt_, br, rs = p.drivetrain, p.brakes, p.resistance
        m, big_l = c.mass, c.wheelbase
        lf, lr, tf, tr = c.lf, c.lr, c.track_front, c.track_rear
        rad, iw, vmin, eps = wh.radius, wh.inertia, wh.slip_speed_min, wh.friction_omega_eps
        vx, vy, r, delta = self._vx, self._vy, self._r, self._delta
        om = self._omega

        # steering actuator and Ackermann angles
        dcmd = inputs.steering_wheel_angle / st.ratio
        dcmd = max(-st.max_angle, min(st.max_angle, dcmd))
        ddelta = max(-st.max_rate, min(st.max_rate, (dcmd - delta) / st.actuator_time_constant))
        dfl, dfr = self._ackermann(delta)

        # wheel loads: static + lagged longitudinal / lateral transfer
        mh = m * c.cog_height
        fzf = m * GRAVITY * lr / (2.0 * big_l)
        fzr = m * GRAVITY * lf / (2.0 * big_l)
        dlong = 0.5 * mh * self._ax_lt / big_l
        dlat_f = mh * self._ay_lt * c.roll_stiffness_front_share / tf
        dlat_r = mh * self._ay_lt * (1.0 - c.roll_stiffness_front_share) / tr
        loads = (fzf - dlong - dlat_f, fzf - dlong + dlat_f,
                 fzr + dlong - dlat_r, fzr + dlong + dlat_r)  # fmt: skip

        # drive, brake and drag torques per wheel
        acc, brk = inputs.accel_pedal, inputs.brake_pedal
        omega_drive = max(0.5 * (om[2] + om[3]), dt_.power_omega_min)
        drive = acc * min(dt_.max_wheel_torque, dt_.max_power / omega_drive)
        drive_f = 0.5 * drive * (1.0 - dt_.rear_drive_share)
        drive_r = 0.5 * drive * dt_.rear_drive_share
        brake_f = 0.5 * brk * br.max_torque * br.front_share
        brake_r = 0.5 * brk * br.max_torque * (1.0 - br.front_share)
        drag_r = 0.5 * dt_.drag_torque
        drives = (drive_f, drive_f, drive_r, drive_r)
        frictions = (brake_f, brake_f, brake_r + drag_r, brake_r + drag_r)

        # contact-point velocities (body frame) and steer angles per wheel
        vcx = (vx - 0.5 * tf * r, vx + 0.5 * tf * r, vx - 0.5 * tr * r, vx + 0.5 * tr * r)
        vyf, vyr = vy + lf * r, vy - lr * r
        vcy = (vyf, vyf, vyr, vyr)
        cos_d = (math.cos(dfl), math.cos(dfr), 1.0, 1.0)
        sin_d = (math.sin(dfl), math.sin(dfr), 0.0, 0.0)
        tyres = (self._tyre_f, self._tyre_f, self._tyre_r, self._tyre_r)

        fxb = [0.0, 0.0, 0.0, 0.0]
        fyb = [0.0, 0.0, 0.0, 0.0]
        for i in range(4):
            ci, si = cos_d[i], sin_d[i]
            vwx = vcx[i] * ci + vcy[i] * si
            vwy = vcy[i] * ci - vcx[i] * si
            vd = max(abs(vwx), vmin)
            w = om[i]
            fx, fy, kx = tyres[i].forces((rad * w - vwx) / vd, math.atan(-vwy / vd), loads[i])
            fxb[i] = fx * ci - fy * si
            fyb[i] = fx * si + fy * ci
            # linearly implicit Euler on the wheel spin (stiff at low speed)
            aw = abs(w) + eps
            torque = drives[i] - frictions[i] * w / aw - rad * fx
            jac = (rad * rad * kx / vd + frictions[i] * eps / (aw * aw)) / iw
            om[i] = w + h * (torque / iw) / (1.0 + h * jac)

        # body: forces, accelerations, explicit Euler on velocities
        f_aero = 0.5 * rs.air_density * rs.drag_coefficient * rs.frontal_area * vx * abs(vx)
        f_roll = rs.rolling_coefficient * m * GRAVITY * vx / (abs(vx) + rs.rolling_speed_eps)
        f_res = f_aero + f_roll
        ax = (fxb[0] + fxb[1] + fxb[2] + fxb[3] - f_res) / m
        ay = (fyb[0] + fyb[1] + fyb[2] + fyb[3]) / m
        mz = (lf * (fyb[0] + fyb[1]) - lr * (fyb[2] + fyb[3])
              + 0.5 * tf * (fxb[1] - fxb[0]) + 0.5 * tr * (fxb[3] - fxb[2]))  # fmt: skip
        tau_lt = c.load_transfer_time_constant
        self._ax_lt += h * (ax - self._ax_lt) / tau_lt
        self._ay_lt += h * (ay - self._ay_lt) / tau_lt
        self._ax, self._ay = ax, ay
        vx_new = vx + h * (ax + r * vy)
        vy_new = vy + h * (ay - r * vx)
        r_new = r + h * mz / c.yaw_inertia
        self._vx, self._vy, self._r = vx_new, vy_new, r_new
        self._delta = delta + h * ddelta
        # pose: semi-implicit Euler with the updated velocities
        cy, sy = math.cos(self._yaw), math.sin(self._yaw)
        self._x += h * (vx_new * cy - vy_new * sy)
        self._y += h * (vx_new * sy + vy_new * cy)
        self._yaw += h * r_new
