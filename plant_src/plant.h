/*
 * Plant core: planar multibody chain, compliant ground, prosthesis devices and the human stand-in.
 * Pure C99, independent of the FMI glue: everything works on PlantParams and a flat state vector.
 *
 * Conventions (docs/plant.md; Table 1 of the reduced-order paper): sagittal plane, x forward,
 * y up, angles counterclockwise positive, SI units. Joint order as in JOINT_* below.
 */
#ifndef PLANT_H
#define PLANT_H

#include "human_types.h"

/* Joints in chain order. */
enum { J_TRUNK_X, J_TRUNK_Y, J_TRUNK_ROT, J_HIP, J_SOCKET_Y, J_SOCKET_ROT, J_KNEE, J_TUBE_Y, J_TUBE_ROT,
       J_ANKLE, NJ };
/* Bodies with mass. */
enum { B_TRUNK, B_THIGH, B_CALF, B_FOOT, NB };
/* Contact points: foot points first, then the fall-detection points. */
enum { C_HEEL, C_BALL, C_ANKLE, C_KNEE, C_HIP, C_TRUNK_TOP, NC };
#define NC_FOOT 2
/* Joint modes (parameter joint.<name>.mode). */
enum { MODE_FORWARD = 0, MODE_INVERSE = 1, MODE_LOCKED = 2 };
/* Knee devices (parameter knee.device). */
enum { KNEE_NONE = 0, KNEE_DAMPER = 1, KNEE_POWERED = 2 };

/* Energy accumulators (continuous states, J). */
enum { E_GROUND_NORMAL, E_GROUND_TANGENTIAL, E_KNEE_DISS, E_ANKLE_DISS, E_SOCKET_DISS, E_MOTOR, E_HUMAN,
       E_EXTERNAL, E_PRESCRIBED, E_ACT_WORK, E_ROTOR_POS, E_ROTOR_NEG, E_ELEC_POS, E_ELEC_NEG, E_JOULE,
       NE };

/* Layout of the continuous state vector (the order of the states in model.yaml). */
#define X_Q 0
#define X_QD (X_Q + NJ)
#define X_U (X_QD + NJ)           /* tangential deformation per contact point */
#define X_GEAR (X_U + NC)         /* powered knee: gear output angle, flexion positive (rad) */
#define X_ROTOR (X_GEAR + 1)      /* powered knee: rotor speed, flexion positive (rad/s) */
#define X_E (X_ROTOR + 1)         /* energy accumulators */
#define X_H (X_E + NE)            /* human controller: reference filters, held per-stride values, floor points
                                     (human_types.h) */
#define NX (X_H + NXH)

/* Event indicators. */
enum { Z_CONTACT = 0, Z_STICK = Z_CONTACT + NC, Z_STOP_EXT = Z_STICK + NC_FOOT, Z_STOP_FLX, Z_COLLAPSE, Z_HUMAN,
       NZ = Z_HUMAN + NZH };

typedef struct {
    /* multibody */
    double mass[NB], inertia[NB], com[NB][2];
    double l_thigh, l_calf, l_shank, l_trunk, y_foot, x_heel, x_ball, gravity;
    int mode[NJ]; /* effective modes (socket joints locked unless enabled) */
    /* ground */
    double k_ground, d_ground, mu;
    /* knee */
    int knee_device;
    double k_knee, c_knee, stic_torque, stic_velocity;
    double stop_ext, stop_flx, stop_d, stop_t_half, stop_tc, stop_lambda_min;
    /* ankle and socket */
    double ankle_rest, k_ankle, c_ankle;
    int socket_enabled;
    double k_socket, c_socket, k_socket_rot, c_socket_rot;
    /* powered drive train */
    double k_tau, r_motor, i_max, u_max, j_rotor, n_gear;
    double fr_stiction[2], fr_coulomb[2], fr_viscous[2], fr_efficiency[2]; /* [0] forward, [1] backward */
    double fr_stribeck_velocity, fr_smoothing_velocity, fr_power_smoothing;
    double k_series, c_series;
    /* human stand-in */
    int human_enabled, human_support;
    double support_hip_k, support_hip_d, support_trunk_k, support_trunk_d, support_brake;
    double total_mass;
    double collapse_hip_height; /* a hip below this height is a fall (a collapse that no fall point shows) */
    HumanParams human; /* the human controller (human.enabled) */
    double init_q[NJ], init_qd[NJ]; /* init.q.*, init.qd.*: the initial state with init.mode 0 */
} PlantParams;

