/*
 * Initial states: init.mode 0 (as given), 1 (standing at rest in static equilibrium: trunk height and the
 * forward leg joints solved by Newton's method on the static joint-torque balance), 2 (the cyclic walking
 * start of section 5.1 of the reduced-order paper).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "plant.h"

#define DEG (3.14159265358979323846 / 180.0)

static void set_defaults(const PlantParams *p, double x[NX]) {
    int c;
    (void)p;
    for (c = 0; c < NC; c++) x[X_U + c] = 0.0;
    x[X_GEAR] = -x[X_Q + J_KNEE];
    x[X_ROTOR] = p->knee_device == KNEE_POWERED ? -x[X_QD + J_KNEE] * p->n_gear : 0.0;
    for (c = 0; c < NE; c++) x[X_E + c] = 0.0;
}

/* lowest foot point (heel or ball) for the configuration in x */
static double lowest_foot_point(const PlantParams *p, const double x[NX]) {
    Kinematics k;
    double q[NJ], lo = 1e300;
    int j, c;
    for (j = 0; j < NJ; j++) q[j] = p->mode[j] == MODE_LOCKED ? 0.0 : x[X_Q + j];
    plant_kinematics(p, q, &k);
    for (c = 0; c < NC_FOOT; c++) {
        int jb;
        double r[2], y;
        plant_contact_point(p, c, &jb, r);
        y = k.org[jb][1] + k.sphi[jb] * r[0] + k.cphi[jb] * r[1];
        if (y < lo) lo = y;
    }
    return lo;
}

/* Powered knee at rest: the rotor is in equilibrium when the series spring carries the motor torque
   (friction vanishes at rest), i.e. gear = theta_k + n k_tau I / k_series with the current the limits allow. */
static void relax_drive(const PlantParams *p, const PlantInputs *u, double x[NX]) {
    double i = u->knee_current_cmd;
    if (!(i == i)) i = 0.0;
    if (i > p->i_max) i = p->i_max;
    if (i < -p->i_max) i = -p->i_max;
    if (p->r_motor > 0 && fabs(i) * p->r_motor > p->u_max) i = (i > 0 ? 1.0 : -1.0) * p->u_max / p->r_motor;
    x[X_GEAR] = -x[X_Q + J_KNEE];
    if (p->knee_device == KNEE_POWERED && p->k_series > 0) x[X_GEAR] += p->n_gear * p->k_tau * i / p->k_series;
}

/* static residual tau_applied - tau_needed at rest for the joints in idx */
static int static_residual(const PlantParams *pi, const PlantInputs *ui, double x[NX], const int *idx, int n,
                           double *res) {
    double dx[NX];
    PlantOutputs o;
    int i;
    relax_drive(pi, ui, x);
    if (plant_rhs(pi, ui, 0.0, x, dx, &o) != 0) return -1;
    for (i = 0; i < n; i++) res[i] = o.tau_applied[idx[i]] - o.tau[idx[i]];
    return 0;
}

static int solve_linear(double A[NJ][NJ], double b[NJ], int n) {
    int i, j, k;
    for (k = 0; k < n; k++) {
        int piv = k;
        for (i = k + 1; i < n; i++)
            if (fabs(A[i][k]) > fabs(A[piv][k])) piv = i;
        if (!(fabs(A[piv][k]) > 1e-300)) return -1;
        if (piv != k) {
            double tb = b[k];
            for (j = 0; j < n; j++) {
                double t = A[k][j];
                A[k][j] = A[piv][j];
                A[piv][j] = t;
            }
            b[k] = b[piv];
            b[piv] = tb;
        }
        for (i = k + 1; i < n; i++) {
            double f = A[i][k] / A[k][k];
            for (j = k; j < n; j++) A[i][j] -= f * A[k][j];
            b[i] -= f * b[k];
        }
    }
    for (i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (j = i + 1; j < n; j++) s -= A[i][j] * b[j];
        b[i] = s / A[i][i];
    }
    return 0;
}

static double norm(const double *r, int n) {
    double s = 0.0;
    int i;
    for (i = 0; i < n; i++) s += r[i] * r[i];
    return sqrt(s);
}

