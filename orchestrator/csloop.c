/* The master's communication loop with a Co-Simulation plant, in C (orchestrator/csloop.py builds the program).

run(program, k, phase, block, rows, capacity, deadline) goes on with the loop of orchestrator/master.py from step k at
phase (0: the start of step k; 1: after the plant's outputs were read and the fall flag checked; 2: after the
row of t_k was recorded) and makes, step by step, the FMI calls the Python loop makes, in its order, with the
same arithmetic: read the plant's outputs; the sensor chains; each controller due at t_k (its inputs, doStep,
its outputs, the actuation delay); the plant's inputs (intent schedules and controller outputs; the changed
ones set, one call per type in the order of the first changed index, and the outputs read again); the row of
t_k into the recorder's block; the plant's doStep to t_k+1. It returns to Python when something needs it,
as (code, k, phase, rows, list, failed):
  END       k == n_steps, the outputs of t_k read (phase 1): the last row is Python's;
  FELL      the fall flag has just become true at t_k (phase 1);
  BLOCK     the block is full after the row of t_k, or the monotonic clock (perf_counter's) is past the
            deadline, the time the recorder writes its block by (phase 2);
  PROGRESS  every 20 steps when the program asks for it (phase 0 of the next step);
  FAILED    an FMI call returned a status above fmi2Warning: list -1 the plant's reads, -2 its reads after
            setting inputs, -3 setting its inputs (failed = 8 * type + status, type 0 Real, 1 Integer,
            2 Boolean), -4 its doStep; c >= 0 controller c's calls; otherwise failed = 8 * call + status;
  DISCARD   the plant's doStep returned fmi2Discard (the step from t_k).
Every address is of memory the caller keeps alive. The loop runs without the GIL (an FMU's logger callback
takes it, as every ctypes callback does).
*/
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stddef.h>
#include <string.h>
#include <time.h> /* clock_gettime: Python.h defines _POSIX_C_SOURCE */

#include "cstruct_py.h"
#include "fmicalls.h"

enum { END, FELL, BLOCK, PROGRESS, FAILED, DISCARD };
enum { LIST_READ = -1, LIST_REREAD = -2, LIST_SET = -3, LIST_STEP = -4 };
/* what the time of a step goes to, when the program asks for the timing (the benchmarks' cost breakdown) */
enum { T_PLANT_IO, T_SENSORS, T_CONTROLLER_STEPS, T_CONTROLLER_IO, T_RECORDING, T_DO_STEP, N_TIMES };
enum { SAMPLE_HOLD = 1, QUANTIZE, NOISE, AFFINE, SATURATE, DELAY, FILTER };

/* The structs csloop.py fills (cstruct.h: each declared once, its ctypes side built from describe()). */

/* A value in a float64 or an int32 buffer. */
#define CELL_FIELDS(F, A) \
    F(const void *, buffer, 'p') \
    F(long, is_int, 'l') \
    F(long, index, 'l')
CSTRUCT_DECLARE(Cell, CELL_FIELDS)

/* a: quantize lsb; noise mean; affine gain; saturate low. b: noise std; affine offset; saturate high.
   sample_hold: every (its period in samples), count (samples so far), held. delay: data (its ring of samples),
   size, pos (ring size and position), filled. noise: data (the drawn normal samples, one per call), pos (the
   next one). filter: b_coef and a_coef of size + 1 coefficients (a[0] = 1), its state in data (size values),
   set at the first sample (filled) to x * initial (steady) or to zero. */
#define STAGE_FIELDS(F, A) \
    F(long, kind, 'l') \
    F(double, a, 'd') \
    F(double, b, 'd') \
    F(long, every, 'l') \
    F(long, count, 'l') \
    F(double, held, 'd') \
    F(double *, data, 'p') \
    F(long, size, 'l') \
    F(long, pos, 'l') \
    F(long, filled, 'l') \
    F(const double *, b_coef, 'p') \
    F(const double *, a_coef, 'p') \
    F(const double *, initial, 'p') \
    F(long, steady, 'l')
CSTRUCT_DECLARE(Stage, STAGE_FIELDS)

/* value: the last sample */
#define CHAIN_FIELDS(F, A) \
    F(Cell, source, 'S') \
    F(Stage *, stages, 'p') \
    F(long, n_stages, 'l') \
    F(double, value, 'd')
CSTRUCT_DECLARE(Chain, CHAIN_FIELDS)

