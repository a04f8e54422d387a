/*
 * The corridor's kernels (paper eqs. 11-16), compiled forms of NumPy functions in
 * planner/corridor.py, each doing the same floating-point operations in the same order
 * (built without floating-point contraction or fast-math, see planner/compiled.py):
 *
 *   lane_span         - the lane range of planner.corridor.lane_corridor_numpy
 *   rate_limited      - the recurrence of planner.corridor.rate_limited_bounds
 *                       (limit_outward = True)
 *   cut_by_obstacles  - planner.corridor.cut_by_obstacles_numpy, with the boxes of
 *                       planner.obstacles.boxes_along_path and the overlap of
 *                       planner.occupancy.station_overlap
 *
 * NumPy's maximum / minimum / max / min propagate NaN and its argmin / argmax return the
 * first index (a NaN counting as the smallest value): nan_max, nan_min (boxes.h) and the
 * loops below do the same.
 */
#include <stddef.h>
#include <stdint.h>

#include "boxes.h"

/*
 * lo_lane[i] / hi_lane[i]: the smallest / largest lane[j] over the samples j with
 * -reach <= sample_s[j] - stations[i] <= far, joined with own[i] (count / -1 when none).
 */
void lane_span(int64_t n, const double *stations, int64_t m, const double *sample_s,
               const int64_t *lane, const int64_t *own, double reach, double far,
               int64_t count, int64_t *lo_lane, int64_t *hi_lane)
{
    for (int64_t i = 0; i < n; ++i) {
        int64_t lo = count, hi = -1;
        for (int64_t j = 0; j < m; ++j) {
            const double ahead = sample_s[j] - stations[i];
            if (ahead >= -reach && ahead <= far) {
                if (lane[j] < lo) lo = lane[j];
                if (lane[j] > hi) hi = lane[j];
            }
        }
        lo_lane[i] = own[i] < lo ? own[i] : lo;
        hi_lane[i] = own[i] > hi ? own[i] : hi;
    }
}

/* Bounds from (low, high) at station 0 following l_min / l_max, each step moving by at most
 * reach[i] - reach[i - 1] either way. */
void rate_limited(int64_t n, const double *reach, const double *l_min, const double *l_max,
                  double low, double high, double *lo, double *hi)
{
    lo[0] = low;
    hi[0] = high;
    for (int64_t i = 1; i < n; ++i) {
        const double step = reach[i] - reach[i - 1];
        double a = low - step, b = low + step, v = l_min[i];
        low = v < a ? a : v > b ? b : v;
        a = high - step;
        b = high + step;
        v = l_max[i];
        high = v < a ? a : v > b ? b : v;
        lo[i] = low;
        hi[i] = high;
    }
}

/*
 * Cuts lo / hi (the constraint bounds) and ref_lo / ref_hi (the reference bounds) at the
 * n stations by the t targets, in place. rows (t x 6): s, l, length, width, vs, vl; goal_l,
 * lateral_speed (t): the prediction; seen (t, or NULL for all): the targets that may cut the
 * constraint. scratch: 6 n doubles.
 */
void cut_by_obstacles(int64_t n, const double *stations, const double *path_l, double ds,
                      int64_t t, const double *rows, const double *goal_l,
                      const double *lateral_speed, double ego_s, double speed,
                      double inflate_s, double inflate_l, double l_right, double l_left,
                      const uint8_t *seen, double slope, double release, double min_closing,
                      double *lo, double *hi, double *ref_lo, double *ref_hi, double *scratch)
{
    double *s_min = scratch, *s_max = scratch + n, *l_min = scratch + 2 * n;
    double *l_max = scratch + 3 * n, *taper = scratch + 4 * n;
    uint8_t *covered = (uint8_t *)(scratch + 5 * n);
    const double half = 0.5 * ds, held = 1.5 * ds + release;
    for (int64_t r = 0; r < t; ++r) {
        const double *row = rows + 6 * r;
        const double closing = fabs(1.0 - row[4] / speed);
        const double closing_at_least = nan_max(closing, min_closing);
        int met = 0;
        for (int64_t i = 0; i < n; ++i) {
            const box b = predicted_box(row, goal_l[r], lateral_speed[r], stations[i], ego_s,
                                        speed, inflate_s, inflate_l);
            s_min[i] = b.s_min;
            s_max[i] = b.s_max;
            l_min[i] = b.l_min;
            l_max[i] = b.l_max;
            const double gap = nan_max(nan_max(s_min[i] - stations[i], stations[i] - s_max[i]),
                                       0.0);
            taper[i] = slope * nan_max(gap / closing_at_least - held, 0.0);
            const int on_road = l_max[i] > l_right && l_min[i] < l_left;
            covered[i] = (stations[i] + half > s_min[i]) && (stations[i] - half < s_max[i])
                         && on_road && (seen == NULL || seen[r]);
            met |= covered[i];
        }
        int64_t nearest = 0;
        for (int64_t i = 1; i < n && !isnan(taper[nearest]); ++i)
            if (taper[i] < taper[nearest] || isnan(taper[i])) nearest = i;
        const int active = met || (l_max[nearest] > l_right && l_min[nearest] < l_left);
        /* eq. 13's side test over the stations where the target cuts (or its nearest) */
        int64_t first = -1, last = -1;
        for (int64_t i = 0; i < n; ++i) {
            if (covered[i] || (!met && i == nearest)) {
                if (first < 0) first = i;
                last = i;
            }
        }
        const double path = (path_l[first] + path_l[last]) / 2.0;
        const double at_first = 0.5 * (l_min[first] + l_max[first]);
        const double at_last = 0.5 * (l_min[last] + l_max[last]);
        const int left = path >= (at_first + at_last) / 2.0;
        if (!active) continue;
        for (int64_t i = 0; i < n; ++i) {
            if (left) {
                if (covered[i]) lo[i] = nan_max(lo[i], l_max[i]);
                ref_lo[i] = nan_max(ref_lo[i], l_max[i] - taper[i]);
            } else {
                if (covered[i]) hi[i] = nan_min(hi[i], l_min[i]);
                ref_hi[i] = nan_min(ref_hi[i], l_min[i] + taper[i]);
            }
        }
    }
}
