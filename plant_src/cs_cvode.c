/*
 * Co-Simulation: doStep integrates the plant with SUNDIALS CVODES 6.x (BDF, dense Newton, root finding on the
 * event indicators) inside the FMU.
 *
 * - Communication points: CVODE keeps its history across them and steps past them (its maximum step is the
 *   communication step); the states there are its dense output. It stops only at roots and at the human
 *   controller's time events (its stop time); an event found beyond the step's end waits for its doStep.
 * - Restart policy (CVodeReInit, order 1, from the states in the variable array, with the last internal step
 *   size as the first): only after a discontinuity at the communication point. That is an input of the
 *   right-hand side changed since the last doStep (ModelState.cs_inputs; speed_cmd and walk act only through
 *   the human controller), the human controller's update at t changed its state (or reset its per-stride
 *   states) or a time event of it is due at t, the last doStep ended on an event, the set of integrated states changes; and after initialization,
 *   fmi2SetFMUstate and fmi2GetFMUstate (ModelState.cs_restart). CVODE's history is not part of the FMU state:
 *   as a state taken and a state restored both restart, every continuation from an FMU state starts the same
 *   way and is bit-identical. Events inside a step (contact onset, end stops, the human controller's, falls)
 *   restart it at the root; stick/slip is no event here (the right-hand side is continuous across it). A fall
 *   with stop_on_fall ends the step with fmi2Discard at the fall time.
 * - CVODE integrates only the states that move: locked joints (q = qd = 0), an unused drive train and the human
 *   controller's held per-stride values (derivative 0) are left out, and of the energy accumulators those whose
 *   powers cannot be nonzero (plant_energies_in_use: 7 of 15 without the powered knee and the socket); 27 of 52
 *   states by default. The energy accumulators are integrated with the others but outside the error test
 *   (weight 0: nothing depends on them; the weights of the others are scaled so that the norms are those of the
 *   states alone) and outside the LU; the human controller's two floor points (derivative -qd.trunk_x) are
 *   outside the error test too (their error is q.trunk_x's). The Newton system (linsys) is solved without the
 *   position rows (the floor points' among them) and the accumulators' rows (an LU of 12 unknowns, not 27); an
 *   accumulator's correction follows from the others'. So the powers cost no evaluation of their own (as
 *   CVODES quadratures they would cost one more per step).
 * - CVODE's vectors use the plant's own serial vector operations (vector_ops.c: Debian's SUNDIALS archives are
 *   built without optimization), bit-identical to SUNDIALS'.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cvodes/cvodes.h>
#include <cvodes/cvodes_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "fmu_glue.h"
#include "model_io.h"
#include "vector_ops.h"

#define JAC_MAX_AGE 20 /* communication steps a kept Jacobian may serve */

/* Statistics for the logAll message of a doStep (not part of the FMU state: they change no result). */
enum { ST_STEPS, ST_RHS, ST_JAC, ST_ROOTS, ST_CONV_FAILS, ST_ERR_FAILS, ST_SETUPS, N_STATS };
typedef struct {
    long evals;           /* plant evaluations (right-hand side or outputs) */
    int restarts;         /* CVodeReInit calls */
    long n[N_STATS];      /* CVODE's counts */
    long base[N_STATS];   /* CVODE's counters when the count of n last advanced (they restart at 0) */
} CvodeStats;

typedef struct {
    SUNContext ctx;
    N_Vector y, abstol, tmp;
    SUNMatrix A;
    SUNLinearSolver LS;
    void *mem;
    int n;                /* number of integrated states */
    int index[NX];        /* full-state index of each integrated state */
    int ne;               /* of which the last ne are energy accumulators (the others come first) */
    int nf;               /* and the nf before them the human controller's floor points (outside the error test) */
    double weight_scale;  /* sqrt(n / (n - nf - ne)): the error weights of the states in the error test */
    double rel_tol;
    double full[NX];      /* scratch: the full state around the integrated ones */
    FmuInstance *inst;
    PlantInputs inputs; /* the instance's inputs, read once per doStep (they hold during it) */
    /* The Newton system (I - gamma J) d = b (see linsys): the position rows pos_row[i] (q of a joint, or a human
       floor point) with their velocity columns vel_col[i] and the row's entry there pos_coef[i] (1, or -1 for a
       floor point), the other m unknowns keep[] (nq = 0: none eliminated), and the LU factors of the reduced
       matrix */
    int nq, m, pos_row[NJ + NXH], vel_col[NJ + NXH], keep[NX];
    double pos_coef[NJ + NXH];
    double gamma, lu[NX * NX], inverse_pivot[NX], rhs_red[NX]; /* lu: row-major, m x m */
    int pivots[NX];
    /* J's entries that linsys and ls_solve read, gathered contiguous: jq[i * m + r] = J[keep[r], pos_row[i]]
       (the position columns), jk[k * m + r] = J[keep[r], keep[k]] (the reduced system's) */
    double jq[(NJ + NXH) * NX], jk[NX * NX];
    /* the accumulators' rows of J without their zeros (most powers depend on a few states, and the ground's
       are 0 in swing): row e has je_value[i], je_column[i] for i from je_start[e] to je_start[e + 1] */
    int je_start[NE + 1], je_column[NE * NX];
    double je_value[NE * NX];
    int red[NX];      /* position of an unknown in the reduced system */
    int structure_ok; /* nq, pos_row, vel_col, keep, m, red, jq, jk and je_* are those of the current Jacobian */
    long conv_fails_seen; /* Newton convergence failures of this restart when the Jacobian was last fresh */
    unsigned long long signature; /* bit k: full state k is integrated */
    CvodeStats st;
    /* CVODE ended the last doStep at t_live with the full state x_live (energies included) and may go on
       from it */
    int live;
    double t_live, x_live[NX];
    PlantOutputs o_live; /* the right-hand side's outputs there (the next doStep's human update uses them) */
    double tstop; /* the stop time set (the next time event, or none: HUGE_VAL) */
    /* an event CVODE returned beyond the end of a doStep (a root, or the time event at tstop), at t_pending:
       the doStep whose interval holds it handles it */
    int pending;
    double t_pending;
} CvodeWork;

