/* The master's per-step FMI calls and row assembly, several in one call from Python.

calls(list, count) makes a list of FMI calls in order, exactly as the Python code would make them one by
one: fmi2Get/Set<Real|Integer|Boolean>(component, refs, n, values), or fmi2DoStep(component, t, h,
fmi2True) with t and h read from a double[2]. A call of zero values is not made. It stops at the first
status above fmi2Warning and returns 8 * (that call's index) + its status; -1 when all passed.

gather(list, count, row) copies values from the master's buffers (float64 or int32) into cells of a row.
copy(target, source, bytes) is memcpy. describe() is the description of the structs Call, Gather and Beacon (cstruct.h); set_beacon(address) the
beacon every call marks (beacon.h); exit_at_once() makes an exit() from foreign code end the process
with its status before the exit handlers of libraries loaded earlier run.

Arguments are addresses (ints) of arrays the caller keeps alive. The GIL stays held (an FMU's logger
callback into Python still works: ctypes callbacks take the GIL they already have). The extension module
fmicalls, built at install time (pyproject.toml).
*/
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stddef.h>
#include <string.h>

#include "cstruct_py.h"
#include "fmicalls.h"

static int arguments(PyObject *const *args, Py_ssize_t nargs, Py_ssize_t wanted, const char *usage) {
    (void)args;
    if (nargs != wanted) {
        PyErr_SetString(PyExc_TypeError, usage);
        return 0;
    }
    return 1;
}

static PyObject *py_calls(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    void *calls;
    long count;
    (void)self;
    if (!arguments(args, nargs, 2, "calls(list, count)")) return NULL;
    calls = PyLong_AsVoidPtr(args[0]);
    count = PyLong_AsLong(args[1]);
    if (PyErr_Occurred()) return NULL;
    return PyLong_FromLong(run_calls((const Call *)calls, count));
}

static PyObject *py_gather(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    void *gathers, *row;
    long count;
    (void)self;
    if (!arguments(args, nargs, 3, "gather(list, count, row)")) return NULL;
    gathers = PyLong_AsVoidPtr(args[0]);
    count = PyLong_AsLong(args[1]);
    row = PyLong_AsVoidPtr(args[2]);
    if (PyErr_Occurred()) return NULL;
    run_gather((const Gather *)gathers, count, (double *)row);
    Py_RETURN_NONE;
}

static PyObject *py_copy(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    void *target, *source;
    Py_ssize_t size;
    (void)self;
    if (!arguments(args, nargs, 3, "copy(target, source, bytes)")) return NULL;
    target = PyLong_AsVoidPtr(args[0]);
    source = PyLong_AsVoidPtr(args[1]);
    size = PyLong_AsSsize_t(args[2]);
    if (PyErr_Occurred()) return NULL;
    memcpy(target, source, (size_t)size);
    Py_RETURN_NONE;
}

static const StructInfo structs[] = {FMICALLS_STRUCTS};

#ifdef __GLIBC__
#include <unistd.h>
/* The run's process ends at once when foreign code calls exit(): before the exit handlers of the libraries
   loaded earlier (which may not survive a fork, as a thread pool's) turn that exit into an abort. */
static void exit_at_once(int status, void *unused) {
    (void)unused;
    _exit(status);
}
#endif

static PyObject *py_exit_at_once(PyObject *self, PyObject *unused) {
    (void)self;
    (void)unused;
#ifdef __GLIBC__
    on_exit(exit_at_once, NULL);
#endif
    Py_RETURN_NONE;
}

static PyObject *py_describe(PyObject *self, PyObject *unused) {
    (void)self;
    (void)unused;
    return structs_text(structs, sizeof(structs) / sizeof(structs[0]));
}

static PyMethodDef methods[] = {
    {"calls", (PyCFunction)(void (*)(void))py_calls, METH_FASTCALL, "FMI calls in order"},
    {"gather", (PyCFunction)(void (*)(void))py_gather, METH_FASTCALL, "buffer values into row cells"},
    {"copy", (PyCFunction)(void (*)(void))py_copy, METH_FASTCALL, "memcpy"},
    {"describe", py_describe, METH_NOARGS, "the description of the structs Call, Gather and Beacon"},
    {"set_beacon", py_set_beacon, METH_O, "the address of the beacon the calls mark (beacon.h)"},
    {"exit_at_once", py_exit_at_once, METH_NOARGS, "exit() from now on ends the process before other exit handlers"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "fmicalls", NULL, -1, methods,
                                    NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit_fmicalls(void) { return PyModule_Create(&module); }
