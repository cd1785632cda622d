/* The master's CVODE callbacks (orchestrator/native.py loads them with ctypes): built at install time as
 * orchestrator.ext.cvode_callbacks (pyproject.toml). */
#define _POSIX_C_SOURCE 199309L /* clock_gettime under -std=c99 */
#include <math.h>
#include <stddef.h>
#include <time.h>

#include "beacon.h"
#include "cstruct.h"
typedef int (*set_time_fn)(void *, double);
typedef int (*vector_fn)(void *, double *, size_t);
typedef double *(*data_fn)(void *);
typedef int (*count_fn)(void *, long *);
typedef long long sunindex; /* sunindextype of FMPy's SUNDIALS build */
typedef sunindex (*getrf_fn)(double **, sunindex, sunindex, sunindex *);
typedef void (*getrs_fn)(double **, sunindex, sunindex *, double *);
typedef void (*matvec_fn)(double **, double *, double *, sunindex, sunindex);

/* The linear solver's content: the Newton matrix without the states that need no LU (see form). */
/* n states; nr in the LU ("rest"); nd solved from their own row ("diagonal"). data: N_VGetArrayPointer;
   getrf, getrs, matvec: SUNDlsMat_denseGETRF, SUNDlsMat_denseGETRS, SUNDlsMat_denseMatvec. full: 1 when
   SUNDIALS' own dense solver is used instead, with all of A. */
#define REDUCED_FIELDS(F, A) \
    F(sunindex, n, 'q') \
    F(sunindex, nr, 'q') \
    F(sunindex, nd, 'q') \
    F(data_fn, data, 'p') \
    F(getrf_fn, getrf, 'p') \
    F(getrs_fn, getrs, 'p') \
    F(matvec_fn, matvec, 'p') \
    F(sunindex *, rest, 'p') \
    F(sunindex *, diag, 'p') \
    F(sunindex *, pivots, 'p') \
    F(double *, packed, 'p') \
    F(double *, below, 'p') \
    F(double *, diag_values, 'p') \
    F(double *, work, 'p') \
    F(double *, product, 'p') \
    F(double **, columns, 'p') \
    F(double **, below_columns, 'p') \
    F(sunindex, last_flag, 'q') \
    F(long, setups, 'l') \
    F(long, solves, 'l') \
    F(long, rest_sum, 'l') \
    F(int, full, 'i')
CSTRUCT_DECLARE(Reduced, REDUCED_FIELDS)

/* data: N_VGetArrayPointer. discrete: no states (FMPy's dummy state with a zero derivative).
   failed_function: 0 none, 1 SetTime, 2 SetContinuousStates, 3 GetDerivatives, 4 GetEventIndicators.
   timing: 1 adds up the wall time of the calls (for the benchmarks). The Newton matrix (see keep_serves,
   difference_quotient and form): num_steps CVodeGetNumSteps; num_nls_fails CVodeGetNumNonlinSolvConvFails
   (failed solves since the last (re)start); solve_fails SUNNonlinSolGetNumConvFails_Newton (failures within
   the current solve); matrix_data SUNDenseMatrix_Data; nominal: the states' nominal values, the increments'
   scale; kept: the Jacobian, column-major like the dense matrix; coupled: per column of kept, something off
   the diagonal; steps_base: CVODE's steps before the last restart (it counts from 0 after CVodeReInit);
   kept_at: steps (with steps_base) when kept was computed; max_age: steps over which a kept Jacobian may
   serve. */
#define CONTEXT_FIELDS(F, A) \
    F(void *, component, 'p') \
    F(set_time_fn, set_time, 'p') \
    F(vector_fn, set_x, 'p') \
    F(vector_fn, get_dx, 'p') \
    F(vector_fn, get_z, 'p') \
    F(data_fn, data, 'p') \
    F(size_t, nx, 'z') \
    F(size_t, nz, 'z') \
    F(int, discrete, 'i') \
    F(int, failed_function, 'i') \
    F(int, failed_status, 'i') \
    F(long, rhs_calls, 'l') \
    F(long, root_calls, 'l') \
    F(int, timing, 'i') \
    F(double, rhs_seconds, 'd') \
    F(double, root_seconds, 'd') \
    F(void *, cvode_mem, 'p') \
    F(void *, nls, 'p') \
    F(count_fn, num_steps, 'p') \
    F(count_fn, num_nls_fails, 'p') \
    F(count_fn, solve_fails, 'p') \
    F(data_fn, matrix_data, 'p') \
    F(double *, nominal, 'p') \
    F(double *, kept, 'p') \
    F(int *, coupled, 'p') \
    F(int, have_kept, 'i') \
    F(long, steps_base, 'l') \
    F(long, kept_at, 'l') \
    F(long, max_age, 'l') \
    F(long, jac_calls, 'l') \
    F(long, jac_computed, 'l') \
    F(Reduced *, linear, 'p')