/* Adds CVODE's counts since st.base to this doStep's. */
static void collect_stats(CvodeWork *w) {
    long now[N_STATS];
    int k;
    CVodeGetNumSteps(w->mem, &now[ST_STEPS]);
    CVodeGetNumRhsEvals(w->mem, &now[ST_RHS]);
    CVodeGetNumJacEvals(w->mem, &now[ST_JAC]);
    CVodeGetNumGEvals(w->mem, &now[ST_ROOTS]);
    CVodeGetNumNonlinSolvConvFails(w->mem, &now[ST_CONV_FAILS]);
    CVodeGetNumErrTestFails(w->mem, &now[ST_ERR_FAILS]);
    CVodeGetNumLinSolvSetups(w->mem, &now[ST_SETUPS]);
    for (k = 0; k < N_STATS; k++) {
        w->st.n[k] += now[k] - w->st.base[k];
        w->st.base[k] = now[k];
    }
}

static void expand(CvodeWork *w, const double *y) {
    int k;
    for (k = 0; k < w->n; k++) w->full[w->index[k]] = y[k];
}

static int rhs(realtype t, N_Vector y, N_Vector ydot, void *user_data) {
    CvodeWork *w = (CvodeWork *)user_data;
    double dx[NX], *yd = NV_DATA_S(ydot);
    int k;
    expand(w, NV_DATA_S(y));
    w->st.evals++;
    if (plant_rhs(&w->inst->s.m.params, &w->inputs, t, w->full, dx, NULL) != 0) return 1;
    for (k = 0; k < w->n; k++) yd[k] = dx[w->index[k]];
    return 0;
}

/* The event indicators CVODE stops at: all but stick/slip, where the right-hand side is continuous (the
   friction force and udot are the same on both sides) and CVODE's error control deals with the kink. */
#define N_ROOTS (NZ - NC_FOOT)
static int roots(realtype t, N_Vector y, realtype *g, void *user_data) {
    CvodeWork *w = (CvodeWork *)user_data;
    double z[NZ];
    int k, n = 0;
    (void)t;
    expand(w, NV_DATA_S(y));
    plant_event_indicators_of_state(&w->inst->s.m.params, plant_human(w->inst), w->full, z);
    for (k = 0; k < NZ; k++)
        if (k < Z_STICK || k >= Z_STICK + NC_FOOT) g[n++] = z[k];
    return 0;
}

/* The error weights (CVodeWFtolerances): those CVodeSVtolerances would set for every state but the human
   controller's floor points and the energy accumulators, scaled by weight_scale, and 0 for those. A floor point
   relative to the trunk moves as -q.trunk_x (its derivative is -qd.trunk_x), so its integration error is that of
   q.trunk_x, which the test controls: as when the SLIP read q.trunk_x minus an absolute foot position, the error
   test is that of the chain's states. */
static int weights(N_Vector y, N_Vector ewt, void *user_data) {
    const CvodeWork *w = (const CvodeWork *)user_data;
    const double *yv = NV_DATA_S(y), *atol = NV_DATA_S(w->abstol);
    double *wv = NV_DATA_S(ewt);
    int k, controlled = w->n - w->nf - w->ne;
    for (k = 0; k < w->n; k++) {
        double tol = w->rel_tol * fabs(yv[k]) + atol[k];
        if (k >= controlled) {
            wv[k] = 0.0;
            continue;
        }
        if (!(tol > 0.0)) return -1;
        wv[k] = w->weight_scale / tol;
    }
    return 0;
}

/* Forward-difference Jacobian of the integrated states into the FMU state's cs_jac (column-major). The first
   request of a doStep reuses the one the previous doStep ended with (kept in the FMU state); CVODE asks again
   when Newton's method then fails. */
