/*
 * Human stand-in (human.enabled = false): with human.support = 1 half the body weight pushes the trunk up,
 * the trunk rotation and the hip are held at zero by impedances (standing gains of section 4) and the
 * trunk's forward motion is braked (F_x = -50 qd1, the paper's Stand state).
 */
#include "human.h"

void human_standin(const PlantParams *p, const PlantInputs *u, double t, const double q[NJ], const double qd[NJ],
                   HumanAction *h) {
    int j;
    (void)u;
    (void)t;
    for (j = 0; j < NJ; j++) h->tau[j] = h->qdd_ref[j] = 0.0;
    h->trunk_force[0] = h->trunk_force[1] = 0.0;
    h->state = 0;
    if (!p->human_support) return;
    h->trunk_force[0] = -p->support_brake * qd[J_TRUNK_X];
    h->trunk_force[1] = 0.5 * p->total_mass * p->gravity;
    h->tau[J_TRUNK_X] = h->trunk_force[0];
    h->tau[J_TRUNK_Y] = h->trunk_force[1];
    h->tau[J_TRUNK_ROT] = -p->support_trunk_k * q[J_TRUNK_ROT] - p->support_trunk_d * qd[J_TRUNK_ROT];
    /* hip impedance tau_4 = -P_h (q4 - q4r) - D_h (qd4 - qd4r) with q4r = theta_hr - q3r = 0 */
    h->tau[J_HIP] = -p->support_hip_k * q[J_HIP] - p->support_hip_d * qd[J_HIP];
}
