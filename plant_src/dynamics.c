/*
 * Planar multibody chain: kinematics, recursive Newton-Euler (world frame), mass matrix
 * (composite-body form) and energies. No allocation; everything on the caller's stack.
 */
#include <math.h>
#include <string.h>

#include "plant.h"

/* joint types */
enum { PX, PY, REV };
static const int JOINT_TYPE[NJ] = {PX, PY, REV, REV, PY, REV, REV, PY, REV, REV};

static void joint_offset(const PlantParams *p, int j, double r[2]) {
    r[0] = 0.0;
    r[1] = 0.0;
    switch (j) {
    case J_SOCKET_Y: r[1] = -0.5 * p->l_thigh; break;
    case J_KNEE: r[1] = -0.5 * p->l_thigh; break;
    case J_TUBE_Y: r[1] = -p->l_calf; break;
    case J_ANKLE: r[1] = -(p->l_shank - p->l_calf); break;
    default: break;
    }
}

static int body_of_joint(int j) {
    switch (j) {
    case J_TRUNK_ROT: return B_TRUNK;
    case J_HIP: return B_THIGH;
    case J_KNEE: return B_CALF;
    case J_ANKLE: return B_FOOT;
    default: return -1;
    }
}

void plant_kinematics(const PlantParams *p, const double q[NJ], Kinematics *k) {
    double o[2] = {0.0, 0.0}, phi = 0.0, c = 1.0, s = 0.0;
    int j;
    for (j = 0; j < NJ; j++) {
        double r[2];
        int b = body_of_joint(j);
        joint_offset(p, j, r);
        k->pre[j][0] = o[0] + c * r[0] - s * r[1];
        k->pre[j][1] = o[1] + s * r[0] + c * r[1];
        k->revolute[j] = JOINT_TYPE[j] == REV;
        if (JOINT_TYPE[j] == REV) {
            k->axis[j][0] = k->axis[j][1] = 0.0;
            k->org[j][0] = k->pre[j][0];
            k->org[j][1] = k->pre[j][1];
            if (q[j] != 0.0) {
                phi += q[j];
                c = cos(phi);
                s = sin(phi);
            }
        } else {
            double e0 = JOINT_TYPE[j] == PX ? 1.0 : 0.0, e1 = 1.0 - e0;
            k->axis[j][0] = c * e0 - s * e1;
            k->axis[j][1] = s * e0 + c * e1;
            k->org[j][0] = k->pre[j][0] + k->axis[j][0] * q[j];
            k->org[j][1] = k->pre[j][1] + k->axis[j][1] * q[j];
        }
        k->phi[j] = phi;
        k->cphi[j] = c;
        k->sphi[j] = s;
        o[0] = k->org[j][0];
        o[1] = k->org[j][1];
        if (b >= 0) {
            double cb = c, sb = s;
            k->m[j] = p->mass[b];
            k->I[j] = p->inertia[b];
            k->com[j][0] = o[0] + cb * p->com[b][0] - sb * p->com[b][1];
            k->com[j][1] = o[1] + sb * p->com[b][0] + cb * p->com[b][1];
        } else {
            k->m[j] = 0.0;
            k->I[j] = 0.0;
            k->com[j][0] = o[0];
            k->com[j][1] = o[1];
        }
    }
}

void plant_rnea(const Kinematics *k, const double qd[NJ], const double qdd[NJ], double gravity,
                const double fext[NJ][3], double tau[NJ]) {
    double w = 0.0, al = 0.0, v[2] = {0.0, 0.0}, a[2] = {0.0, gravity}; /* base acceleration -g */
    double f[NJ][3];
    double F[2] = {0.0, 0.0}, M = 0.0;
    double prev[2] = {0.0, 0.0};
    int j;
    for (j = 0; j < NJ; j++) {
        double d0 = k->pre[j][0] - prev[0], d1 = k->pre[j][1] - prev[1], c0, c1, ac0, ac1;
        /* point where the joint sits */
        v[0] += -w * d1;
        v[1] += w * d0;
        a[0] += -al * d1 - w * w * d0;
        a[1] += al * d0 - w * w * d1;
        if (k->revolute[j]) {
            w += qd[j];
            al += qdd[j];
        } else {
            double s0 = k->org[j][0] - k->pre[j][0], s1 = k->org[j][1] - k->pre[j][1];
            double ax0 = k->axis[j][0], ax1 = k->axis[j][1];
            v[0] += -w * s1 + ax0 * qd[j];
            v[1] += w * s0 + ax1 * qd[j];
            a[0] += -al * s1 - w * w * s0 - 2.0 * w * ax1 * qd[j] + ax0 * qdd[j];
            a[1] += al * s0 - w * w * s1 + 2.0 * w * ax0 * qd[j] + ax1 * qdd[j];
        }
        prev[0] = k->org[j][0];
        prev[1] = k->org[j][1];
        c0 = k->com[j][0] - prev[0];
        c1 = k->com[j][1] - prev[1];
        ac0 = a[0] - al * c1 - w * w * c0;
        ac1 = a[1] + al * c0 - w * w * c1;
        f[j][0] = k->m[j] * ac0;
        f[j][1] = k->m[j] * ac1;
        f[j][2] = k->I[j] * al + k->com[j][0] * f[j][1] - k->com[j][1] * f[j][0];
        if (fext) {
            f[j][0] -= fext[j][0];
            f[j][1] -= fext[j][1];
            f[j][2] -= fext[j][2];
        }
    }
    for (j = NJ - 1; j >= 0; j--) {
        F[0] += f[j][0];
        F[1] += f[j][1];
        M += f[j][2];
        if (k->revolute[j])
            tau[j] = M - (k->org[j][0] * F[1] - k->org[j][1] * F[0]);
        else
            tau[j] = k->axis[j][0] * F[0] + k->axis[j][1] * F[1];
    }
}