CSTRUCT_DECLARE(Context, CONTEXT_FIELDS)

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The FMI calls, each marked in the beacon (beacon.h) while it runs. */
static int marked_time(Context *c, set_time_fn f, double t) {
    int s;
    beacon_enter(c->component, B_SET_TIME, t);
    s = f(c->component, t);
    beacon_leave();
    return s;
}

static int marked_vector(Context *c, vector_fn f, long code, double *values, size_t n) {
    int s;
    beacon_enter_at(c->component, code);
    s = f(c->component, values, n);
    beacon_leave();
    return s;
}

static int fail(Context *c, int function, int status) {
    c->failed_function = function;
    c->failed_status = status;
    return -1;
}

static int rhs(Context *c, double t, void *y, void *ydot) {
    int s;
    s = marked_time(c, c->set_time, t);
    if (s > 1) return fail(c, 1, s);
    if (c->discrete) {
        c->data(ydot)[0] = 0.0;
        return 0;
    }
    s = marked_vector(c, c->set_x, B_SET_CONTINUOUS_STATES, c->data(y), c->nx);
    if (s > 1) return fail(c, 2, s);
    s = marked_vector(c, c->get_dx, B_GET_DERIVATIVES, c->data(ydot), c->nx);
    if (s > 1) return fail(c, 3, s);
    return 0;
}

static int root(Context *c, double t, void *y, double *gout) {
    int s;
    s = marked_time(c, c->set_time, t);
    if (s > 1) return fail(c, 1, s);
    if (!c->discrete) {
        s = marked_vector(c, c->set_x, B_SET_CONTINUOUS_STATES, c->data(y), c->nx);
        if (s > 1) return fail(c, 2, s);
    }
    s = marked_vector(c, c->get_z, B_GET_EVENT_INDICATORS, gout, c->nz);
    if (s > 1) return fail(c, 4, s);
    return 0;
}

int orchestrator_rhs(double t, void *y, void *ydot, void *user_data) {
    Context *c = (Context *)user_data;
    double t0;
    int s;
    c->rhs_calls++;
    if (!c->timing) return rhs(c, t, y, ydot);
    t0 = now();
    s = rhs(c, t, y, ydot);
    c->rhs_seconds += now() - t0;
    return s;
}

int orchestrator_root(double t, void *y, double *gout, void *user_data) {
    Context *c = (Context *)user_data;
    double t0;
    int s;
    c->root_calls++;
    if (!c->timing) return root(c, t, y, gout);
    t0 = now();
    s = root(c, t, y, gout);
    c->root_seconds += now() - t0;
    return s;
}

/* One pass of MePlant.advance's loop that integrates, with the FMI calls the Python pass makes,
   in its order: fmi2GetContinuousStates, CVode to target (stopping there), fmi2SetContinuousStates, fmi2SetTime
   (target, or the root's time), fmi2CompletedIntegratorStep (when the model needs it), and without a root
   fmi2GetEventIndicators into z_now, compared with z_prev by the sign test z > 0. When that reached end (the
   interval's end; NaN when a time event is due there) with nothing to handle, also advance's last call
   (fmi2SetTime(end) again) and finished = 1.
   Returns 0, or -1 when an FMI call failed (the context's failed_function and failed_status say which) or
   CVode returned a failure (flag < 0); what happened is in the pass. */
typedef int (*completed_fn)(void *, int, int *, int *);
typedef int (*stop_time_fn)(void *, double);
typedef int (*cvode_fn)(void *, double, void *, double *, int);
typedef int (*reinit_fn)(void *, double, void *);

/* x: CVODE's state vector; normal, root_return: CV_NORMAL, CV_ROOT_RETURN; get_nominals, reinit, abstol, rtol:
   for orchestrator_input_restart. The results: flag (CVode's), time (reached), what happened. */