/* A controller input: a chain's value (chain >= 0) or a buffer cell; Real: gain * value + offset. */
#define SOURCE_FIELDS(F, A) \
    F(long, chain, 'l') \
    F(Cell, source, 'S') \
    F(long, real, 'l') \
    F(double, gain, 'd') \
    F(double, offset, 'd')
CSTRUCT_DECLARE(Source, SOURCE_FIELDS)

/* cells: the writer's buffer, one cell per source; step: t, h of the doStep. Actuation delay (delay > 0): a
   ring of delay + 1 snapshots of the outputs (Real, Integer, Boolean, as doubles) of n_real + n_int + n_bool
   values; the plant sees applied. */
#define CONTROLLER_FIELDS(F, A) \
    F(long, ratio, 'l') \
    F(double *, cells, 'p') \
    F(Source *, sources, 'p') \
    F(long, n_sources, 'l') \
    F(double *, step, 'p') \
    F(const Call *, calls, 'p') \
    F(long, n_calls, 'l') \
    F(long, delay, 'l') \
    F(long, steps, 'l') \
    F(const double *, real, 'p') \
    F(const int *, integer, 'p') \
    F(const int *, boolean, 'p') \
    F(long, n_real, 'l') \
    F(long, n_int, 'l') \
    F(long, n_bool, 'l') \
    F(double *, ring, 'p') \
    F(const double *, applied, 'p')
CSTRUCT_DECLARE(Controller, CONTROLLER_FIELDS)

/* A plant input: an intent schedule (schedule >= 0) or a controller output (controller's buffer cell, or
   position in its applied snapshot when delayed); set as type 0 Real, 1 Integer, 2 Boolean; cell: its column
   in the row, or -1. */
#define INPUT_FIELDS(F, A) \
    F(long, schedule, 'l') \
    F(long, controller, 'l') \
    F(Cell, source, 'S') \
    F(long, position, 'l') \
    F(long, real, 'l') \
    F(double, gain, 'd') \
    F(double, offset, 'd') \
    F(long, type, 'l') \
    F(unsigned int, vr, 'u') \
    F(double, held, 'd') \
    F(long, cell, 'l')
CSTRUCT_DECLARE(Input, INPUT_FIELDS)

/* An intent schedule (orchestrator.intent.Schedule): events start, end, value; before[i] the value before
   event i; final after the last; eps its time tolerance (intent.EPS). */
#define SCHEDULE_FIELDS(F, A) \
    F(const double *, start, 'p') \
    F(const double *, end, 'p') \
    F(const double *, value, 'p') \
    F(const double *, before, 'p') \
    F(long, n, 'l') \
    F(double, final, 'd') \
    F(long, cursor, 'l') \
    F(double, since, 'd') \
    F(double, eps, 'd')
CSTRUCT_DECLARE(Schedule, SCHEDULE_FIELDS)

/* progress: return every 20 steps; fell: the fall was reported; fall_flag: NULL without a fallen output;
   changes: times the plant's inputs changed; set_refs, set_real, set_int: n_inputs each; sensed_cell: per
   chain its column, or -1; step_call: the plant's doStep, t and h from step (double[2]); timing: add up
   seconds[] (the clock readings cost a little per step). */
#define PROGRAM_FIELDS(F, A) \
    F(double, t0, 'd') \
    F(double, h, 'd') \
    F(long, n_steps, 'l') \
    F(long, progress, 'l') \
    F(long, fell, 'l') \
    F(const Call *, reads, 'p') \
    F(long, n_reads, 'l') \
    F(const int *, fall_flag, 'p') \
    F(Chain *, chains, 'p') \
    F(long, n_chains, 'l') \
    F(Controller *, controllers, 'p') \
    F(long, n_controllers, 'l') \
    F(Schedule *, schedules, 'p') \
    F(long, n_schedules, 'l') \
    F(Input *, inputs, 'p') \
    F(long, n_inputs, 'l') \
    F(long, changes, 'l') \
    A(void *, set_function, 'p', 3) \
    F(void *, component, 'p') \
    F(unsigned int *, set_refs, 'p') \
    F(double *, set_real, 'p') \
    F(int *, set_int, 'p') \
    F(double *, row, 'p') \
    F(long, width, 'l') \
    F(const Gather *, gathers, 'p') \
    F(long, n_gathers, 'l') \
    F(const long *, sensed_cell, 'p') \
    F(const Call *, step_call, 'p') \
    F(double *, step, 'p') \
    F(long, timing, 'l') \
    A(double, seconds, 'd', N_TIMES) \
    F(double, lap, 'd')
CSTRUCT_DECLARE(Program, PROGRAM_FIELDS)