typedef struct {
    double knee_damping_cmd, knee_current_cmd, speed_cmd, force_x_ext, force_y_ext;
    int walk;
    double torque_ext[NJ], qdd_ref[NJ];
    const HumanWalkState *human; /* the human controller's discrete state; NULL: the stand-in */
} PlantInputs;

/* Everything the right-hand side computes besides the derivatives (the FMU outputs). */
typedef struct {
    double q[NJ], qd[NJ], qdd[NJ], tau[NJ], tau_applied[NJ];
    double pt[NC][2], ptv[NC][2];     /* contact point positions and velocities */
    double fn[NC], ft[NC], stick[NC]; /* normal, tangential force, stick margin */
    double knee_torque, damper_torque, actuator_torque, ankle_torque, stop_torque;
    double stop_pen_ext, stop_pen_flx; /* signed penetration into the end stops (rad, > 0 engaged) */
    double motor_current, motor_velocity, electrical_power, rotor_power, motor_voltage;
    double grf[2], trunk_force[2], hip[2];
    int human_state;
    double slip_force, hip_ref_rough, hip_ref, trunk_ref; /* human controller (0 for the stand-in) */
    double kinetic, potential, stored; /* energies (J); stored = ground_elastic + device springs */
    double ground_elastic;
    double power[NE];                  /* derivatives of the energy accumulators */
} PlantOutputs;

/* Kinematics of the chain at one q (world frame). */
typedef struct {
    double org[NJ][2];    /* origin of the frame after joint k */
    double pre[NJ][2];    /* point where joint k sits (end of the previous segment) */
    double phi[NJ];       /* orientation of the frame after joint k */
    double cphi[NJ], sphi[NJ]; /* its cosine and sine */
    double axis[NJ][2];   /* world axis of prismatic joint k */
    double com[NJ][2];    /* CoM of the body of joint k (== org when massless) */
    double m[NJ], I[NJ];  /* body mass and inertia per joint (0 for massless bodies) */
    int revolute[NJ];
} Kinematics;

void plant_kinematics(const PlantParams *p, const double q[NJ], Kinematics *k);
/* Recursive Newton-Euler in world coordinates: tau = H(q) qdd + C(q, qd) - J^T f_ext (gravity on if
   gravity_on). f_ext[body joint][3] = (Fx, Fy, moment about the world origin). */
void plant_rnea(const Kinematics *k, const double qd[NJ], const double qdd[NJ], double gravity,
                const double fext[NJ][3], double tau[NJ]);
/* H's rows and columns of the joints with needed[j] != 0 (the others are left as they are) */
void plant_mass_matrix(const Kinematics *k, const int needed[NJ], double H[NJ][NJ]);
/* World velocity of every frame origin and angular velocity of every frame. */
void plant_velocities(const Kinematics *k, const double qd[NJ], double v[NJ][2], double w[NJ]);
/* Contact point c: the joint whose body carries it and its coordinates in that frame. */
void plant_contact_point(const PlantParams *p, int c, int *joint, double r[2]);
/* Kinetic and potential energy of the chain. */
void plant_energy(const Kinematics *k, const double qd[NJ], double gravity, double *kinetic, double *potential);

/* Right-hand side: dx = f(t, x, u). out may be NULL. Returns 0, or -1 for a non-finite result. */
int plant_rhs(const PlantParams *p, const PlantInputs *u, double t, const double x[NX], double dx[NX],
              PlantOutputs *out);
/* Event indicators straight from a state (kinematics only, cheaper than the right-hand side). */
void plant_event_indicators_of_state(const PlantParams *p, const HumanWalkState *human, const double x[NX],
                                     double z[NZ]);
/* Event indicators from the last right-hand side outputs. */
void plant_event_indicators(const PlantParams *p, const PlantOutputs *o, double z[NZ]);
/* The energy accumulators whose powers plant_rhs can make nonzero under these parameters, into index[] (their
   count is returned); the others keep their values. */
int plant_energies_in_use(const PlantParams *p, int index[NE]);

/* Initial state for init.mode 0/1/2. Returns 0 on success, otherwise a message in msg. */
int plant_initial_state(const PlantParams *p, const PlantInputs *u, int init_mode, double speed,
                        const double q0[NJ], const double qd0[NJ], double x[NX], char *msg, int msg_len);

/* Devices (devices.c). */
double knee_stop_torque(const PlantParams *p, double q5, double qd5, double *diss_power, double *energy,
                        double *pen_ext, double *pen_flx);

#endif