static int jacobian(CvodeWork *w, realtype t, N_Vector y, N_Vector fy, N_Vector tmp) {
    ModelState *m = &w->inst->s.m;
    double *yv = NV_DATA_S(y), *f0 = NV_DATA_S(fy), *f1 = NV_DATA_S(tmp);
    int col, row;
    {
        /* reuse the kept Jacobian while Newton's method converges with it (CVODE also asks after error test
           failures, which say nothing about the Jacobian), for at most JAC_MAX_AGE communication steps */
        long ncf = 0;
        CVodeGetNumNonlinSolvConvFails(w->mem, &ncf);
        if (m->cs_jac_n == w->n && m->cs_jac_signature == w->signature && ncf == w->conv_fails_seen &&
            m->cs_jac_age < JAC_MAX_AGE)
            return 0;
        w->conv_fails_seen = ncf;
    }
    w->structure_ok = 0; /* cs_jac changes */
    for (col = 0; col < w->n; col++) {
        double *jc = m->cs_jac + col * w->n, keep = yv[col], inc;
        if (col >= w->n - w->ne) { /* an energy accumulator: the right-hand side does not depend on it */
            for (row = 0; row < w->n; row++) jc[row] = 0.0;
            continue;
        }
        inc = 1.4901161193847656e-08 * fmax(fabs(keep), fmu_state_nominal[w->index[col]]);
        yv[col] = keep + inc;
        inc = yv[col] - keep;
        if (rhs(t, y, tmp, w) != 0) {
            yv[col] = keep;
            m->cs_jac_n = 0;
            return 1;
        }
        yv[col] = keep;
        for (row = 0; row < w->n; row++) jc[row] = (f1[row] - f0[row]) / inc;
    }
    m->cs_jac_n = w->n;
    m->cs_jac_signature = w->signature;
    m->cs_jac_age = 0;
    return 0;
}

/* CVODE's Newton matrix I - gamma J, reduced. The position rows of J are dq/dt = qd (plant.c: exactly 1 at
   the joint's velocity, 0 elsewhere), so d_q = b_q + gamma d_qd, and the other m = n - nq unknowns solve
   S d' = b' with S = I - gamma J' - gamma^2 J'_q (J'_q: J's position columns moved to the velocity columns)
   and b' = b + gamma J'_q b_q; its LU costs (m/n)^3 of the full one (12 of 20 unknowns: 0.2). The human
   controller's floor points are position rows too, with -1 (their derivative is -qd.trunk_x): d = b - gamma
   d_qd, their columns moved with the factor -1. Should the position rows of the Jacobian not be of that form,
   the full matrix is factored. */
static int linsys(realtype t, N_Vector y, N_Vector fy, SUNMatrix A, booleantype jok, booleantype *jcur,
                  realtype gamma, void *user_data, N_Vector tmp1, N_Vector tmp2, N_Vector tmp3) {
    CvodeWork *w = (CvodeWork *)user_data;
    const double *J = w->inst->s.m.cs_jac;
    int n = w->n, i, k, r, c, is_pos[NX];
    (void)A;
    (void)tmp2;
    (void)tmp3;
    *jcur = SUNFALSE;
    if (!jok) {
        if (jacobian(w, t, y, fy, tmp1) != 0) return 1;
        *jcur = SUNTRUE;
    }
    if (!w->structure_ok) { /* once per Jacobian: a setup with the same Jacobian only changes gamma */
        /* the position rows and their velocity columns (select_states lists q and qd of the same joints, and
           qd.trunk_x with the floor points) */
        w->nq = 0;
        memset(is_pos, 0, sizeof is_pos);
        for (i = 0; i < n; i++) {
            int j = w->index[i] - X_Q, h = w->index[i] - X_H, velocity = -1;
            double coef = 1.0;
            if (j >= 0 && j < NJ) {
                velocity = X_QD + j;
            } else if (h >= XH_FIRST_FLOOR && h < NXH) {
                velocity = X_QD + J_TRUNK_X;
                coef = -1.0;
            } else {
                continue;
            }
            for (k = 0; k < n && w->index[k] != velocity; k++) continue;
            if (k == n) break; /* no velocity state: no elimination (the check below) */
            w->pos_row[w->nq] = i;
            w->vel_col[w->nq] = k;
            w->pos_coef[w->nq++] = coef;
            is_pos[i] = 1;
        }
        if (i < n) w->nq = 0;
        for (i = 0; i < w->nq; i++)
            for (c = 0; c < n; c++)
                if (J[c * n + w->pos_row[i]] != (c == w->vel_col[i] ? w->pos_coef[i] : 0.0)) w->nq = 0;
        if (w->nq == 0) memset(is_pos, 0, sizeof is_pos);
        w->m = 0;
        for (i = 0; i < n - w->ne; i++) /* the accumulators' rows: after the others (ls_solve) */
            if (!is_pos[i]) w->keep[w->m++] = i;
        for (k = 0; k < w->m; k++) {
            w->red[w->keep[k]] = k;
            for (r = 0; r < w->m; r++) w->jk[k * w->m + r] = J[w->keep[k] * n + w->keep[r]];
        }
        for (i = 0; i < w->nq; i++)
            for (r = 0; r < w->m; r++) w->jq[i * w->m + r] = J[w->pos_row[i] * n + w->keep[r]];
        w->je_start[0] = 0;
        for (i = 0; i < w->ne; i++) {
            int nz = w->je_start[i];
            for (c = 0; c < n - w->ne; c++)
                if (J[c * n + n - w->ne + i] != 0.0) {
                    w->je_value[nz] = J[c * n + n - w->ne + i];
                    w->je_column[nz++] = c;
                }
            w->je_start[i + 1] = nz;
        }
        w->structure_ok = 1;
    }
    /* S, row-major (lu_factor), column by column of J */
    {
        int m = w->m;
        for (k = 0; k < m; k++) {
            const double *jc = w->jk + k * m;
            for (r = 0; r < m; r++) w->lu[r * m + k] = (r == k ? 1.0 : 0.0) - gamma * jc[r];
        }
        for (i = 0; i < w->nq; i++) {
            const double *jc = w->jq + i * m;
            int col = w->red[w->vel_col[i]];
            double g2 = gamma * gamma * w->pos_coef[i];
            for (r = 0; r < m; r++) w->lu[r * m + col] -= g2 * jc[r];
        }
    }
    w->gamma = gamma;
    return 0;
}