static int solve_standing(const PlantParams *p, const PlantInputs *u, double x[NX], char *msg, int msg_len) {
    static const int candidates[] = {J_TRUNK_Y, J_TRUNK_ROT, J_HIP, J_SOCKET_Y, J_SOCKET_ROT, J_KNEE, J_TUBE_Y, J_TUBE_ROT, J_ANKLE};
    PlantParams pi = *p;
    PlantInputs ui = *u;
    int idx[NJ], n = 0, j, it;
    double res[NJ], r0;
    for (j = 0; j < NJ; j++) {
        if (pi.mode[j] != MODE_LOCKED) pi.mode[j] = MODE_INVERSE;
        ui.qdd_ref[j] = 0.0;
    }
    for (j = 0; j < (int)(sizeof candidates / sizeof candidates[0]); j++)
        if (p->mode[candidates[j]] == MODE_FORWARD) idx[n++] = candidates[j];
    if (n == 0 || idx[0] != J_TRUNK_Y) {
        snprintf(msg, (size_t)msg_len, "init.mode = 1 needs a forward trunk_y joint");
        return -1;
    }
    x[X_Q + J_TRUNK_Y] -= lowest_foot_point(p, x) + 0.01;
    if (static_residual(&pi, &ui, x, idx, n, res) != 0) goto fail;
    r0 = norm(res, n);
    for (it = 0; it < 100 && r0 > 1e-9; it++) {
        double J[NJ][NJ], step[NJ], xs[NX], scale = 1.0, big = 0.0;
        int a, i;
        for (a = 0; a < n; a++) {
            double rp[NJ], h = 1e-7;
            memcpy(xs, x, sizeof xs);
            xs[X_Q + idx[a]] += h;
            if (static_residual(&pi, &ui, xs, idx, n, rp) != 0) goto fail;
            for (i = 0; i < n; i++) J[i][a] = (rp[i] - res[i]) / h;
        }
        for (i = 0; i < n; i++) step[i] = -res[i];
        if (solve_linear(J, step, n) != 0) goto fail;
        for (i = 0; i < n; i++)
            if (fabs(step[i]) > big) big = fabs(step[i]);
        if (big > 0.02) scale = 0.02 / big;
        for (;;) {
            double rt[NJ], r1;
            memcpy(xs, x, sizeof xs);
            for (i = 0; i < n; i++) xs[X_Q + idx[i]] += scale * step[i];
            if (static_residual(&pi, &ui, xs, idx, n, rt) == 0 && (r1 = norm(rt, n)) < r0) {
                memcpy(x, xs, sizeof xs);
                memcpy(res, rt, sizeof rt);
                r0 = r1;
                break;
            }
            scale *= 0.5;
            if (scale < 1e-6) goto fail;
        }
    }
    if (r0 > 1e-6) goto fail;
    return 0;
fail:
    snprintf(msg, (size_t)msg_len, "init.mode = 1: no static equilibrium found from the given joint angles "
             "(is the foot on the ground and the support on?)");
    return -1;
}

int plant_initial_state(const PlantParams *p, const PlantInputs *u, int init_mode, double speed,
                        const double q0[NJ], const double qd0[NJ], double x[NX], char *msg, int msg_len) {
    int j;
    memset(x, 0, sizeof(double) * NX);
    for (j = 0; j < NJ; j++) {
        int locked = p->mode[j] == MODE_LOCKED;
        x[X_Q + j] = locked ? 0.0 : q0[j];
        x[X_QD + j] = locked ? 0.0 : qd0[j];
    }
    if (init_mode == 1) {
        for (j = 0; j < NJ; j++) x[X_QD + j] = 0.0;
        set_defaults(p, x);
        if (solve_standing(p, u, x, msg, msg_len) != 0) return -1;
    } else if (init_mode == 2) {
        for (j = 0; j < NJ; j++) x[X_QD + j] = 0.0;
        x[X_Q + J_SOCKET_Y] = x[X_Q + J_SOCKET_ROT] = x[X_Q + J_TUBE_Y] = x[X_Q + J_TUBE_ROT] = 0.0;
        x[X_Q + J_TRUNK_ROT] = -4.0 * DEG;               /* theta_t = q3 */
        x[X_Q + J_HIP] = 25.0 * DEG - x[X_Q + J_TRUNK_ROT]; /* theta_h = q3 + q4 */
        x[X_Q + J_KNEE] = -6.0 * DEG;                    /* theta_k = -q5 */
        x[X_Q + J_ANKLE] = 0.0;                          /* theta_a = -q8 */
        x[X_QD + J_TRUNK_X] = 1.2 * speed;
        x[X_Q + J_TRUNK_Y] = 0.0;
        x[X_Q + J_TRUNK_Y] = -lowest_foot_point(p, x);
        set_defaults(p, x);
    } else {
        set_defaults(p, x);
    }
    for (j = 0; j < NX; j++)
        if (!isfinite(x[j])) {
            snprintf(msg, (size_t)msg_len, "initial state is not finite");
            return -1;
        }
    return 0;
}
