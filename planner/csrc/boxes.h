/*
 * What the corridor and grid kernels share: NumPy's NaN-propagating maximum / minimum and
 * sign, and a target's box at the ego's arrival time at a station (eqs. 2-3), compiled form
 * of planner.obstacles.arrival_times, Prediction.centres and boxes_along_path: the same
 * floating-point operations in the same order.
 */
#ifndef PLANNER_BOXES_H
#define PLANNER_BOXES_H

#include <math.h>

/* numpy.maximum / numpy.minimum: a NaN on either side gives NaN */
static inline double nan_max(double a, double b) { return (a >= b || isnan(a)) ? a : b; }
static inline double nan_min(double a, double b) { return (a <= b || isnan(a)) ? a : b; }

/* numpy.sign: 1, -1, 0 (for both zeros) or NaN */
static inline double nan_sign(double x)
{
    return x > 0.0 ? 1.0 : x < 0.0 ? -1.0 : x == 0.0 ? 0.0 : x;
}

typedef struct {
    double s_min, s_max, l_min, l_max;
} box;

/*
 * The box of the target with row (s, l, length, width, vs, vl), goal_l and lateral_speed
 * when the ego, at ego_s with arrival speed `speed`, reaches `station`; half-sizes grown by
 * inflate_s / inflate_l.
 */
static inline box predicted_box(const double *row, double goal_l, double lateral_speed,
                                double station, double ego_s, double speed, double inflate_s,
                                double inflate_l)
{
    const double time = (station - ego_s) / speed;
    const double l = row[1];
    const double step = nan_min(lateral_speed * time, fabs(goal_l - l));
    const double s_c = row[0] + row[4] * time, l_c = l + nan_sign(goal_l - l) * step;
    const double half_len = 0.5 * row[2] + inflate_s, half_wid = 0.5 * row[3] + inflate_l;
    const box b = {s_c - half_len, s_c + half_len, l_c - half_wid, l_c + half_wid};
    return b;
}

#endif