static SUNLinearSolver_Type ls_type(SUNLinearSolver LS) {
    (void)LS;
    return SUNLINEARSOLVER_DIRECT;
}

static SUNLinearSolver_ID ls_id(SUNLinearSolver LS) {
    (void)LS;
    return SUNLINEARSOLVER_CUSTOM;
}

static int ls_initialize(SUNLinearSolver LS) {
    (void)LS;
    return SUNLS_SUCCESS;
}

/* LU with partial pivoting of the row-major m x m matrix a in place (L unit lower, U with the reciprocals of its
   diagonal in inverse_pivot; row k swapped with pivots[k]); 0, or k + 1 for a zero pivot in column k. For the
   small reduced systems here (12 unknowns while walking) it is cheaper than SUNDlsMat_denseGETRF and
   SUNDlsMat_denseGETRS, which go through column pointers and divide by the pivots. */
static int lu_factor(double *a, int m, int *pivots, double *inverse_pivot) {
    int i, j, k;
    for (k = 0; k < m; k++) {
        int p = k;
        double best = fabs(a[k * m + k]);
        for (i = k + 1; i < m; i++)
            if (fabs(a[i * m + k]) > best) {
                best = fabs(a[i * m + k]);
                p = i;
            }
        pivots[k] = p;
        if (best == 0.0) return k + 1;
        if (p != k)
            for (j = 0; j < m; j++) {
                double swap = a[k * m + j];
                a[k * m + j] = a[p * m + j];
                a[p * m + j] = swap;
            }
        inverse_pivot[k] = 1.0 / a[k * m + k];
        for (i = k + 1; i < m; i++) {
            double *row = a + i * m, l = row[k] * inverse_pivot[k];
            const double *pivot_row = a + k * m;
            row[k] = l;
            for (j = k + 1; j < m; j++) row[j] -= l * pivot_row[j];
        }
    }
    return 0;
}

/* Solves a x = b in place with lu_factor's factors. */
static void lu_solve(const double *a, int m, const int *pivots, const double *inverse_pivot, double *b) {
    int i, k;
    for (k = 0; k < m; k++)
        if (pivots[k] != k) {
            double swap = b[k];
            b[k] = b[pivots[k]];
            b[pivots[k]] = swap;
        }
    for (i = 1; i < m; i++) {
        const double *row = a + i * m;
        double s = b[i];
        for (k = 0; k < i; k++) s -= row[k] * b[k];
        b[i] = s;
    }
    for (i = m - 1; i >= 0; i--) {
        const double *row = a + i * m;
        double s = b[i];
        for (k = i + 1; k < m; k++) s -= row[k] * b[k];
        b[i] = s * inverse_pivot[i];
    }
}

/* LU of the matrix linsys formed (A is a placeholder: the matrix lives in the workspace). */
static int ls_setup(SUNLinearSolver LS, SUNMatrix A) {
    CvodeWork *w = (CvodeWork *)LS->content;
    (void)A;
    return lu_factor(w->lu, w->m, w->pivots, w->inverse_pivot) == 0 ? SUNLS_SUCCESS : SUNLS_LUFACT_FAIL;
}

static int ls_solve(SUNLinearSolver LS, SUNMatrix A, N_Vector x, N_Vector b, realtype tol) {
    CvodeWork *w = (CvodeWork *)LS->content;
    const double *bv = NV_DATA_S(b);
    double *xv = NV_DATA_S(x), *z = w->rhs_red;
    int m = w->m, controlled = w->n - w->ne, i, r;
    (void)A;
    (void)tol;
    for (r = 0; r < m; r++) z[r] = bv[w->keep[r]];
    for (i = 0; i < w->nq; i++) {
        const double *jc = w->jq + i * m;
        double g = w->gamma * bv[w->pos_row[i]];
        for (r = 0; r < m; r++) z[r] += g * jc[r];
    }
    lu_solve(w->lu, m, w->pivots, w->inverse_pivot, z);
    for (r = 0; r < m; r++) xv[w->keep[r]] = z[r];
    for (i = 0; i < w->nq; i++)
        xv[w->pos_row[i]] = bv[w->pos_row[i]] + w->gamma * w->pos_coef[i] * xv[w->vel_col[i]];
    /* an accumulator's row of (I - gamma J) d = b: d_e = b_e + gamma J_e d (J's accumulator columns are 0) */
    for (i = 0; i < w->ne; i++) {
        double s = 0.0;
        int k;
        for (k = w->je_start[i]; k < w->je_start[i + 1]; k++) s += w->je_value[k] * xv[w->je_column[k]];
        xv[controlled + i] = bv[controlled + i] + w->gamma * s;
    }
    return SUNLS_SUCCESS;
}