#define CSTRUCT_OF Cell
static const FieldInfo cell_fields[] = {CSTRUCT_FIELDS_INFO(CELL_FIELDS)};
#undef CSTRUCT_OF
#define CSTRUCT_OF Stage
static const FieldInfo stage_fields[] = {CSTRUCT_FIELDS_INFO(STAGE_FIELDS)};
#undef CSTRUCT_OF
#define CSTRUCT_OF Chain
static const FieldInfo chain_fields[] = {CSTRUCT_FIELDS_INFO(CHAIN_FIELDS)};
#undef CSTRUCT_OF
#define CSTRUCT_OF Source
static const FieldInfo source_fields[] = {CSTRUCT_FIELDS_INFO(SOURCE_FIELDS)};
#undef CSTRUCT_OF
#define CSTRUCT_OF Controller
static const FieldInfo controller_fields[] = {CSTRUCT_FIELDS_INFO(CONTROLLER_FIELDS)};
#undef CSTRUCT_OF
#define CSTRUCT_OF Input
static const FieldInfo input_fields[] = {CSTRUCT_FIELDS_INFO(INPUT_FIELDS)};
#undef CSTRUCT_OF
#define CSTRUCT_OF Schedule
static const FieldInfo schedule_fields[] = {CSTRUCT_FIELDS_INFO(SCHEDULE_FIELDS)};
#undef CSTRUCT_OF
#define CSTRUCT_OF Program
static const FieldInfo program_fields[] = {CSTRUCT_FIELDS_INFO(PROGRAM_FIELDS)};
#undef CSTRUCT_OF

static const StructInfo structs[] = {
    CSTRUCT_INFO(Cell, cell_fields), CSTRUCT_INFO(Stage, stage_fields), CSTRUCT_INFO(Chain, chain_fields),
    CSTRUCT_INFO(Source, source_fields), CSTRUCT_INFO(Controller, controller_fields),
    CSTRUCT_INFO(Input, input_fields), CSTRUCT_INFO(Schedule, schedule_fields),
    CSTRUCT_INFO(Program, program_fields)};

/* time.perf_counter's clock, in seconds */
static double monotonic(void) {
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (double)now.tv_sec + 1e-9 * (double)now.tv_nsec;
}

/* With timing on: the time since the last lap goes to seconds[slot]. */
static void lap(Program *p, int slot) {
    if (p->timing) {
        double now = monotonic();
        p->seconds[slot] += now - p->lap;
        p->lap = now;
    }
}

static double cell_value(const Cell *c) {
    return c->is_int ? (double)((const int *)c->buffer)[c->index] : ((const double *)c->buffer)[c->index];
}

/* One sample through a stage, as orchestrator.sensors computes it. */
static double stage(Stage *s, double x) {
    double y;
    switch (s->kind) {
    case SAMPLE_HOLD:
        if (s->count % s->every == 0) s->held = x;
        s->count++;
        return s->held;
    case QUANTIZE:
        return s->a * floor(x / s->a + 0.5);
    case NOISE:
        return x + s->a + s->b * s->data[s->pos++];
    case AFFINE:
        return s->a * x + s->b;
    case SATURATE: /* min(max(x, low), high) */
        y = s->a > x ? s->a : x;
        return s->b < y ? s->b : y;
    case DELAY:
        if (s->size == 0) return x;
        if (!s->filled) {
            long i;
            for (i = 0; i < s->size; i++) s->data[i] = x;
            s->filled = 1;
        }
        y = s->data[s->pos];
        s->data[s->pos] = x;
        s->pos = (s->pos + 1) % s->size;
        return y;
    case FILTER: /* scipy.signal.lfilter, direct form II transposed, with its operations in its order */
        if (!s->filled) {
            long i;
            for (i = 0; i < s->size; i++) s->data[i] = s->steady ? s->initial[i] * x : 0.0;
            s->filled = 1;
        }
        if (s->size == 0) return x * s->b_coef[0];
        {
            long n;
            double *z = s->data;
            y = z[0] + s->b_coef[0] * x;
            for (n = 0; n < s->size - 1; n++) z[n] = z[n + 1] + x * s->b_coef[n + 1] - y * s->a_coef[n + 1];
            z[s->size - 1] = x * s->b_coef[s->size] - y * s->a_coef[s->size];
        }
        return y;
    default:
        return x;
    }
}