#define PASS_FIELDS(F, A) \
    F(Context *, context, 'p') \
    F(vector_fn, get_x, 'p') \
    F(completed_fn, completed, 'p') \
    F(stop_time_fn, set_stop_time, 'p') \
    F(cvode_fn, cvode, 'p') \
    F(void *, x, 'p') \
    F(double *, z_now, 'p') \
    F(double *, z_prev, 'p') \
    F(int, needs_completed, 'i') \
    F(int, normal, 'i') \
    F(int, root_return, 'i') \
    F(vector_fn, get_nominals, 'p') \
    F(reinit_fn, reinit, 'p') \
    F(double *, abstol, 'p') \
    F(double, rtol, 'd') \
    F(int, flag, 'i') \
    F(double, time, 'd') \
    F(int, root, 'i') \
    F(int, enter, 'i') \
    F(int, terminate, 'i') \
    F(int, crossed, 'i') \
    F(int, finished, 'i')
CSTRUCT_DECLARE(Pass, PASS_FIELDS)

#define CSTRUCT_OF Reduced
static const FieldInfo reduced_fields[] = {CSTRUCT_FIELDS_INFO(REDUCED_FIELDS)};
#undef CSTRUCT_OF
#define CSTRUCT_OF Context
static const FieldInfo context_fields[] = {CSTRUCT_FIELDS_INFO(CONTEXT_FIELDS)};
#undef CSTRUCT_OF
#define CSTRUCT_OF Pass
static const FieldInfo pass_fields[] = {CSTRUCT_FIELDS_INFO(PASS_FIELDS)};
#undef CSTRUCT_OF

/* The beacon every FMI call marks (beacon.h), NULL for none. */
void orchestrator_set_beacon(void *address) { beacon = (volatile Beacon *)address; }

/* The description of Reduced, Context and Pass (cstruct.h) into out; returns the length it needs. */
long orchestrator_describe(char *out, long size) {
    static const StructInfo structs[] = {CSTRUCT_INFO(Reduced, reduced_fields), CSTRUCT_INFO(Context, context_fields),
                                         CSTRUCT_INFO(Pass, pass_fields)};
    return describe_structs(structs, sizeof(structs) / sizeof(structs[0]), out, size);
}

int orchestrator_pass(Pass *p, double target, double end) {
    Context *c = p->context;
    double *x = c->discrete ? NULL : c->data(p->x), t0 = 0.0;
    int s, enter = 0, terminate = 0;
    size_t k;
    p->root = p->enter = p->terminate = p->crossed = p->finished = 0;
    if (!c->discrete) {
        s = marked_vector(c, p->get_x, B_GET_CONTINUOUS_STATES, x, c->nx);
        if (s > 1) return fail(c, 5, s);
    }
    p->set_stop_time(c->cvode_mem, target);
    c->failed_function = 0;
    p->flag = p->cvode(c->cvode_mem, target, p->x, &p->time, p->normal);
    if (c->failed_function) return -1;
    if (!c->discrete) {
        s = marked_vector(c, c->set_x, B_SET_CONTINUOUS_STATES, x, c->nx);
        if (s > 1) return fail(c, 2, s);
    }
    if (p->flag < 0) return -1;
    p->root = p->flag == p->root_return;
    if (!p->root) p->time = target;
    s = marked_time(c, c->set_time, p->time);
    if (s > 1) return fail(c, 1, s);
    if (p->needs_completed) {
        beacon_enter_at(c->component, B_COMPLETED_INTEGRATOR_STEP);
        s = p->completed(c->component, 1, &enter, &terminate);
        beacon_leave();
        if (s > 1) return fail(c, 6, s);
        p->enter = enter != 0;
        p->terminate = terminate != 0;
        if (p->terminate) return 0;
    }
    if (!p->root && c->nz) {
        if (c->timing) t0 = now();
        s = marked_vector(c, c->get_z, B_GET_EVENT_INDICATORS, p->z_now, c->nz);
        if (c->timing) c->root_seconds += now() - t0;
        if (s > 1) return fail(c, 4, s);
        for (k = 0; k < c->nz; k++) p->crossed |= (p->z_now[k] > 0) != (p->z_prev[k] > 0);
    }
    if (!p->root && !p->enter && !p->crossed && p->time == end) {
        s = marked_time(c, c->set_time, end);
        if (s > 1) return fail(c, 1, s);
        p->finished = 1;
    }
    return 0;
}