static int ls_free(SUNLinearSolver LS) {
    SUNLinSolFreeEmpty(LS);
    return SUNLS_SUCCESS;
}

/* The linear solver of linsys' reduced system. */
static SUNLinearSolver reduced_solver(CvodeWork *w) {
    SUNLinearSolver LS = SUNLinSolNewEmpty(w->ctx);
    if (LS == NULL) return NULL;
    LS->content = w;
    LS->ops->gettype = ls_type;
    LS->ops->getid = ls_id;
    LS->ops->initialize = ls_initialize;
    LS->ops->setup = ls_setup;
    LS->ops->solve = ls_solve;
    LS->ops->free = ls_free;
    return LS;
}

static void error_handler(int code, const char *module, const char *function, char *msg, void *user_data) {
    const CvodeWork *w = (const CvodeWork *)user_data;
    fmu_log(w->inst, code < 0 ? fmi2Warning : fmi2OK, NULL, "%s %s (%d): %s", module, function, code, msg);
}

static void release(CvodeWork *w) {
    if (w->mem) CVodeFree(&w->mem);
    if (w->LS) SUNLinSolFree(w->LS);
    if (w->A) SUNMatDestroy(w->A);
    if (w->y) N_VDestroy(w->y);
    if (w->abstol) N_VDestroy(w->abstol);
    if (w->tmp) N_VDestroy(w->tmp);
    if (w->ctx) SUNContext_Free(&w->ctx);
    memset(w, 0, sizeof *w);
}

void plant_cs_forget(FmuInstance *inst) {
    CvodeWork *w = (CvodeWork *)inst->workspace;
    if (w) w->live = 0;
}

void plant_cs_free(FmuInstance *inst) {
    CvodeWork *w = (CvodeWork *)inst->workspace;
    if (w == NULL) return;
    release(w);
    free(w);
    inst->workspace = NULL;
}

/* The integrated states: the joints that are not locked, the foot points' deformations, the fall points'
   deformations only while they can matter (point below FALL_POINT_BAND or deformation not yet relaxed to
   exactly zero: out of contact a zero deformation stays zero), the drive train of the powered knee, the human
   controller's filters and its two floor points, and last the energy accumulators in use. The human
   controller's held per-stride values (K_thrust, x~_cyc, the accelerate force: derivative 0) are not integrated:
   they keep their values in CvodeWork.full, and change only at events, where CVODE restarts. */
#define FALL_POINT_BAND 0.05
typedef char check_signature_bits[(NX <= 64) ? 1 : -1];
static int select_states(const PlantParams *p, const double *x, const PlantOutputs *o, int index[NX]) {
    double z[NZ];
    int n = 0, j, c;
    if (o) { /* the points' heights are those of the outputs at x */
        for (c = 0; c < NC; c++) z[Z_CONTACT + c] = o->pt[c][1];
    } else {
        plant_event_indicators_of_state(p, NULL, x, z);
    }
    for (j = 0; j < NJ; j++)
        if (p->mode[j] != MODE_LOCKED) index[n++] = X_Q + j;
    for (j = 0; j < NJ; j++)
        if (p->mode[j] != MODE_LOCKED) index[n++] = X_QD + j;
    for (c = 0; c < NC; c++)
        if (c < NC_FOOT || x[X_U + c] != 0.0 || z[Z_CONTACT + c] < FALL_POINT_BAND) index[n++] = X_U + c;
    if (p->knee_device == KNEE_POWERED) {
        index[n++] = X_GEAR;
        index[n++] = X_ROTOR;
    }
    if (p->human_enabled) {
        /* the reference filters; the per-stride values held between events (derivative 0) are not integrated,
           the floor points are, but outside the error test (CvodeWork.nf, just before the accumulators) */
        for (c = 0; c < XH_FIRST_HELD; c++) index[n++] = X_H + c;
        for (c = XH_FIRST_FLOOR; c < NXH; c++) index[n++] = X_H + c;
    }
    { /* the energy accumulators last (CvodeWork.ne) */
        int energy[NE], ne = plant_energies_in_use(p, energy), e;
        for (e = 0; e < ne; e++) index[n++] = X_E + energy[e];
    }
    return n;
}