static double schedule_value(Schedule *s, double t) {
    long i = t >= s->since ? s->cursor : 0;
    s->since = t;
    while (i < s->n) {
        if (t + s->eps < s->start[i]) {
            s->cursor = i;
            return s->before[i];
        }
        if (s->end[i] > s->start[i] && t < s->end[i] - s->eps) {
            double v = s->before[i], fraction = (t - s->start[i]) / (s->end[i] - s->start[i]);
            s->cursor = i;
            return v + fraction * (s->value[i] - v);
        }
        i++;
    }
    s->cursor = i;
    return s->final;
}

static void snapshot(Controller *c) {
    double *slot = c->ring + (c->steps % (c->delay + 1)) * (c->n_real + c->n_int + c->n_bool);
    long i, n = 0;
    for (i = 0; i < c->n_real; i++) slot[n++] = c->real[i];
    for (i = 0; i < c->n_int; i++) slot[n++] = (double)c->integer[i];
    for (i = 0; i < c->n_bool; i++) slot[n++] = (double)c->boolean[i];
    c->applied = c->ring + ((c->steps + 1) % (c->delay + 1)) * (c->n_real + c->n_int + c->n_bool);
}

/* The controllers due at step k; -1, or the failing controller (its failure code in *failed). */
static long step_controllers(Program *p, long k, double t, long *failed) {
    long c, i;
    for (c = 0; c < p->n_controllers; c++) {
        Controller *ctl = p->controllers + c;
        if (k % ctl->ratio) continue;
        for (i = 0; i < ctl->n_sources; i++) {
            const Source *s = ctl->sources + i;
            double v = s->chain >= 0 ? p->chains[s->chain].value : cell_value(&s->source);
            ctl->cells[i] = s->real ? s->gain * v + s->offset : v;
        }
        ctl->step[0] = t;
        lap(p, T_CONTROLLER_IO);
        *failed = run_calls(ctl->calls, ctl->n_calls);
        lap(p, T_CONTROLLER_STEPS);
        if (*failed >= 0) return c;
        if (ctl->delay > 0) {
            ctl->steps++;
            snapshot(ctl);
        }
    }
    return -1;
}

static double input_value(Program *p, Input *in, double t) {
    double v;
    if (in->schedule >= 0) return schedule_value(p->schedules + in->schedule, t);
    if (in->position >= 0)
        v = p->controllers[in->controller].applied[in->position];
    else
        v = cell_value(&in->source);
    return in->real ? in->gain * v + in->offset : v;
}

/* The plant's inputs at t: 1 if any changed (and was set), 0 if none, -(8 * type + status) - 1 on failure. */
static long set_inputs(Program *p, double t) {
    long i, j, order[3], n_order = 0, count[3] = {0, 0, 0}, changed = 0;
    for (i = 0; i < p->n_inputs; i++) {
        Input *in = p->inputs + i;
        double v = input_value(p, in, t);
        if (v != in->held) { /* as Python's held != value (true for a NaN too) */
            long type = in->type, n;
            if (count[type] == 0) order[n_order++] = type; /* the types in the order of their first change */
            n = count[type]++;
            p->set_refs[type * p->n_inputs + n] = in->vr;
            if (type == 0)
                p->set_real[n] = v;
            else
                p->set_int[type * p->n_inputs + n] = type == 1 ? (int)nearbyint(v) : v != 0.0;
            in->held = v;
            changed = 1;
        }
    }
    if (!changed) return 0;
    p->changes++;
    for (i = 0; i < p->n_inputs; i++)
        if (p->inputs[i].cell >= 0) p->row[p->inputs[i].cell] = p->inputs[i].held;
    for (j = 0; j < n_order; j++) {
        long type = order[j];
        void *values = type == 0 ? (void *)p->set_real : (void *)(p->set_int + type * p->n_inputs);
        int s;
        beacon_enter_at(p->component, B_SET_REAL + type);
        s = ((vector_fn)p->set_function[type])(p->component, p->set_refs + type * p->n_inputs, (size_t)count[type],
                                               values);
        beacon_leave();
        if (s > 1) return -(8 * type + (s & 7)) - 1;
    }
    return 1;
}

static void fill_row(Program *p, double t) {
    long i;
    p->row[0] = t;
    run_gather(p->gathers, p->n_gathers, p->row);
    for (i = 0; i < p->n_chains; i++)
        if (p->sensed_cell[i] >= 0) p->row[p->sensed_cell[i]] = p->chains[i].value;
}

/* Where run stopped and why (the tuple run returns). */
typedef struct {
    long code, k, phase, rows, list, failed;
} Outcome;

static Outcome stop(long code, long k, long phase, long rows, long list, long failed) {
    Outcome o;
    o.code = code;
    o.k = k;
    o.phase = phase;
    o.rows = rows;
    o.list = list;
    o.failed = failed;
    return o;
}

