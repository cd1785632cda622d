/* The beacon: where the master stands, in memory its supervising parent reads (orchestrator.beacon).

Before an FMI call the C helpers write the calling instance's component, the function's code (the index in
orchestrator.beacon.FUNCTIONS) and in_call = 1; after it in_call = 0; seq counts every call. A run's parent reads
it when the master's process died (which FMU, which call) or stopped moving (in a call, seq unchanged: a hang).
Each helper holds the beacon's address in `beacon` (set once per process by its set_beacon; NULL: no beacon,
nothing is written). */
#ifndef ORCHESTRATOR_BEACON_H
#define ORCHESTRATOR_BEACON_H

#include "cstruct.h"

/* time: the simulated time of the communication point, or of the integrator's call */
#define BEACON_FIELDS(F, A) \
    F(long, seq, 'l') \
    F(long, in_call, 'l') \
    F(void *, component, 'p') \
    F(long, function, 'l') \
    F(double, time, 'd') \
    F(long, finished, 'l')
CSTRUCT_DECLARE(Beacon, BEACON_FIELDS)

#define CSTRUCT_OF Beacon
static const FieldInfo beacon_fields[] = {CSTRUCT_FIELDS_INFO(BEACON_FIELDS)};
#undef CSTRUCT_OF

/* the codes of the functions the C helpers call (orchestrator.beacon.FUNCTIONS has the same at these indices) */
enum {
    B_SET_TIME = 1, B_SET_CONTINUOUS_STATES, B_GET_DERIVATIVES, B_GET_EVENT_INDICATORS, B_GET_CONTINUOUS_STATES,
    B_COMPLETED_INTEGRATOR_STEP, B_GET_NOMINALS, B_GET_REAL, B_GET_INTEGER, B_GET_BOOLEAN, B_SET_REAL,
    B_SET_INTEGER, B_SET_BOOLEAN, B_DO_STEP
};

static volatile Beacon *beacon;

static inline void beacon_enter(void *component, long function, double time) {
    volatile Beacon *b = beacon;
    if (b == NULL) return;
    b->component = component;
    b->function = function;
    b->time = time;
    b->in_call = 1;
    b->seq++;
}

static inline void beacon_enter_at(void *component, long function) {
    volatile Beacon *b = beacon;
    if (b == NULL) return;
    b->component = component;
    b->function = function;
    b->in_call = 1;
    b->seq++;
}

static inline void beacon_leave(void) {
    if (beacon != NULL) beacon->in_call = 0;
}

#endif