/* The integrator for the states selected at the full state x (reused when the selection is unchanged). */
static CvodeWork *work(FmuInstance *inst, const double *x) {
    CvodeWork *w = (CvodeWork *)inst->workspace;
    int index[NX], n = select_states(&inst->s.m.params, x, NULL, index), k;
    CvodeStats keep;
    if (w && w->n == n && memcmp(w->index, index, sizeof(int) * (size_t)n) == 0) return w;
    if (w == NULL) {
        w = (CvodeWork *)calloc(1, sizeof *w);
        if (w == NULL) return NULL;
        inst->workspace = w;
    } else {
        keep = w->st; /* this doStep's statistics go on */
        release(w);
        w->st = keep;
        memset(w->st.base, 0, sizeof w->st.base);
    }
    w->n = n;
    memcpy(w->index, index, sizeof index);
    w->signature = 0;
    for (k = 0; k < n; k++) w->signature |= 1ull << index[k];
    w->inst = inst;
    if (SUNContext_Create(NULL, &w->ctx) != 0) goto fail;
    w->y = N_VNew_Serial(n, w->ctx);
    w->abstol = N_VNew_Serial(n, w->ctx);
    w->tmp = N_VNew_Serial(n, w->ctx);
    {
        int energy[NE];
        w->ne = plant_energies_in_use(&inst->s.m.params, energy);
    }
    w->nf = inst->s.m.params.human_enabled ? NXH - XH_FIRST_FLOOR : 0;
    w->weight_scale = sqrt((double)n / (double)(n - w->nf - w->ne));
    if (!w->y || !w->abstol || !w->tmp) goto fail;
    /* before CVodeInit: CVODE's own vectors are clones of y */
    vector_ops_install(w->y);
    vector_ops_install(w->abstol);
    vector_ops_install(w->tmp);
    w->mem = CVodeCreate(CV_BDF, w->ctx);
    if (!w->mem) goto fail;
    w->A = SUNDenseMatrix(1, 1, w->ctx); /* a placeholder: linsys keeps the matrix in the workspace */
    if (!w->A) goto fail;
    w->LS = reduced_solver(w);
    if (!w->LS) goto fail;
    if (CVodeInit(w->mem, rhs, 0.0, w->y) != CV_SUCCESS) goto fail;
    if (CVodeWFtolerances(w->mem, weights) != CV_SUCCESS) goto fail;
    if (CVodeSetLinearSolver(w->mem, w->LS, w->A) != CV_SUCCESS) goto fail;
    if (CVodeSetLinSysFn(w->mem, linsys) != CV_SUCCESS) goto fail;
    if (CVodeRootInit(w->mem, N_ROOTS, roots) != CV_SUCCESS) goto fail;
    CVodeSetErrHandlerFn(w->mem, error_handler, w);
    CVodeSetUserData(w->mem, w);
    return w;
fail:
    plant_cs_free(inst);
    return NULL;
}

/* The inputs that enter the right-hand side (model.h); speed_cmd and walk act only through the human
   controller's discrete update. */
static void rhs_inputs(const PlantInputs *u, double v[CS_N_INPUTS]) {
    int j, n = 0;
    v[n++] = u->knee_damping_cmd;
    v[n++] = u->knee_current_cmd;
    v[n++] = u->force_x_ext;
    v[n++] = u->force_y_ext;
    for (j = 0; j < NJ; j++) v[n++] = u->torque_ext[j];
    for (j = 0; j < NJ; j++) v[n++] = u->qdd_ref[j];
}

/* The right-hand side's outputs at the instance's time and state x if the last doStep left them (NULL: not
   known). */
static const PlantOutputs *outputs_here(const FmuInstance *inst, const double x[NX]) {
    const CvodeWork *w = (const CvodeWork *)inst->workspace;
    if (w == NULL || !w->live || w->t_live != inst->s.time || memcmp(x, w->x_live, sizeof w->x_live) != 0) return NULL;
    return &w->o_live;
}

/* May the integrator go on from where the last doStep left it? Only if nothing discontinuous happened at
   this communication point (the caller checks the human controller) and it is still the state the last
   doStep wrote, with the same integrated states. */
static int may_continue(const FmuInstance *inst, const double x[NX], const double u[CS_N_INPUTS]) {
    const CvodeWork *w = (const CvodeWork *)inst->workspace;
    const ModelState *m = &inst->s.m;
    const PlantOutputs *o = outputs_here(inst, x);
    int index[NX], n, k;
    if (o == NULL || m->cs_restart) return 0;
    for (k = 0; k < CS_N_INPUTS; k++)
        if (u[k] != m->cs_inputs[k]) return 0;
    n = select_states(&m->params, x, o, index);
    return n == w->n && memcmp(index, w->index, sizeof(int) * (size_t)n) == 0;
}

/* An event or step end closer than this (relative) to the step's end is the step's end: CVODE cannot
   restart for a vanishing interval. */
#define END_MARGIN 1e-12
/* A time event closer than this (relative) to a communication point is handled there, by the human
   controller's update at the start of the doStep. */
#define TIME_EVENT_MARGIN 1e-9

/* CVODE's stop time: the human controller's next time event after t, if any (HUGE_VAL: none). CVODE steps
   past communication points; it must not step past a time event. */
static double next_stop(const FmuInstance *inst, double t) {
    double next = inst->s.m.human_next_event;
    return next < HUGE_VAL && next > t + TIME_EVENT_MARGIN * fmax(1.0, fabs(t)) ? next : HUGE_VAL;
}

/* CVODE's solution at time t (inside its last step) into w->full. */
static int solution_at(CvodeWork *w, double t) {
    if (CVodeGetDky(w->mem, t, 0, w->tmp) != CV_SUCCESS) return -1;
    expand(w, NV_DATA_S(w->tmp));
    return 0;
}

