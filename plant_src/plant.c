/*
 * The plant's right-hand side: hybrid dynamics of the chain (exact partitioned mass-matrix formulation:
 * forward joints get their accelerations from H_FF qdd_F = tau_F - C_F - H_FI qdd_I, inverse and locked
 * joints get their torques tau_I = H_IF qdd_F + H_II qdd_I + C_I), compliant ground, devices, human
 * stand-in and the energy audit. No allocation: all work arrays live on the stack (NJ = 10).
 */
#include <math.h>
#include <string.h>

#include "devices.h"
#include "ground.h"
#include "human.h"
#include "human_walk.h"
#include "plant.h"

void plant_contact_point(const PlantParams *p, int c, int *joint, double r[2]) {
    r[0] = r[1] = 0.0;
    switch (c) {
    case C_HEEL: *joint = J_ANKLE; r[0] = p->x_heel; r[1] = -p->y_foot; break;
    case C_BALL: *joint = J_ANKLE; r[0] = p->x_ball; r[1] = -p->y_foot; break;
    case C_ANKLE: *joint = J_ANKLE; break;
    case C_KNEE: *joint = J_KNEE; break;
    case C_HIP: *joint = J_HIP; break;
    default: *joint = J_TRUNK_ROT; r[1] = p->l_trunk; break;
    }
}

/* Solves A z = b in place (A symmetric positive definite, n x n stored in the leading block). */
static int cholesky_solve(double A[NJ][NJ], double b[NJ], int n) {
    int i, j, k;
    for (j = 0; j < n; j++) {
        double d = A[j][j];
        for (k = 0; k < j; k++) d -= A[j][k] * A[j][k];
        if (!(d > 0.0)) return -1;
        d = sqrt(d);
        A[j][j] = d;
        for (i = j + 1; i < n; i++) {
            double s = A[i][j];
            for (k = 0; k < j; k++) s -= A[i][k] * A[j][k];
            A[i][j] = s / d;
        }
    }
    for (i = 0; i < n; i++) {
        double s = b[i];
        for (k = 0; k < i; k++) s -= A[i][k] * b[k];
        b[i] = s / A[i][i];
    }
    for (i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (k = i + 1; k < n; k++) s -= A[k][i] * b[k];
        b[i] = s / A[i][i];
    }
    return 0;
}