void plant_mass_matrix(const Kinematics *k, const int needed[NJ], double H[NJ][NJ]) {
    /* composite (suffix) sums of mass, first moment and second moment about the world origin */
    double mt = 0.0, S[2] = {0.0, 0.0}, Q = 0.0;
    int j, i;
    for (j = NJ - 1; j >= 0; j--) {
        double F0, F1, Mz;
        mt += k->m[j];
        S[0] += k->m[j] * k->com[j][0];
        S[1] += k->m[j] * k->com[j][1];
        Q += k->I[j] + k->m[j] * (k->com[j][0] * k->com[j][0] + k->com[j][1] * k->com[j][1]);
        if (!needed[j]) continue;
        if (k->revolute[j]) {
            /* unit angular acceleration about org[j] of everything from body j on */
            double r0 = S[0] - mt * k->org[j][0], r1 = S[1] - mt * k->org[j][1];
            F0 = -r1;
            F1 = r0;
            Mz = Q - (S[0] * k->org[j][0] + S[1] * k->org[j][1]);
        } else {
            F0 = mt * k->axis[j][0];
            F1 = mt * k->axis[j][1];
            Mz = S[0] * k->axis[j][1] - S[1] * k->axis[j][0];
        }
        for (i = 0; i <= j; i++) {
            double h;
            if (!needed[i]) continue;
            if (k->revolute[i])
                h = Mz - (k->org[i][0] * F1 - k->org[i][1] * F0);
            else
                h = k->axis[i][0] * F0 + k->axis[i][1] * F1;
            H[i][j] = h;
            H[j][i] = h;
        }
    }
}

void plant_energy(const Kinematics *k, const double qd[NJ], double gravity, double *kinetic, double *potential) {
    double w = 0.0, v[2] = {0.0, 0.0}, prev[2] = {0.0, 0.0}, T = 0.0, V = 0.0;
    int j;
    for (j = 0; j < NJ; j++) {
        double d0 = k->pre[j][0] - prev[0], d1 = k->pre[j][1] - prev[1];
        v[0] += -w * d1;
        v[1] += w * d0;
        if (k->revolute[j]) {
            w += qd[j];
        } else {
            double s0 = k->org[j][0] - k->pre[j][0], s1 = k->org[j][1] - k->pre[j][1];
            v[0] += -w * s1 + k->axis[j][0] * qd[j];
            v[1] += w * s0 + k->axis[j][1] * qd[j];
        }
        prev[0] = k->org[j][0];
        prev[1] = k->org[j][1];
        if (k->m[j] > 0.0 || k->I[j] > 0.0) {
            double c0 = k->com[j][0] - prev[0], c1 = k->com[j][1] - prev[1];
            double vc0 = v[0] - w * c1, vc1 = v[1] + w * c0;
            T += 0.5 * k->m[j] * (vc0 * vc0 + vc1 * vc1) + 0.5 * k->I[j] * w * w;
            V += k->m[j] * gravity * k->com[j][1];
        }
    }
    *kinetic = T;
    *potential = V;
}

void plant_velocities(const Kinematics *k, const double qd[NJ], double v[NJ][2], double w[NJ]) {
    double om = 0.0, vv[2] = {0.0, 0.0}, prev[2] = {0.0, 0.0};
    int j;
    for (j = 0; j < NJ; j++) {
        double d0 = k->pre[j][0] - prev[0], d1 = k->pre[j][1] - prev[1];
        vv[0] += -om * d1;
        vv[1] += om * d0;
        if (k->revolute[j]) {
            om += qd[j];
        } else {
            double s0 = k->org[j][0] - k->pre[j][0], s1 = k->org[j][1] - k->pre[j][1];
            vv[0] += -om * s1 + k->axis[j][0] * qd[j];
            vv[1] += om * s0 + k->axis[j][1] * qd[j];
        }
        prev[0] = k->org[j][0];
        prev[1] = k->org[j][1];
        v[j][0] = vv[0];
        v[j][1] = vv[1];
        w[j] = om;
    }
}