/* (Re)starts the integrator at time t from the full state x, with the doStep's inputs. */
static fmi2Status restart(FmuInstance *inst, CvodeWork **wp, const double *x, const PlantInputs *inputs, double t,
                          double first_step) {
    const fmi2Real *r = inst->s.r;
    CvodeWork *w = (CvodeWork *)inst->workspace;
    int k;
    if (w && w->mem) collect_stats(w); /* before the counters restart */
    w = work(inst, x);
    *wp = w;
    if (w == NULL) return fmu_error(inst, "fmi2DoStep: could not set up the integrator (out of memory?)");
    memcpy(w->full, x, sizeof w->full);
    for (k = 0; k < w->n; k++) {
        NV_DATA_S(w->y)[k] = x[w->index[k]];
        NV_DATA_S(w->abstol)[k] = r[VR_cs_abs_tol] * fmu_state_nominal[w->index[k]];
    }
    w->rel_tol = r[VR_cs_rel_tol];
    w->inputs = *inputs;
    if (CVodeReInit(w->mem, t, w->y) != CV_SUCCESS) return fmu_error(inst, "fmi2DoStep: CVodeReInit failed");
    w->st.restarts++;
    memset(w->st.base, 0, sizeof w->st.base);
    w->conv_fails_seen = 0;
    w->structure_ok = 0; /* the kept Jacobian may be another one now (fmi2SetFMUstate) */
    CVodeSetMaxNumSteps(w->mem, 100000);
    CVodeSetInitStep(w->mem, first_step);
    /* the step size grows fast after each restart: refactor the Newton matrix only when gamma changed by more
       than a factor 3 (a slow Newton iteration makes CVODE refactor anyway) */
    CVodeSetDeltaGammaMaxLSetup(w->mem, 2.0);
    w->pending = 0;
    w->tstop = next_stop(inst, t);
    CVodeSetStopTime(w->mem, w->tstop < HUGE_VAL ? w->tstop : 1e300);
    return fmi2OK;
}

/* The human controller has just declared the walk stalled (a fall that its own update, not an event indicator,
   finds). */
static int stalled_just_now(const FmuInstance *inst) {
    return inst->s.m.params.human_enabled && inst->s.m.human.stalled && !inst->s.b[VR_fallen];
}

/* stop_on_fall: the step ends at the fall, time t with the full state x. */
static fmi2Status fell_at(FmuInstance *inst, const double x[NX], double t) {
    inst->s.time = t;
    plant_write_states(inst, x);
    inst->s.outputs_stale = 1;
    plant_update_outputs(inst);
    inst->s.outputs_stale = 0;
    fmu_log(inst, fmi2Discard, NULL, "fmi2DoStep: the model fell at t = %.9g s (stop_on_fall): the step ends there", t);
    return fmi2Discard;
}

