/*
 * The human controller of Driessen et al. (2023) section 4 (human.enabled = true): the state machine of
 * Fig. 3 driven by the intent inputs walk and speed_cmd, rough hip and trunk templates scaled by the
 * estimated cycle time and stitched at each residual heel strike, smooth references from the
 * second-order filter of eq. 1 (continuous states), the hip impedance, the SLIP intact leg with thrust,
 * accelerate/brake and lift forces, and the standing support.
 *
 * Pure functions of (parameters, discrete state, time, joint state, the controller's continuous states xh);
 * the discrete state and the held continuous states (K_thrust, x~_cyc, the accelerate force, the floor points)
 * change only in human_walk_event, called at FMI events.
 */
#ifndef HUMAN_WALK_H
#define HUMAN_WALK_H

#include "human.h"
#include "human_types.h"

/* Top level and the two leg machines (Fig. 3). human_state = 0 standing, else 100 + 10 r + i. */
enum { HUMAN_STAND = 0, HUMAN_WALK = 1 };
enum { RESIDUAL_START = 1, RESIDUAL_CYCLE = 2, RESIDUAL_STOP = 3 };
enum { INTACT_SWING = 1, INTACT_STANCE = 2, INTACT_DOUBLE_SUPPORT = 4 };
/* Rough hip templates (Fig. 4). */
enum { TEMPLATE_STAND, TEMPLATE_START, TEMPLATE_CYCLE, TEMPLATE_STOP };

/* Residual foot seen by the human: the lowest of heel and ball, and the heel's x. */
typedef struct {
    double lowest_y, heel_x, heel_force; /* lowest point's height, heel x (absolute), heel's ground force */
} ResidualFoot;

/* Sets the discrete state and all of xh (the continuous states) for a start at t, standing or walking. */
void human_walk_start(const HumanParams *hp, HumanWalkState *s, double t, int walking, double speed,
                      const double q[NJ], const ResidualFoot *foot, double xh[NXH]);
void human_walk_action(const HumanParams *hp, const HumanWalkState *s, double t, const double q[NJ],
                       const double qd[NJ], const double xh[NXH], HumanAction *a, double dxh[NXH],
                       double *slip_force);
void human_walk_indicators(const HumanParams *hp, const HumanWalkState *s, const double q[NJ],
                           const double qd[NJ], const double xh[NXH], const ResidualFoot *foot, double z[NZH]);
/* Applies every transition whose condition holds, with the resets of xh's held states and floor points (in
   place); returns 1 if the discrete state changed. next_event is set to the next time event (or a huge value).
   Messages of transitions go to log (may be NULL). */
int human_walk_event(const HumanParams *hp, HumanWalkState *s, double t, int walk, double speed,
                     const double q[NJ], const double qd[NJ], const ResidualFoot *foot, double xh[NXH],
                     double *next_event, void (*log)(void *context, const char *message), void *log_context);
/* t~_cyc = x~_cyc / the intended speed it was set for (s) */
double human_cycle_time(const HumanWalkState *s, const double xh[NXH]);
double human_rough_hip(const HumanWalkState *s, const double xh[NXH], double t);
double human_rough_trunk(const HumanParams *hp, const HumanWalkState *s);
int human_state_code(const HumanWalkState *s);
double human_touchdown_height(const HumanParams *hp);

#endif