/* MePlant's restart at time after continuous inputs changed, with the calls of its Python code:
   fmi2GetEventIndicators into z_now, compared with z_prev; with no crossing (else the caller handles the
   event) DirectCvode.reset (fmi2GetContinuousStates, fmi2GetNominalsOfContinuousStates, the absolute tolerances
   rtol * nominal, the kept Jacobian's step count on, CVodeReInit) and z_prev = z_now. Returns 0, or -1 when an
   FMI call failed or CVodeReInit did (failed_function 0, its flag in flag). */
int orchestrator_input_restart(Pass *p, double time) {
    Context *c = p->context;
    long steps = 0;
    int s;
    size_t k;
    p->crossed = 0;
    if (c->nz) {
        s = marked_vector(c, c->get_z, B_GET_EVENT_INDICATORS, p->z_now, c->nz);
        if (s > 1) return fail(c, 4, s);
        for (k = 0; k < c->nz; k++) p->crossed |= (p->z_now[k] > 0) != (p->z_prev[k] > 0);
        if (p->crossed) return 0;
    }
    if (!c->discrete) {
        s = marked_vector(c, p->get_x, B_GET_CONTINUOUS_STATES, c->data(p->x), c->nx);
        if (s > 1) return fail(c, 5, s);
        s = marked_vector(c, p->get_nominals, B_GET_NOMINALS, c->nominal, c->nx);
        if (s > 1) return fail(c, 7, s);
        for (k = 0; k < c->nx; k++) p->abstol[k] = c->nominal[k] * p->rtol;
    }
    c->num_steps(c->cvode_mem, &steps);
    c->steps_base += steps;
    c->failed_function = 0;
    p->flag = p->reinit(c->cvode_mem, time, p->x);
    if (p->flag != 0) return -1;
    for (k = 0; k < c->nz; k++) p->z_prev[k] = p->z_now[k];
    return 0;
}

/* CVODE asks for a new Newton matrix (jok false) on every setup of the first step after CVodeReInit, whatever
   the Jacobian's state; the kept Jacobian serves then, unless Newton's method has failed since the restart (a
   finished solve, or the current one: it asks again because of that) or it is max_age steps old. Every other
   request (CVODE's own periodic refresh, a failure later on) gets a fresh one. */
static int keep_serves(Context *c) {
    long steps = 0, failed = 0, failing = 0;
    if (!c->have_kept) return 0;
    c->num_steps(c->cvode_mem, &steps);
    c->num_nls_fails(c->cvode_mem, &failed);
    c->solve_fails(c->nls, &failing);
    return steps == 0 && failed == 0 && failing == 0 && c->steps_base - c->kept_at < c->max_age;
}

/* The kept Jacobian anew: forward differences with the increment srur * max(|y_j|, nominal_j), made exact
   (y_j + inc - y_j), of the same right-hand side CVODE calls (counted and timed with it); then which columns
   have something off the diagonal. */
static int difference_quotient(Context *c, double t, void *y, void *fy, void *tmp) {
    size_t n = c->nx, col, row;
    double *jac = c->kept, *yv = c->data(y), *f0 = c->data(fy), *f1 = c->data(tmp);
    long steps = 0;
    for (col = 0; col < n; col++) {
        double keep = yv[col], size = fabs(keep) < c->nominal[col] ? c->nominal[col] : fabs(keep);
        double inc = 1.4901161193847656e-08 * size;
        int s;
        yv[col] = keep + inc;
        inc = yv[col] - keep;
        s = orchestrator_rhs(t, y, tmp, c);
        yv[col] = keep;
        if (s != 0) return s;
        for (row = 0; row < n; row++) jac[col * n + row] = (f1[row] - f0[row]) / inc;
    }
    for (col = 0; col < n; col++) {
        int coupled = 0;
        for (row = 0; row < n; row++) coupled |= row != col && jac[col * n + row] != 0.0;
        c->coupled[col] = coupled;
    }
    c->num_steps(c->cvode_mem, &steps);
    c->have_kept = 1;
    c->kept_at = c->steps_base + steps;
    c->jac_computed++;
    return 0;
}

/* The Newton matrix A = I - gamma J of the kept J for the linear solver: all of A for SUNDIALS' dense solver
   (as SUNMatScaleAddI forms it), else only the parts orchestrator_ls_solve needs. A state whose column of J
   has nothing off the diagonal (no derivative depends on it: energy accumulators, locked joints, points out
   of contact) appears in no other equation: the others are solved with an LU of A without those rows and
   columns ("rest"), then each of those states from its own row ("diagonal"). The same solution as the LU of
   all of A, for a fraction of its cost (about 18 of 47 states need the LU while walking). */