fmi2Status model_do_step(FmuInstance *inst, fmi2Real t, fmi2Real h) {
    CvodeWork *w = NULL;
    ModelState *m = &inst->s.m;
    realtype hlast = 0.0, hnext = 0.0, tn, tret;
    double tend = t + h, margin = END_MARGIN * fmax(1.0, fabs(tend)), dx[NX], x[NX], u[CS_N_INPUTS];
    int flag, terminate = 0, restarts = 0, time_event, ended_on_event = 0, going_on, states_reset;
    HumanWalkState human_before;
    fmi2Status status;
    PlantInputs inputs; /* they hold during the doStep */
    PlantOutputs o;
    plant_read_states(inst, x);
    if (inst->workspace) { /* a new doStep's statistics */
        CvodeStats *st = &((CvodeWork *)inst->workspace)->st;
        st->evals = st->restarts = 0;
        memset(st->n, 0, sizeof st->n);
    }
    /* inputs changed at t (walk, speed_cmd) or a time event is due: the human controller's transitions come
       first; a time event at t is a discontinuity (a kink in the references) even when nothing changes */
    time_event = m->human_next_event <= t + TIME_EVENT_MARGIN * fmax(1.0, fabs(t));
    memcpy(&human_before, &m->human, sizeof human_before);
    {
        const PlantOutputs *here = outputs_here(inst, x);
        double x_before[NX];
        memcpy(x_before, x, sizeof x_before);
        if ((here ? plant_human_update_from(inst, here, x) : plant_human_update(inst, x)) < 0)
            return fmu_error(inst, "fmi2DoStep: the right-hand side is not finite at t = %.9g", t);
        states_reset = memcmp(x_before, x, sizeof x_before) != 0;
        if (states_reset) { /* the human controller reset its per-stride states */
            plant_write_states(inst, x);
            inst->s.outputs_stale = 1;
        }
    }
    if (stalled_just_now(inst)) { /* the human controller's stall time event was due at t: the fall is at t */
        if (plant_evaluate_at(inst, t, x, dx, &o) != 0)
            return fmu_error(inst, "fmi2DoStep: the right-hand side is not finite at t = %.9g", t);
        plant_check_fall(inst, &o, &terminate);
        if (terminate) return fell_at(inst, x, t);
    }
    plant_read_inputs(inst, &inputs);
    rhs_inputs(&inputs, u);
    going_on = !time_event && !states_reset && memcmp(&human_before, &m->human, sizeof human_before) == 0 &&
               may_continue(inst, x, u);
    if (going_on) {
        /* go on with CVODE's history (it may already have stepped past t); a changed next time event
           needs a restart only if CVODE is already past it */
        double stop = next_stop(inst, t);
        w = (CvodeWork *)inst->workspace;
        CVodeGetCurrentTime(w->mem, &tn);
        if (stop != w->tstop) {
            if (stop > tn) {
                w->tstop = stop;
                CVodeSetStopTime(w->mem, stop < HUGE_VAL ? stop : 1e300);
            } else {
                going_on = 0;
            }
        }
    }
    if (!going_on) {
        /* start with the step size the last step ended with (part of the FMU state, so deterministic) */
        status = restart(inst, &w, x, &inputs, t,
                         m->cs_last_step > 0 && m->cs_last_step < h ? m->cs_last_step : 0.0);
        if (status != fmi2OK) return status;
        m->cs_restart = 0;
    }
    memcpy(m->cs_inputs, u, sizeof u);
    if (going_on) w->inputs = inputs; /* (restart() sets them: it may make a new workspace) */
    /* CVODE steps past the step's end by less than a communication step: its steps stay as long as when it
       stopped at every communication point */
    CVodeSetMaxStep(w->mem, inst->s.r[VR_cs_max_step] > 0 ? fmin(inst->s.r[VR_cs_max_step], h) : h);
    w->live = 0; /* until this step ends well */
    for (;;) {
        double tev;
        CVodeGetCurrentTime(w->mem, &tn);
        if (!(w->pending && w->t_pending <= tend + margin)) {
            if (tn >= tend - margin) break; /* CVODE's last step reaches the step's end */
            flag = CVode(w->mem, tend, w->y, &tret, CV_ONE_STEP);
            if (flag < 0)
                return fmu_error(inst, "fmi2DoStep: CVODE failed with flag %d at t = %.9g (step from %.9g, size %g)",
                                 flag, tret, t, h);
            if (flag == CV_ROOT_RETURN || flag == CV_TSTOP_RETURN) { /* a state or a time event */
                w->pending = 1;
                w->t_pending = tret;
            }
            continue;
        }
        /* the event at t_pending, in this step */
        tev = w->t_pending;
        w->pending = 0;
        if (tev >= tend - TIME_EVENT_MARGIN * fmax(1.0, fabs(tend)) && tev == w->tstop)
            continue; /* a time event at the step's end: the next doStep's update handles it */
        if (solution_at(w, tev) != 0) return fmu_error(inst, "fmi2DoStep: no solution at t = %.9g", tev);
        inst->s.time = tev;
        w->st.evals++;
        if (plant_evaluate_at(inst, tev, w->full, dx, &o) != 0)
            return fmu_error(inst, "fmi2DoStep: the right-hand side is not finite at t = %.9g", tev);
        plant_check_fall(inst, &o, &terminate);
        if (!terminate && plant_human_update_from(inst, &o, w->full) < 0) /* its resets into w->full */
            return fmu_error(inst, "fmi2DoStep: the right-hand side is not finite at t = %.9g", tev);
        if (!terminate && stalled_just_now(inst)) plant_check_fall(inst, &o, &terminate);
        if (terminate) return fell_at(inst, w->full, tev);
        if (tend - tev > margin) {
            if (++restarts > 10000)
                return fmu_error(inst, "fmi2DoStep: more than 10000 events in one step (chattering at t = %.9g)", tev);
            memcpy(x, w->full, sizeof x);
            status = restart(inst, &w, x, &inputs, tev, 0.0);
            if (status != fmi2OK) return status;
        } else {
            ended_on_event = 1; /* the state of the event is the step's end; the next doStep restarts */
            break;
        }
    }
    /* the state at the step's end: CVODE's dense output (a step end within the margin beyond CVODE's time
       is taken as that time) */
    if (!ended_on_event) {
        CVodeGetCurrentTime(w->mem, &tn);
        if (solution_at(w, tend < tn ? tend : tn) != 0)
            return fmu_error(inst, "fmi2DoStep: no solution at t = %.9g", tend);
    }
    inst->s.time = tend;
    plant_write_states(inst, w->full);
    inst->s.outputs_stale = 1;
    CVodeGetLastStep(w->mem, &hlast);
    CVodeGetCurrentStep(w->mem, &hnext);
    m->cs_last_step = hnext; /* the step CVODE would take next */
    m->cs_jac_age++;
    m->cs_restart = ended_on_event;
    w->live = 1;
    w->t_live = tend;
    memcpy(w->x_live, w->full, sizeof w->x_live);
    /* the outputs now (the host reads them next), and the fall check on them */
    w->st.evals++;
    if (plant_outputs_now(inst, &w->o_live) == 0)
        plant_check_fall(inst, &w->o_live, &terminate);
    else
        w->live = 0; /* the next doStep evaluates again and reports it */
    collect_stats(w);
    if (inst->logging_on) {
        /* the counts of this doStep; plant evaluations: CVODE's right-hand sides, the Jacobian's columns,
           events and the outputs at the end (not the human update at the start, which
           uses those of the last doStep when it went on from there) */
        const long *n = w->st.n;
        fmu_log(inst, fmi2OK, "logAll",
                "doStep %.9g + %g: %d states, %ld steps, %ld rhs, %ld jacobians, %ld root evaluations, "
                "%ld convergence failures, %ld error test failures, %ld setups, last step %g, %d restarts, "
                "%ld plant evaluations",
                t, h, w->n, n[ST_STEPS], n[ST_RHS], n[ST_JAC], n[ST_ROOTS], n[ST_CONV_FAILS], n[ST_ERR_FAILS],
                n[ST_SETUPS], hlast, w->st.restarts, w->st.evals);
    }
    return fmi2OK;
}
