/*
 * The rough-path search (paper eqs. 5-10): the layer-by-layer relaxation, compiled form of
 * planner.dijkstra.relax_layers_numpy, and the backtrack, compiled form of
 * planner.dijkstra.backtrack. The same additions and comparisons in the same order, so the
 * same distances, predecessors and path to the last bit (built without floating-point
 * contraction or fast-math, see planner/compiled.py).
 *
 * Node (i, j) is the cell at station i, lateral index j (0 = leftmost). Cell (i, j) is
 * entered from (i - 1, j + m - k), m = 0 .. 2k, at the cost entry[j * (2k + 1) + m]; an
 * occupied cell cannot be entered. Among equal candidates the first m (the smallest
 * predecessor index) wins, as NumPy's argmin does.
 */
#include <math.h>
#include <stdint.h>

static void relax_layers(int64_t n_s, int64_t n_l, int64_t k, const uint8_t *occupied,
                         const double *entry, int64_t start, double *dist, int64_t *parent)
{
    const int64_t width = 2 * k + 1;
    for (int64_t j = 0; j < n_l; ++j) {
        dist[j] = INFINITY;
        parent[j] = -1;
    }
    dist[start] = 0.0;
    for (int64_t i = 1; i < n_s; ++i) {
        const double *before = dist + (i - 1) * n_l;
        const uint8_t *blocked = occupied + i * n_l;
        double *here = dist + i * n_l;
        int64_t *from = parent + i * n_l;
        for (int64_t j = 0; j < n_l; ++j) {
            double best = INFINITY;
            int64_t arg = 0;
            if (!blocked[j]) {
                const double *cost = entry + j * width;
                for (int64_t m = 0; m < width; ++m) {
                    const int64_t source = j + m - k;
                    if (source < 0 || source >= n_l) continue;
                    const double candidate = before[source] + cost[m];
                    if (candidate < best) {
                        best = candidate;
                        arg = m;
                    }
                }
            }
            here[j] = best;
            from[j] = isfinite(best) ? j + arg - k : -1;
        }
    }
}

/* Eqs. 9-10: from the first cell of the least distance at the last station follow the
 * predecessors back to station 0 into cells (n_s). Returns 0 when that cell is unreached
 * (no path; cells untouched), else 1. */
static int backtrack(int64_t n_s, int64_t n_l, const double *dist, const int64_t *parent,
                     int64_t *cells)
{
    const double *last = dist + (n_s - 1) * n_l;
    int64_t j = 0;
    for (int64_t m = 1; m < n_l; ++m) {
        if (last[m] < last[j]) j = m;
    }
    if (!isfinite(last[j])) return 0;
    for (int64_t i = n_s - 1; i >= 0; --i) {
        cells[i] = j;
        j = parent[i * n_l + j];
    }
    return 1;
}

/* The whole search: relax_layers, then backtrack. Returns whether a path was found. */
int layered_search(int64_t n_s, int64_t n_l, int64_t k, const uint8_t *occupied,
                   const double *entry, int64_t start, double *dist, int64_t *parent,
                   int64_t *cells)
{
    relax_layers(n_s, n_l, k, occupied, entry, start, dist, parent);
    return backtrack(n_s, n_l, dist, parent, cells);
}
