/* Two-track model of the BMW-5-like car in C99: the same equations and integration scheme
 * as vehicle/twotrack_equations.py (see its docstrings for the derivation): Magic Formula
 * tyres with load-dependent peak and PAC2002 cosine-weighted combined slip, quasi-static
 * load transfer with lagged accelerations, Ackermann steering behind a first-order
 * rate-limited actuator, RWD drive with torque and power limits and traction control,
 * brakes with ABS, drag and rolling resistance. Explicit Euler on body velocities,
 * semi-implicit Euler on the pose, linearly implicit Euler on the wheel spins.
 */
#include <math.h>
#include <stddef.h>

#include "bmw5_model.h"
#include "bmw5_params.h"

Bmw5Params bmw5_default_params(void) {
    const Bmw5Params p = BMW5_DEFAULT_PARAMS;
    return p;
}

static double clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

/* Combined-slip Magic Formula forces of one tyre with nominal load fz0 (tyre_forces in
 * vehicle/twotrack_equations.py). */
static void tyre_forces(const Bmw5Tyre *t, double fz0, double kappa, double alpha, double fz,
                        double *fx_out, double *fy_out, double *slope_out) {
    double dfz, cx, dx, bx, bk, phx, thx, fx0, dphx, dfx0, cy, dy, ky, by, ba, fy0;
    double bxa, gxa, byk, gyk, slope;
    if (fz <= 0.0) {
        *fx_out = 0.0;
        *fy_out = 0.0;
        *slope_out = 0.0;
        return;
    }
    dfz = (fz - fz0) / fz0;
    cx = t->p_cx1;
    dx = t->mu_scale * (t->p_dx1 + t->p_dx2 * dfz) * fz;
    bx = t->p_kx1 * fz / (cx * dx);
    bk = bx * kappa;
    phx = bk - t->p_ex1 * (bk - atan(bk));
    thx = cx * atan(phx);
    fx0 = dx * sin(thx);
    dphx = bx - t->p_ex1 * (bx - bx / (1.0 + bk * bk));
    dfx0 = dx * cos(thx) * cx / (1.0 + phx * phx) * dphx;
    cy = t->p_cy1;
    dy = t->mu_scale * (t->p_dy1 + t->p_dy2 * dfz) * fz;
    ky = t->cornering_stiffness / sin(2.0 * atan(1.0 / t->p_ky2)) *
         sin(2.0 * atan(fz / (t->p_ky2 * fz0)));
    by = ky / (cy * dy);
    ba = by * alpha;
    fy0 = dy * sin(cy * atan(ba - t->p_ey1 * (ba - atan(ba))));
    bxa = t->r_bx1 / sqrt(1.0 + (t->r_bx2 * kappa) * (t->r_bx2 * kappa));
    gxa = cos(t->r_cx1 * atan(bxa * alpha));
    byk = t->r_by1 / sqrt(1.0 + (t->r_by2 * alpha) * (t->r_by2 * alpha));
    gyk = cos(t->r_cy1 * atan(byk * kappa));
    slope = gxa * dfx0;
    *fx_out = gxa * fx0;
    *fy_out = gyk * fy0;
    *slope_out = slope > 0.0 ? slope : 0.0;
}

/* Torque limit of one ABS / TCS channel after a substep (modulated_limit in
 * vehicle/twotrack_equations.py): dump while the slip is above slip_high and not falling,
 * hold while it falls or lies in the band, re-apply below slip_low, release once the limit
 * reaches the command. */
static double modulated_limit(double limit, double command, double slip, double slip_before,
                              double slip_high, double slip_low, double rate_down,
                              double rate_up, double released, double h) {
    const double got = limit < command ? limit : command;
    if (slip > slip_high) {
        if (slip < slip_before) return got;
        return got - h * rate_down > 0.0 ? got - h * rate_down : 0.0;
    }
    if (limit >= command) return released;
    if (slip > slip_low) return limit;
    return limit + h * rate_up;
}

