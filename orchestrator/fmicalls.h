/* The master's batched FMI calls and row gathering (batch.CallList's and batch.Gather's tables), shared by the
   extension modules fmicalls.c and csloop.c (built with this folder on the include path: pyproject.toml). */
#ifndef ORCHESTRATOR_FMICALLS_H
#define ORCHESTRATOR_FMICALLS_H

#include <stddef.h>

#include "beacon.h"
#include "cstruct.h"

typedef int (*vector_fn)(void *, const void *, size_t, void *);
typedef int (*step_fn)(void *, double, double, int);

/* kind 0: a vector get/set, 1: fmi2DoStep; code: the function's (beacon.h); refs: value references, or for
   fmi2DoStep a double[2] {t, h} */
#define CALL_FIELDS(F, A) \
    F(long, kind, 'l') \
    F(long, code, 'l') \
    F(void *, function, 'p') \
    F(void *, component, 'p') \
    F(const void *, refs, 'p') \
    F(size_t, n, 'z') \
    F(void *, values, 'p')
CSTRUCT_DECLARE(Call, CALL_FIELDS)

/* kind 0: float64 source, 1: int32 source; row[row_index[i]] = source[source_index[i]] */
#define GATHER_FIELDS(F, A) \
    F(long, kind, 'l') \
    F(const void *, source, 'p') \
    F(const long *, source_index, 'p') \
    F(const long *, row_index, 'p') \
    F(long, n, 'l')
CSTRUCT_DECLARE(Gather, GATHER_FIELDS)

#define CSTRUCT_OF Call
static const FieldInfo call_fields[] = {CSTRUCT_FIELDS_INFO(CALL_FIELDS)};
#undef CSTRUCT_OF
#define CSTRUCT_OF Gather
static const FieldInfo gather_fields[] = {CSTRUCT_FIELDS_INFO(GATHER_FIELDS)};
#undef CSTRUCT_OF
#define FMICALLS_STRUCTS \
    CSTRUCT_INFO(Call, call_fields), CSTRUCT_INFO(Gather, gather_fields), CSTRUCT_INFO(Beacon, beacon_fields)

static long run_calls(const Call *calls, long count) {
    long i;
    for (i = 0; i < count; i++) {
        const Call *c = calls + i;
        int s;
        if (c->kind == 0 && c->n == 0) continue;
        if (c->kind == 1) {
            const double *th = (const double *)c->refs;
            beacon_enter(c->component, c->code, th[0]);
            s = ((step_fn)c->function)(c->component, th[0], th[1], 1);
        } else {
            beacon_enter_at(c->component, c->code);
            s = ((vector_fn)c->function)(c->component, c->refs, c->n, c->values);
        }
        beacon_leave();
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
            for (i = 0; i < p->n; i++) row[p->row_index[i]] = source[p->source_index[i]];
        } else {
            const int *source = (const int *)p->source;
            for (i = 0; i < p->n; i++) row[p->row_index[i]] = (double)source[p->source_index[i]];
        }
    }
}

#endif
