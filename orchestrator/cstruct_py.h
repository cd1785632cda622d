/* What the extension modules share on their Python side: their structs' description (cstruct.h) as a str, and
   set_beacon (beacon.h). */
#ifndef ORCHESTRATOR_CSTRUCT_PY_H
#define ORCHESTRATOR_CSTRUCT_PY_H

#include <Python.h>

#include "beacon.h"
#include "cstruct.h"

static PyObject *structs_text(const StructInfo *structs, size_t n) {
    long size = describe_structs(structs, n, NULL, 0);
    char *text = PyMem_Malloc((size_t)size + 1);
    PyObject *result;
    if (text == NULL) return PyErr_NoMemory();
    describe_structs(structs, n, text, size + 1);
    result = PyUnicode_FromStringAndSize(text, size);
    PyMem_Free(text);
    return result;
}

/* set_beacon(address): the beacon this module's FMI calls mark */
static PyObject *py_set_beacon(PyObject *self, PyObject *address) {
    (void)self;
    beacon = (volatile Beacon *)PyLong_AsVoidPtr(address);
    if (PyErr_Occurred()) return NULL;
    Py_RETURN_NONE;
}

#endif
