#ifndef GLUE_OSCILLATOR_MODEL_H
#define GLUE_OSCILLATOR_MODEL_H

#define MODEL_WITHOUT_WORKSPACE /* the glue supplies the lifecycle hooks */

typedef struct ModelState {
    int crossings;
    int switched;
    double last_sign; /* sign of x at the last event, to count crossings */
} ModelState;

#endif
