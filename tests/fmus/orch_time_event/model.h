/* Time-event model for the orchestrator tests. */
#ifndef MODEL_H
#define MODEL_H

typedef struct ModelState {
    double next_event; /* time of the next time event */
} ModelState;

#endif