int plant_rhs(const PlantParams *p, const PlantInputs *u, double t, const double x[NX], double dx[NX],
              PlantOutputs *out) {
    double q[NJ], qd[NJ], qdd[NJ], tau_app[NJ], tau_human[NJ], tau_dev[NJ], C[NJ], tau[NJ];
    double fext[NJ][3], H[NJ][NJ], A[NJ][NJ], b[NJ], vorg[NJ][2], wf[NJ];
    double pw[NE];
    double stored = 0.0, stored_ground = 0.0, grf[2] = {0.0, 0.0};
    int fidx[NJ], needed[NJ], nf = 0, j, c, i;
    Kinematics k;
    KneeDevice kd;
    HumanAction h;
    double ankle_tau, ankle_diss, ankle_stored, slip = 0.0;

    memset(fext, 0, sizeof fext);
    memset(pw, 0, sizeof pw);
    for (j = 0; j < NJ; j++) {
        int locked = p->mode[j] == MODE_LOCKED;
        q[j] = locked ? 0.0 : x[X_Q + j];
        qd[j] = locked ? 0.0 : x[X_QD + j];
        tau_dev[j] = 0.0;
    }
    plant_kinematics(p, q, &k);
    plant_velocities(&k, qd, vorg, wf);

    /* ground contact at every point */
    for (c = 0; c < NC; c++) {
        int jb;
        double r[2], pos[2], vel[2], cs, sn;
        GroundContact g;
        plant_contact_point(p, c, &jb, r);
        cs = k.cphi[jb];
        sn = k.sphi[jb];
        pos[0] = k.org[jb][0] + cs * r[0] - sn * r[1];
        pos[1] = k.org[jb][1] + sn * r[0] + cs * r[1];
        vel[0] = vorg[jb][0] - wf[jb] * (pos[1] - k.org[jb][1]);
        vel[1] = vorg[jb][1] + wf[jb] * (pos[0] - k.org[jb][0]);
        ground_contact(p, pos[1], vel[0], vel[1], x[X_U + c], &g);
        fext[jb][0] += g.ft;
        fext[jb][1] += g.fn;
        fext[jb][2] += pos[0] * g.fn - pos[1] * g.ft;
        dx[X_U + c] = g.du;
        pw[E_GROUND_NORMAL] += g.diss_normal;
        pw[E_GROUND_TANGENTIAL] += g.absorbed_tangential;
        stored_ground += g.stored;
        if (c < NC_FOOT) {
            grf[0] += g.ft;
            grf[1] += g.fn;
        }
        if (out) {
            out->pt[c][0] = pos[0];
            out->pt[c][1] = pos[1];
            out->ptv[c][0] = vel[0];
            out->ptv[c][1] = vel[1];
            out->fn[c] = g.fn;
            out->ft[c] = g.ft;
            out->stick[c] = g.stick_margin;
        }
    }

    /* human side: the human controller, or the stand-in */
    if (u->human) {
        human_walk_action(&p->human, u->human, t, q, qd, x + X_H, &h, dx + X_H, &slip);
    } else {
        human_standin(p, u, t, q, qd, &h);
        for (i = 0; i < NXH; i++) dx[X_H + i] = 0.0;
    }
    for (j = 0; j < NJ; j++) tau_human[j] = h.tau[j];

    /* devices */
    knee_device(p, u, q[J_KNEE], qd[J_KNEE], x[X_GEAR], x[X_ROTOR], &kd);
    tau_dev[J_KNEE] = kd.torque;
    dx[X_GEAR] = kd.dgear;
    dx[X_ROTOR] = kd.drotor;
    pw[E_KNEE_DISS] = kd.diss;
    pw[E_MOTOR] = kd.motor_power;
    stored += kd.stored;
    ankle_device(p, q[J_ANKLE], qd[J_ANKLE], &ankle_tau, &ankle_diss, &ankle_stored);
    tau_dev[J_ANKLE] = ankle_tau;
    pw[E_ANKLE_DISS] = ankle_diss;
    stored += ankle_stored;
    if (p->socket_enabled) {
        double ts, ds, ss;
        socket_device(p->k_socket, p->c_socket, q[J_SOCKET_Y], qd[J_SOCKET_Y], &ts, &ds, &ss);
        tau_dev[J_SOCKET_Y] = ts;
        pw[E_SOCKET_DISS] += ds;
        stored += ss;
        socket_device(p->k_socket_rot, p->c_socket_rot, q[J_SOCKET_ROT], qd[J_SOCKET_ROT], &ts, &ds, &ss);
        tau_dev[J_SOCKET_ROT] = ts;
        pw[E_SOCKET_DISS] += ds;
        stored += ss;
    }
    if (p->knee_device == KNEE_POWERED) {
        pw[E_ACT_WORK] = qd[J_KNEE] * kd.actuator_torque;
        pw[E_ROTOR_POS] = kd.motor_power > 0.0 ? kd.motor_power : 0.0;
        pw[E_ROTOR_NEG] = kd.motor_power < 0.0 ? kd.motor_power : 0.0;
        pw[E_ELEC_POS] = kd.elec_power > 0.0 ? kd.elec_power : 0.0;
        pw[E_ELEC_NEG] = kd.elec_power < 0.0 ? kd.elec_power : 0.0;
        pw[E_JOULE] = kd.joule;
    }

    /* applied generalized forces and known accelerations */
    for (j = 0; j < NJ; j++) {
        double ext = u->torque_ext[j];
        if (j == J_TRUNK_X) ext += u->force_x_ext;
        if (j == J_TRUNK_Y) ext += u->force_y_ext;
        tau_app[j] = ext + tau_human[j] + tau_dev[j];
        pw[E_EXTERNAL] += ext * qd[j];
        pw[E_HUMAN] += tau_human[j] * qd[j];
        if (p->mode[j] == MODE_FORWARD) {
            fidx[nf++] = j;
            qdd[j] = 0.0;
        } else if (p->mode[j] == MODE_INVERSE) {
            qdd[j] = u->qdd_ref[j] + h.qdd_ref[j];
        } else {
            qdd[j] = 0.0;
        }
    }

    /* hybrid dynamics */
    plant_rnea(&k, qd, qdd, p->gravity, (const double(*)[3])fext, C);
    /* a locked joint's row only for its torque output: without outputs its torque is not needed (it does no
       work, qd = 0) */
    for (j = 0; j < NJ; j++) needed[j] = out != NULL || p->mode[j] != MODE_LOCKED;
    plant_mass_matrix(&k, needed, H);
    for (i = 0; i < nf; i++) {
        b[i] = tau_app[fidx[i]] - C[fidx[i]];
        for (j = 0; j < nf; j++) A[i][j] = H[fidx[i]][fidx[j]];
    }
    if (nf > 0 && cholesky_solve(A, b, nf) != 0) return -1;
    for (i = 0; i < nf; i++) qdd[fidx[i]] = b[i];
    for (j = 0; j < NJ; j++) {
        if (p->mode[j] == MODE_FORWARD) {
            tau[j] = tau_app[j];
        } else if (!needed[j]) {
            tau[j] = 0.0;
        } else {
            double s = C[j];
            for (i = 0; i < nf; i++) s += H[j][fidx[i]] * qdd[fidx[i]];
            tau[j] = s;
            pw[E_PRESCRIBED] += (s - tau_app[j]) * qd[j];
        }
    }
    for (j = 0; j < NJ; j++) {
        int locked = p->mode[j] == MODE_LOCKED;
        dx[X_Q + j] = locked ? 0.0 : qd[j];
        dx[X_QD + j] = locked ? 0.0 : qdd[j];
    }
    for (i = 0; i < NE; i++) dx[X_E + i] = pw[i];
    for (i = 0; i < NX; i++)
        if (!isfinite(dx[i])) return -1;

    if (out) {
        for (j = 0; j < NJ; j++) {
            out->q[j] = q[j];
            out->qd[j] = qd[j];
            out->qdd[j] = qdd[j];
            out->tau[j] = tau[j];
            out->tau_applied[j] = tau_app[j];
        }
        out->knee_torque = kd.torque;
        out->damper_torque = kd.damper_torque;
        out->actuator_torque = kd.actuator_torque;
        out->stop_torque = kd.stop_torque;
        out->stop_pen_ext = kd.pen_ext;
        out->stop_pen_flx = kd.pen_flx;
        out->ankle_torque = -ankle_tau;
        out->motor_current = kd.current;
        out->motor_voltage = kd.voltage;
        out->motor_velocity = p->knee_device == KNEE_POWERED ? x[X_ROTOR] : 0.0;
        out->electrical_power = kd.elec_power;
        out->rotor_power = kd.motor_power;
        out->grf[0] = grf[0];
        out->grf[1] = grf[1];
        out->trunk_force[0] = h.trunk_force[0];
        out->trunk_force[1] = h.trunk_force[1];
        out->human_state = h.state;
        out->slip_force = slip;
        out->hip_ref_rough = u->human ? human_rough_hip(u->human, x + X_H, t) : 0.0;
        out->hip_ref = u->human ? x[X_H + XH_HIP] : 0.0;
        out->trunk_ref = u->human ? x[X_H + XH_TRUNK] : 0.0;
        out->hip[0] = k.org[J_HIP][0];
        out->hip[1] = k.org[J_HIP][1];
        plant_energy(&k, qd, p->gravity, &out->kinetic, &out->potential);
        out->stored = stored + stored_ground;
        out->ground_elastic = stored_ground;
        for (i = 0; i < NE; i++) out->power[i] = pw[i];
    }
    return 0;
}