static double brake_full_front(const Bmw5Params *p) {
    return 0.5 * 1.0 * p->brakes.max_torque * p->brakes.front_share;
}

static double brake_full_rear(const Bmw5Params *p) {
    return 0.5 * 1.0 * p->brakes.max_torque * (1.0 - p->brakes.front_share);
}

static void ackermann(const Bmw5Params *p, double delta, double *dfl, double *dfr) {
    const double big_l = p->chassis.lf + p->chassis.lr;
    const double td = tan(delta);
    const double half = 0.5 * p->chassis.track_front * td;
    *dfl = atan(big_l * td / (big_l - half));
    *dfr = atan(big_l * td / (big_l + half));
}

void bmw5_reset(Bmw5State *s, const Bmw5Params *p, double x0, double y0, double yaw0,
                double vx0) {
    int i;
    const double omega = vx0 / p->wheel.radius;
    s->x = x0;
    s->y = y0;
    s->yaw = yaw0;
    s->vx = vx0;
    s->vy = 0.0;
    s->r = 0.0;
    for (i = 0; i < 4; ++i) s->omega[i] = omega;
    s->delta = 0.0;
    s->ax = s->ay = s->ax_lt = s->ay_lt = 0.0;
    s->brake_limit[0] = s->brake_limit[1] = brake_full_front(p);
    s->brake_limit[2] = s->brake_limit[3] = brake_full_rear(p);
    s->drive_limit = p->drivetrain.max_wheel_torque;
    for (i = 0; i < 5; ++i) s->slip_before[i] = 0.0;
}

double bmw5_road_wheel_angle(const Bmw5State *s, const Bmw5Params *p) {
    double dfl, dfr;
    ackermann(p, s->delta, &dfl, &dfr);
    return 0.5 * (dfl + dfr);
}

