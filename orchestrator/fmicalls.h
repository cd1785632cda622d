/* The master's batched FMI calls and row gathering (batch.CallList's and batch.Gather's tables), shared by the
   extension modules fmicalls.c and csloop.c (orchestrator/cbuild.py compiles them with this folder on the
   include path). */
#ifndef ORCHESTRATOR_FMICALLS_H
#define ORCHESTRATOR_FMICALLS_H

#include <stddef.h>

typedef int (*vector_fn)(void *, const void *, size_t, void *);
typedef int (*step_fn)(void *, double, double, int);

typedef struct {
    long kind;          /* 0: a vector get/set, 1: fmi2DoStep */
    void *function;
    void *component;
    const void *refs;   /* value references; fmi2DoStep: double[2] {t, h} */
    size_t n;
    void *values;
} Call;

typedef struct {
    long kind;          /* 0: float64 source, 1: int32 source */
    const void *source;
    const long *from;   /* indices into source */
    const long *to;     /* indices into the row */
    long n;
} Gather;

static long run_calls(const Call *calls, long count) {
    long i;
    for (i = 0; i < count; i++) {
        const Call *c = calls + i;
        int s;
        if (c->kind == 1) {
            const double *th = (const double *)c->refs;
            s = ((step_fn)c->function)(c->component, th[0], th[1], 1);
        } else {
            if (c->n == 0) continue;
            s = ((vector_fn)c->function)(c->component, c->refs, c->n, c->values);
        }
        if (s > 1) return 8 * i + (s & 7);
    }
    return -1;
}

static void run_gather(const Gather *gathers, long count, double *row) {
    long g, i;
    for (g = 0; g < count; g++) {
        const Gather *p = gathers + g;
        if (p->kind == 0) {
            const double *source = (const double *)p->source;
            for (i = 0; i < p->n; i++) row[p->to[i]] = source[p->from[i]];
        } else {
            const int *source = (const int *)p->source;
            for (i = 0; i < p->n; i++) row[p->to[i]] = (double)source[p->from[i]];
        }
    }
}

#endif