/* The loop itself: no Python (it runs without the GIL). */
static Outcome run_loop(Program *p, long k, long phase, double *block, long rows, long capacity, double deadline) {
    long failed, c, i;
    if (p->timing) p->lap = monotonic();
    for (;;) {
        double t = p->t0 + (double)k * p->h;
        if (beacon != NULL) beacon->time = t;
        if (phase == 0) {
            failed = run_calls(p->reads, p->n_reads);
            lap(p, T_PLANT_IO);
            if (failed >= 0) return stop(FAILED, k, 0, rows, LIST_READ, failed);
            if (p->fall_flag != NULL && *p->fall_flag && !p->fell) {
                p->fell = 1;
                return stop(FELL, k, 1, rows, 0, 0);
            }
        }
        if (phase <= 1) {
            long set;
            if (k == p->n_steps) return stop(END, k, 1, rows, 0, 0);
            for (i = 0; i < p->n_chains; i++) {
                Chain *ch = p->chains + i;
                double x = cell_value(&ch->source);
                long s;
                for (s = 0; s < ch->n_stages; s++) x = stage(ch->stages + s, x);
                ch->value = x;
            }
            lap(p, T_SENSORS);
            c = step_controllers(p, k, t, &failed);
            lap(p, T_CONTROLLER_IO);
            if (c >= 0) return stop(FAILED, k, 1, rows, c, failed);
            set = set_inputs(p, t);
            if (set < 0) return stop(FAILED, k, 1, rows, LIST_SET, -set - 1);
            if (set > 0) {
                failed = run_calls(p->reads, p->n_reads);
                if (failed >= 0) return stop(FAILED, k, 1, rows, LIST_REREAD, failed);
            }
            lap(p, T_PLANT_IO);
            fill_row(p, t);
            memcpy(block + rows * p->width, p->row, sizeof(double) * (size_t)p->width);
            rows++;
            lap(p, T_RECORDING);
            if (rows == capacity || monotonic() > deadline) return stop(BLOCK, k, 2, rows, 0, 0);
        }
        /* phase 2: the plant's doStep from t_k to t_k+1 */
        p->step[0] = t;
        p->step[1] = (p->t0 + (double)(k + 1) * p->h) - t;
        failed = run_calls(p->step_call, 1);
        lap(p, T_DO_STEP);
        if (failed >= 0) return stop((failed & 7) == 2 ? DISCARD : FAILED, k, 2, rows, LIST_STEP, failed);
        k++;
        phase = 0;
        if (p->progress && k % 20 == 0) return stop(PROGRESS, k, 0, rows, 0, 0);
    }
}

static PyObject *py_run(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    Program *p;
    long k, phase, rows, capacity;
    double *block, deadline;
    Outcome o;
    (void)self;
    if (nargs != 7) {
        PyErr_SetString(PyExc_TypeError, "run(program, k, phase, block, rows, capacity, deadline)");
        return NULL;
    }
    p = (Program *)PyLong_AsVoidPtr(args[0]);
    k = PyLong_AsLong(args[1]);
    phase = PyLong_AsLong(args[2]);
    block = (double *)PyLong_AsVoidPtr(args[3]);
    rows = PyLong_AsLong(args[4]);
    capacity = PyLong_AsLong(args[5]);
    deadline = PyFloat_AsDouble(args[6]);
    if (PyErr_Occurred()) return NULL;
    /* without the GIL: the recorder's thread writes meanwhile (an FMU's logger callback takes the GIL itself,
       as every ctypes callback does) */
    Py_BEGIN_ALLOW_THREADS
    o = run_loop(p, k, phase, block, rows, capacity, deadline);
    Py_END_ALLOW_THREADS
    return Py_BuildValue("(llllll)", o.code, o.k, o.phase, o.rows, o.list, o.failed);
}

static PyObject *py_describe(PyObject *self, PyObject *unused) {
    (void)self;
    (void)unused;
    return structs_text(structs, sizeof(structs) / sizeof(structs[0]));
}

static PyMethodDef methods[] = {
    {"run", (PyCFunction)(void (*)(void))py_run, METH_FASTCALL, "the Co-Simulation loop from step k"},
    {"describe", py_describe, METH_NOARGS, "the description of the structs of the program"},
    {"set_beacon", py_set_beacon, METH_O, "the address of the beacon the calls mark (beacon.h)"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "csloop", NULL, -1, methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit_csloop(void) { return PyModule_Create(&module); }