void bmw5_substep(Bmw5State *s, const Bmw5Params *p, double h, double steering_wheel_angle,
                  double accel_pedal, double brake_pedal) {
    const Bmw5Chassis *c = &p->chassis;
    const Bmw5Steering *st = &p->steering;
    const Bmw5Wheel *wh = &p->wheel;
    const Bmw5Drivetrain *dtr = &p->drivetrain;
    const Bmw5Brakes *br = &p->brakes;
    const Bmw5Resistance *rs = &p->resistance;
    const double m = c->mass, big_l = c->lf + c->lr;
    const double lf = c->lf, lr = c->lr, tf = c->track_front, tr = c->track_rear;
    const double rad = wh->radius, iw = wh->inertia, vmin = wh->slip_speed_min;
    const double eps = wh->friction_omega_eps;
    const double vx = s->vx, vy = s->vy, r = s->r, delta = s->delta;
    const double fz0f = m * BMW5_GRAVITY * lr / (2.0 * big_l);
    const double fz0r = m * BMW5_GRAVITY * lf / (2.0 * big_l);
    double dcmd, ddelta, dfl, dfr, mh, dlong, dlat_f, dlat_r, omega_drive, drive;
    double drive_f, drive_r, brake_f, brake_r, drag_r, vyf, vyr, f_res, ax, ay, mz;
    double vx_new, vy_new, r_new, cyaw, syaw;
    double loads[4], drives[4], frictions[4], brakes[4], full[4], vcx[4], vcy[4];
    double cos_d[4], sin_d[4], vwx[4], vd[4], kappa[4], alpha[4], fxb[4], fyb[4];
    int i;

    /* steering actuator and Ackermann angles */
    dcmd = clamp(steering_wheel_angle / st->ratio, -st->max_angle, st->max_angle);
    ddelta = clamp((dcmd - delta) / st->actuator_time_constant, -st->max_rate, st->max_rate);
    ackermann(p, delta, &dfl, &dfr);

    /* wheel loads: static + lagged longitudinal / lateral transfer */
    mh = m * c->cog_height;
    dlong = 0.5 * mh * s->ax_lt / big_l;
    dlat_f = mh * s->ay_lt * c->roll_stiffness_front_share / tf;
    dlat_r = mh * s->ay_lt * (1.0 - c->roll_stiffness_front_share) / tr;
    loads[0] = fz0f - dlong - dlat_f;
    loads[1] = fz0f - dlong + dlat_f;
    loads[2] = fz0r + dlong - dlat_r;
    loads[3] = fz0r + dlong + dlat_r;

    /* contact-point velocities (wheel frame) and slips per wheel, at the substep's start */
    vcx[0] = vx - 0.5 * tf * r;
    vcx[1] = vx + 0.5 * tf * r;
    vcx[2] = vx - 0.5 * tr * r;
    vcx[3] = vx + 0.5 * tr * r;
    vyf = vy + lf * r;
    vyr = vy - lr * r;
    vcy[0] = vcy[1] = vyf;
    vcy[2] = vcy[3] = vyr;
    cos_d[0] = cos(dfl);
    cos_d[1] = cos(dfr);
    sin_d[0] = sin(dfl);
    sin_d[1] = sin(dfr);
    cos_d[2] = cos_d[3] = 1.0;
    sin_d[2] = sin_d[3] = 0.0;
    for (i = 0; i < 4; ++i) {
        const double vwy = vcy[i] * cos_d[i] - vcx[i] * sin_d[i];
        vwx[i] = vcx[i] * cos_d[i] + vcy[i] * sin_d[i];
        vd[i] = fabs(vwx[i]) > vmin ? fabs(vwx[i]) : vmin;
        kappa[i] = (rad * s->omega[i] - vwx[i]) / vd[i];
        alpha[i] = atan(-vwy / vd[i]);
    }

    /* drive torque (pedal, torque and power limits) under the TCS limit */
    omega_drive = 0.5 * (s->omega[2] + s->omega[3]);
    if (omega_drive < dtr->power_omega_min) omega_drive = dtr->power_omega_min;
    drive = dtr->max_power / omega_drive;
    if (drive > dtr->max_wheel_torque) drive = dtr->max_wheel_torque;
    drive *= accel_pedal;
    if (p->tcs.enabled != 0.0) {
        double drive_slip = -1.0;
        if (dtr->rear_drive_share > 0.0) drive_slip = kappa[2] > kappa[3] ? kappa[2] : kappa[3];
        if (dtr->rear_drive_share < 1.0) {
            if (kappa[0] > drive_slip) drive_slip = kappa[0];
            if (kappa[1] > drive_slip) drive_slip = kappa[1];
        }
        s->drive_limit = modulated_limit(
            s->drive_limit, drive, drive_slip, s->slip_before[4], p->tcs.slip_cut,
            p->tcs.slip_restore, p->tcs.cut_rate * dtr->max_wheel_torque,
            p->tcs.restore_rate * dtr->max_wheel_torque, dtr->max_wheel_torque, h);
        if (s->drive_limit < drive) drive = s->drive_limit;
        s->slip_before[4] = drive_slip;
    }
    drive_f = 0.5 * drive * (1.0 - dtr->rear_drive_share);
    drive_r = 0.5 * drive * dtr->rear_drive_share;

    /* brake torques (pedal under the ABS limits) and driveline drag */
    brake_f = 0.5 * brake_pedal * br->max_torque * br->front_share;
    brake_r = 0.5 * brake_pedal * br->max_torque * (1.0 - br->front_share);
    drag_r = 0.5 * dtr->drag_torque;
    brakes[0] = brakes[1] = brake_f;
    brakes[2] = brakes[3] = brake_r;
    full[0] = full[1] = brake_full_front(p);
    full[2] = full[3] = brake_full_rear(p);
    for (i = 0; i < 4; ++i) {
        double brake = brakes[i];
        if (p->abs.enabled != 0.0) {
            double limit = full[i];
            if (fabs(vwx[i]) > p->abs.min_speed) {
                limit = modulated_limit(s->brake_limit[i], brake, -kappa[i], s->slip_before[i],
                                        p->abs.slip_dump, p->abs.slip_reapply,
                                        p->abs.dump_rate * full[i],
                                        p->abs.reapply_rate * full[i], full[i], h);
            }
            s->brake_limit[i] = limit;
            s->slip_before[i] = -kappa[i];
            if (limit < brake) brake = limit;
        }
        frictions[i] = i >= 2 ? brake + drag_r : brake;
    }
    drives[0] = drives[1] = drive_f;
    drives[2] = drives[3] = drive_r;

    /* tyre forces (body frame) and the wheel spins */
    for (i = 0; i < 4; ++i) {
        const double ci = cos_d[i], si = sin_d[i];
        const double w = s->omega[i];
        const double aw = fabs(w) + eps;
        double fx, fy, kx, torque, jac;
        tyre_forces(i < 2 ? &p->front_tyre : &p->rear_tyre, i < 2 ? fz0f : fz0r, kappa[i],
                    alpha[i], loads[i], &fx, &fy, &kx);
        fxb[i] = fx * ci - fy * si;
        fyb[i] = fx * si + fy * ci;
        /* linearly implicit Euler on the wheel spin (stiff at low speed) */
        torque = drives[i] - frictions[i] * w / aw - rad * fx;
        jac = (rad * rad * kx / vd[i] + frictions[i] * eps / (aw * aw)) / iw;
        s->omega[i] = w + h * (torque / iw) / (1.0 + h * jac);
    }

    /* body: forces, accelerations, explicit Euler on velocities */
    f_res = 0.5 * rs->air_density * rs->drag_coefficient * rs->frontal_area * vx * fabs(vx) +
            rs->rolling_coefficient * m * BMW5_GRAVITY * vx / (fabs(vx) + rs->rolling_speed_eps);
    ax = (fxb[0] + fxb[1] + fxb[2] + fxb[3] - f_res) / m;
    ay = (fyb[0] + fyb[1] + fyb[2] + fyb[3]) / m;
    mz = lf * (fyb[0] + fyb[1]) - lr * (fyb[2] + fyb[3]) + 0.5 * tf * (fxb[1] - fxb[0]) +
         0.5 * tr * (fxb[3] - fxb[2]);
    s->ax_lt += h * (ax - s->ax_lt) / c->load_transfer_time_constant;
    s->ay_lt += h * (ay - s->ay_lt) / c->load_transfer_time_constant;
    s->ax = ax;
    s->ay = ay;
    vx_new = vx + h * (ax + r * vy);
    vy_new = vy + h * (ay - r * vx);
    r_new = r + h * mz / c->yaw_inertia;
    s->vx = vx_new;
    s->vy = vy_new;
    s->r = r_new;
    s->delta = delta + h * ddelta;
    /* pose: semi-implicit Euler with the updated velocities */
    cyaw = cos(s->yaw);
    syaw = sin(s->yaw);
    s->x += h * (vx_new * cyaw - vy_new * syaw);
    s->y += h * (vx_new * syaw + vy_new * cyaw);
    s->yaw += h * r_new;
}

const char *bmw5_first_non_finite(const Bmw5State *s) {
    static const char *const names[] = {"x",        "y",        "yaw",      "vx",
                                        "vy",       "yaw_rate", "omega_fl", "omega_fr",
                                        "omega_rl", "omega_rr", "delta"};
    const double values[] = {s->x,        s->y,        s->yaw,      s->vx,
                             s->vy,       s->r,        s->omega[0], s->omega[1],
                             s->omega[2], s->omega[3], s->delta};
    size_t i;
    for (i = 0; i < sizeof(values) / sizeof(values[0]); ++i) {
        if (!isfinite(values[i])) return names[i];
    }
    return NULL;
}
