/*
 * The serial N_Vector operations CVODE spends its time in, compiled with the plant (vector_ops.c).
 */
#ifndef VECTOR_OPS_H
#define VECTOR_OPS_H

#include <nvector/nvector_serial.h>

/* Replaces v's hot operations (and so those of every clone CVODE makes of it) with ours; the arithmetic is that
   of SUNDIALS' serial vector, operation for operation, so results stay bit-identical. */
void vector_ops_install(N_Vector v);

#endif
