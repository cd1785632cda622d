/* describe() for the extension modules: their structs' description (cstruct.h) as a str. */
#ifndef ORCHESTRATOR_CSTRUCT_PY_H
#define ORCHESTRATOR_CSTRUCT_PY_H

#include <Python.h>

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

#endif