int plant_energies_in_use(const PlantParams *p, int index[NE]) {
    int e, n = 0;
    for (e = 0; e < NE; e++) {
        int powered_only = e == E_MOTOR || e == E_ACT_WORK || e == E_ROTOR_POS || e == E_ROTOR_NEG ||
                           e == E_ELEC_POS || e == E_ELEC_NEG || e == E_JOULE; /* knee_device's, set above */
        if (powered_only && p->knee_device != KNEE_POWERED) continue;
        if (e == E_SOCKET_DISS && !p->socket_enabled) continue;
        index[n++] = e;
    }
    return n;
}

void plant_event_indicators(const PlantParams *p, const PlantOutputs *o, double z[NZ]) {
    int c;
    for (c = 0; c < NC; c++) z[Z_CONTACT + c] = o->pt[c][1];
    for (c = 0; c < NC_FOOT; c++) z[Z_STICK + c] = o->stick[c] / (p->k_ground > 0 ? p->k_ground : 1.0);
    z[Z_STOP_EXT] = o->stop_pen_ext;
    z[Z_STOP_FLX] = o->stop_pen_flx;
}

void plant_event_indicators_of_state(const PlantParams *p, const HumanWalkState *human, const double x[NX],
                                     double z[NZ]) {
    ResidualFoot foot = {0.0, 0.0, 0.0};
    double q[NJ], qd[NJ], vorg[NJ][2], wf[NJ];
    Kinematics k;
    int j, c;
    for (j = 0; j < NJ; j++) {
        int locked = p->mode[j] == MODE_LOCKED;
        q[j] = locked ? 0.0 : x[X_Q + j];
        qd[j] = locked ? 0.0 : x[X_QD + j];
    }
    plant_kinematics(p, q, &k);
    plant_velocities(&k, qd, vorg, wf);
    for (c = 0; c < NC; c++) {
        int jb;
        double r[2], pos[2], cs, sn;
        plant_contact_point(p, c, &jb, r);
        cs = k.cphi[jb];
        sn = k.sphi[jb];
        pos[0] = k.org[jb][0] + cs * r[0] - sn * r[1];
        pos[1] = k.org[jb][1] + sn * r[0] + cs * r[1];
        z[Z_CONTACT + c] = pos[1];
        if (c == C_HEEL) foot.heel_x = pos[0];
        if (c < NC_FOOT) {
            double vx = vorg[jb][0] - wf[jb] * (pos[1] - k.org[jb][1]);
            double vy = vorg[jb][1] + wf[jb] * (pos[0] - k.org[jb][0]);
            GroundContact g;
            ground_contact(p, pos[1], vx, vy, x[X_U + c], &g);
            z[Z_STICK + c] = g.stick_margin / (p->k_ground > 0 ? p->k_ground : 1.0);
            if (c == C_HEEL) foot.heel_force = g.fn;
        }
    }
    z[Z_STOP_EXT] = q[J_KNEE] + p->stop_ext;
    z[Z_STOP_FLX] = -q[J_KNEE] - p->stop_flx;
    z[Z_COLLAPSE] = k.org[J_HIP][1] - p->collapse_hip_height;
    if (human) {
        foot.lowest_y = fmin(z[Z_CONTACT + C_HEEL], z[Z_CONTACT + C_BALL]);
        human_walk_indicators(&p->human, human, q, qd, x + X_H, &foot, z + Z_HUMAN);
    } else {
        for (c = 0; c < NZH; c++) z[Z_HUMAN + c] = 1.0;
    }
}