static void form(Context *c, void *matrix, double gamma) {
    Reduced *r = c->linear;
    const double *jac = c->kept;
    double g = -gamma;
    sunindex n = (sunindex)c->nx, j, k, m;
    if (r->full) {
        double *a = c->matrix_data(matrix);
        for (k = 0; k < n * n; k++) a[k] = g * jac[k];
        for (j = 0; j < n; j++) a[j * n + j] += 1.0;
        return;
    }
    r->nr = r->nd = 0;
    for (j = 0; j < n; j++) {
        if (!c->coupled[j] && g * jac[j * n + j] + 1.0 != 0.0) r->diag[r->nd++] = j;
        else r->rest[r->nr++] = j;
    }
    for (m = 0; m < r->nr; m++) {
        const double *col = jac + r->rest[m] * n;
        double *packed = r->packed + m * r->nr, *below = r->below + m * r->nd;
        for (k = 0; k < r->nr; k++) packed[k] = g * col[r->rest[k]];
        packed[m] += 1.0;
        for (k = 0; k < r->nd; k++) below[k] = g * col[r->diag[k]];
        r->columns[m] = packed;
        r->below_columns[m] = below;
    }
    for (k = 0; k < r->nd; k++) r->diag_values[k] = g * jac[r->diag[k] * n + r->diag[k]] + 1.0;
}

/* CVODE's linear-system function (CVodeSetLinSysFn): the kept Jacobian, or a fresh one, into the Newton
   matrix. jcur is true only for a fresh one, so that Newton's method failing with a kept one asks again. */
int orchestrator_linsys(double t, void *y, void *fy, void *matrix, int jok, int *jcur, double gamma,
                        void *user_data, void *tmp1, void *tmp2, void *tmp3) {
    Context *c = (Context *)user_data;
    (void)tmp2;
    (void)tmp3;
    *jcur = 0;
    if (!jok || !c->have_kept) {
        c->jac_calls++;
        if (!keep_serves(c)) {
            int s = difference_quotient(c, t, y, fy, tmp1);
            if (s != 0) return s;
            *jcur = 1;
        }
    }
    form(c, matrix, gamma);
    return 0;
}

/* The linear solver (a SUNLinearSolver, whose first member is its content): LU of the rest, then the
   diagonal states from their rows. */
static Reduced *reduced(void *solver) { return *(Reduced **)solver; }

int orchestrator_ls_type(void *solver) {
    (void)solver;
    return 0; /* SUNLINEARSOLVER_DIRECT */
}

long long orchestrator_ls_last_flag(void *solver) { return reduced(solver)->last_flag; }

int orchestrator_ls_setup(void *solver, void *matrix) {
    Reduced *r = reduced(solver);
    (void)matrix; /* formed by orchestrator_linsys into the content */
    r->last_flag = r->nr > 0 ? r->getrf(r->columns, r->nr, r->nr, r->pivots) : 0;
    r->setups++;
    r->rest_sum += (long)r->nr;
    return r->last_flag > 0 ? 808 : 0; /* SUNLS_LUFACT_FAIL: singular, recoverable (CVODE tries a smaller step) */
}

int orchestrator_ls_solve(void *solver, void *matrix, void *x, void *b, double tol) {
    Reduced *r = reduced(solver);
    double *xv = r->data(x), *bv = r->data(b);
    sunindex m, k;
    (void)matrix;
    (void)tol;
    for (m = 0; m < r->nr; m++) r->work[m] = bv[r->rest[m]];
    if (r->nr > 0) r->getrs(r->columns, r->nr, r->pivots, r->work); /* GETRS needs n >= 1 */
    if (r->nd > 0 && r->nr > 0) r->matvec(r->below_columns, r->work, r->product, r->nd, r->nr);
    for (k = 0; k < r->nd; k++) {
        double p = r->nr > 0 ? r->product[k] : 0.0;
        xv[r->diag[k]] = (bv[r->diag[k]] - p) / r->diag_values[k];
    }
    for (m = 0; m < r->nr; m++) xv[r->rest[m]] = r->work[m];
    r->solves++;
    return 0;
}
