/* Prosthesis devices (devices.c). */
#ifndef DEVICES_H
#define DEVICES_H

#include "plant.h"

typedef struct {
    double torque;          /* tau_5 applied by the device (q5 convention): T_k */
    double damper_torque;   /* T_D */
    double actuator_torque; /* T_A (powered), q5 convention */
    double stop_torque;     /* end stops, q5 convention */
    double pen_ext, pen_flx;
    double diss, stored, motor_power;
    double current, voltage, elec_power, joule;
    double dgear, drotor;
} KneeDevice;

void knee_device(const PlantParams *p, const PlantInputs *u, double q5, double qd5, double gear, double rotor,
                 KneeDevice *r);
void ankle_device(const PlantParams *p, double q8, double qd8, double *torque, double *diss, double *stored);
void socket_device(double k, double c, double q, double qd, double *torque, double *diss, double *stored);

#endif
