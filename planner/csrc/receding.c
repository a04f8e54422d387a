/*
 * The receding horizon's regular steps (Algorithm 1, lines 5-10), compiled form of the
 * per-step solve of planner.mpc.receding_horizon with the DAQP back end
 * (planner.qp.DaqpBackend.solve):
 *
 *     shift = Mx x_k,  f = Fx x_k - f_ref[k]
 *     row bounds = bounds[k] - shift   (crossed bounds: stop)
 *     DAQP update (f, bounds, sense) and solve   (not optimal: stop)
 *     u_k = U[0],  x_{k+1} = A x_k + B u_k
 *
 * The three matrix-vector products are the BLAS call NumPy's ndarray.dot makes (cblas
 * dgemv, row major, no transpose; the caller passes NumPy's own BLAS function and checks
 * that it gives NumPy's bits), the subtractions and the state update are the same
 * operations in the same order as the NumPy form, and DAQP is called as the Python back end
 * calls it, on the same workspace: the same plans to the last bit. Steps the NumPy form
 * treats specially (the start state outside its first rows, crossed bounds, a failed solve
 * and what follows it) are left to it: the loop stops there and says why.
 */
#include <stdint.h>

enum { ROW_MAJOR = 101, NO_TRANS = 111 };
enum { DONE = 0, CROSSED = 1, FAILED = 2 };
enum { UPDATE_F_BOUNDS_SENSE = 4 | 8 | 16 };

/* DAQP's DAQPResult (planner/daqp_workspace.py declares the same) */
typedef struct {
    double *x;
    double *lam;
    double fval;
    double soft_slack;
    int exitflag;
    int iter;
    int nodes;
    double solve_time;
    double setup_time;
} daqp_result;

typedef int (*update_fn)(int mask, void *work, void *problem);
typedef void (*solve_fn)(daqp_result *result, void *work);
typedef void (*dgemv_fn)(int order, int trans, int64_t m, int64_t n, double alpha,
                         const double *a, int64_t lda, const double *x, int64_t incx,
                         double beta, double *y, int64_t incy);

typedef struct {
    update_fn update;
    solve_fn solve;
    dgemv_fn dgemv;
    void *work;         /* the DAQP workspace */
    void *problem;      /* its DAQPProblem, reading f, bupper, blower below */
    daqp_result *result;
    double *f;          /* the problem's f (n) */
    double *row_upper;  /* the problem's bupper and blower past the simple bounds (rows) */
    double *row_lower;
    int64_t n;          /* horizon = QP variables */
    int64_t rows;       /* rows of M */
    const double *A;    /* 3 x 3 */
    const double *B;    /* 3 */
    const double *Fx;   /* n x 3 */
    const double *Mx;   /* rows x 3 */
    double *shift;      /* rows, scratch */
    double *next;       /* 3, scratch */
} receding_kernel;

/*
 * Steps k = first .. n - 1 while they are regular. states (n + 1, 3) holds x_first on entry
 * and gets x_{k+1}; inputs (n) gets u_k; lower / upper (n, rows) are the steps' row bounds
 * before the shift, f_ref (n, n) the reference part of f. Returns the first step not done
 * (n when all are); *why is DONE, CROSSED (that step's bounds cross: DAQP not called) or
 * FAILED (its solve was not optimal: the workspace must be set up anew); *iterations gets
 * the DAQP iterations of every solve made, the failed one included.
 */
int64_t receding_steps(const receding_kernel *kr, int64_t first, double *states,
                       double *inputs, const double *lower, const double *upper,
                       const double *f_ref, int64_t *iterations, int64_t *why)
{
    const int64_t n = kr->n, rows = kr->rows;
    *iterations = 0;
    for (int64_t k = first; k < n; ++k) {
        const double *x = states + 3 * k;
        kr->dgemv(ROW_MAJOR, NO_TRANS, rows, 3, 1.0, kr->Mx, 3, x, 1, 0.0, kr->shift, 1);
        kr->dgemv(ROW_MAJOR, NO_TRANS, n, 3, 1.0, kr->Fx, 3, x, 1, 0.0, kr->f, 1);
        const double *ref = f_ref + k * n;
        for (int64_t i = 0; i < n; ++i) kr->f[i] = kr->f[i] - ref[i];
        const double *lo = lower + k * rows, *up = upper + k * rows;
        int crossed = 0;
        for (int64_t i = 0; i < rows; ++i) {
            kr->row_upper[i] = up[i] - kr->shift[i];
            kr->row_lower[i] = lo[i] - kr->shift[i];
            crossed |= kr->row_lower[i] > kr->row_upper[i];
        }
        if (crossed) {
            *why = CROSSED;
            return k;
        }
        kr->update(UPDATE_F_BOUNDS_SENSE, kr->work, kr->problem);
        kr->solve(kr->result, kr->work);
        *iterations += kr->result->iter;
        if (kr->result->exitflag != 1) {
            *why = FAILED;
            return k;
        }
        const double u = kr->result->x[0];
        inputs[k] = u;
        kr->dgemv(ROW_MAJOR, NO_TRANS, 3, 3, 1.0, kr->A, 3, x, 1, 0.0, kr->next, 1);
        double *after = states + 3 * (k + 1);
        for (int i = 0; i < 3; ++i) after[i] = kr->next[i] + kr->B[i] * u;
    }
    *why = DONE;
    return n;
}
