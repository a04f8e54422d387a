/*
 * The grid's occupancy (paper eq. 4), compiled form of planner.occupancy.GridBoxes' NumPy
 * path: planner.obstacles.boxes_along_path at the grid stations, station_overlap, the
 * targets seen on the road, and planner.occupancy.occupancy. The same floating-point
 * operations and comparisons (built without contraction or fast-math, see
 * planner/compiled.py).
 */
#include <stdint.h>

#include "boxes.h"

/*
 * The t targets' boxes at the n stations s (boxes: 4 x t x n, the s_min, s_max, l_min and
 * l_max blocks), whether each box overlaps its station's cell s +- ds/2 (overlap: t x n), and
 * whether some overlapping box of a target is on the road (seen: t).
 */
void grid_boxes(int64_t n, const double *s, double ds, int64_t t, const double *rows,
                const double *goal_l, const double *lateral_speed, double ego_s, double speed,
                double inflate_s, double inflate_l, double l_right, double l_left,
                double *boxes, uint8_t *overlap, uint8_t *seen)
{
    const double half = 0.5 * ds;
    const int64_t block = t * n;
    for (int64_t r = 0; r < t; ++r) {
        seen[r] = 0;
        for (int64_t i = 0; i < n; ++i) {
            const box b = predicted_box(rows + 6 * r, goal_l[r], lateral_speed[r], s[i], ego_s,
                                        speed, inflate_s, inflate_l);
            const int64_t at = r * n + i;
            boxes[at] = b.s_min;
            boxes[block + at] = b.s_max;
            boxes[2 * block + at] = b.l_min;
            boxes[3 * block + at] = b.l_max;
            overlap[at] = (s[i] + half > b.s_min) && (s[i] - half < b.s_max);
            seen[r] |= overlap[at] && b.l_max > l_right && b.l_min < l_left;
        }
    }
}

/* Eq. 4: occupied (n x m, zeroed by the caller) marks the cells (i, j) of lateral centres
 * l (m) and width dl that some box overlapping station i intersects, strictly. */
void grid_occupied(int64_t n, int64_t m, const double *l, double dl, int64_t t,
                   const double *boxes, const uint8_t *overlap, uint8_t *occupied)
{
    const double half = 0.5 * dl;
    const int64_t block = t * n;
    for (int64_t r = 0; r < t; ++r) {
        for (int64_t i = 0; i < n; ++i) {
            const int64_t at = r * n + i;
            if (!overlap[at]) continue;
            const double lo = boxes[2 * block + at], hi = boxes[3 * block + at];
            for (int64_t j = 0; j < m; ++j)
                if (l[j] + half > lo && l[j] - half < hi) occupied[i * m + j] = 1;
        }
    }
}
