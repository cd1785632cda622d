/* Time-event model for the orchestrator tests. */
#ifndef MODEL_H
#define MODEL_H

#define MODEL_WITHOUT_WORKSPACE /* the glue supplies the lifecycle hooks */

typedef struct ModelState {
    double next_event; /* time of the next time event */
} ModelState;

#endif
