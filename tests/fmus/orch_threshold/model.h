/* Input-driven event indicator for the orchestrator tests. */
#ifndef MODEL_H
#define MODEL_H

#define MODEL_WITHOUT_WORKSPACE /* the glue supplies the lifecycle hooks */

typedef struct ModelState {
    int was_armed;          /* armed at the previous event update */
    int step_event_pending; /* completedIntegratorStep asked for an event */
    int step_event_done;    /* the step event has happened */
} ModelState;

#endif
