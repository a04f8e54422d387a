/* Two-track model of the BMW-5-like car: the equations of vehicle/twotrack.py in C99.
 *
 * The parameter values are not written here: the build generates "bmw5_params.h" from the
 * Python parameter record (vehicle/params.py), which defines BMW5_GRAVITY and the
 * designated initialiser BMW5_DEFAULT_PARAMS for Bmw5Params. Field names mirror the
 * Python record field by field.
 */
#ifndef BMW5_MODEL_H
#define BMW5_MODEL_H

typedef struct {
    double mass, yaw_inertia, lf, lr, track_front, track_rear, cog_height;
    double roll_stiffness_front_share, load_transfer_time_constant;
} Bmw5Chassis;

typedef struct {
    double ratio, actuator_time_constant, max_rate, max_angle;
} Bmw5Steering;

typedef struct {
    double cornering_stiffness, p_ky2, p_cy1, p_dy1, p_dy2, p_ey1;
    double p_cx1, p_dx1, p_dx2, p_ex1, p_kx1;
    double r_bx1, r_bx2, r_cx1, r_by1, r_by2, r_cy1, mu_scale;
} Bmw5Tyre;

typedef struct {
    double radius, inertia, slip_speed_min, friction_omega_eps;
} Bmw5Wheel;

typedef struct {
    double max_wheel_torque, max_power, power_omega_min, drag_torque, rear_drive_share;
} Bmw5Drivetrain;

typedef struct {
    double max_torque, front_share;
} Bmw5Brakes;

typedef struct {
    double enabled, slip_dump, slip_reapply, dump_rate, reapply_rate, min_speed;
} Bmw5Abs;

typedef struct {
    double enabled, slip_cut, slip_restore, cut_rate, restore_rate;
} Bmw5Tcs;

typedef struct {
    double drag_coefficient, frontal_area, air_density, rolling_coefficient, rolling_speed_eps;
} Bmw5Resistance;

typedef struct {
    double length, width, front_overhang;
} Bmw5Body;

typedef struct {
    Bmw5Chassis chassis;
    Bmw5Steering steering;
    Bmw5Tyre front_tyre;
    Bmw5Tyre rear_tyre;
    Bmw5Wheel wheel;
    Bmw5Drivetrain drivetrain;
    Bmw5Brakes brakes;
    Bmw5Abs abs;
    Bmw5Tcs tcs;
    Bmw5Resistance resistance;
    Bmw5Body body;
} Bmw5Params;

/* Continuous states, the accelerations of the last substep (outputs ax, ay) and the ABS /
 * TCS controller states (vehicle/twotrack_equations.py: modulated_limit). */
typedef struct {
    double x, y, yaw, vx, vy, r;
    double omega[4]; /* FL, FR, RL, RR [rad/s] */
    double delta;    /* mean road-wheel angle of the steering actuator [rad] */
    double ax, ay, ax_lt, ay_lt;
    double brake_limit[4]; /* ABS brake-torque limits FL, FR, RL, RR [N m] */
    double drive_limit;    /* TCS drive-torque limit [N m] */
    double slip_before[5]; /* channel slips one substep earlier: -kappa FL..RR, drive slip */
} Bmw5State;

/* Default parameter set (from the generated header). */
Bmw5Params bmw5_default_params(void);

/* Start at (x0, y0, yaw0) rolling at vx0 with free-rolling wheels. */
void bmw5_reset(Bmw5State *s, const Bmw5Params *p, double x0, double y0, double yaw0,
                double vx0);

/* One integration substep of length h [s] with the inputs held. */
void bmw5_substep(Bmw5State *s, const Bmw5Params *p, double h, double steering_wheel_angle,
                  double accel_pedal, double brake_pedal);

/* Mean of the two Ackermann front-wheel angles [rad]. */
double bmw5_road_wheel_angle(const Bmw5State *s, const Bmw5Params *p);

/* Name of the first non-finite state, or NULL when all are finite. */
const char *bmw5_first_non_finite(const Bmw5State *s);

#endif
