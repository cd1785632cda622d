/* Input-driven event indicator for the orchestrator tests. */
#ifndef MODEL_H
#define MODEL_H

typedef struct ModelState {
    int was_armed; /* armed at the previous event update */
} ModelState;

#endif
