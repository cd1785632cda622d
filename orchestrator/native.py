"""CVODE's callbacks and the Newton iteration's linear solver in C, built at install time.

A Model-Exchange run calls the right-hand side and the event indicators thousands of times per simulated
second (docs/performance.md); through a Python callback each call adds interpreter and ctypes overhead to the
model's own work. The right-hand side and the root function make exactly the FMI calls the Python
callbacks make (fmi2SetTime, fmi2SetContinuousStates, fmi2GetDerivatives / fmi2GetEventIndicators, same
arguments, same order). The Newton matrix (``orchestrator_linsys``: the kept or a fresh difference-quotient
Jacobian) and the linear solver (``orchestrator_ls_*``) serve ``orchestrator.cvode.NewtonSystem`` (the LU
kernels are SUNDIALS' own). Two pieces of the master's Model-Exchange loop run here too, for the per-interval
interpreter work they save: a pass of its loop that integrates (``orchestrator_pass``) and the restart after changed
continuous inputs (``orchestrator_input_restart``), with the FMI and CVODE calls of ``orchestrator.plant``'s
Python code, in its order, so the results are bit-identical to that code's. A status above fmi2Warning stops CVODE and is
raised after it returns as the same ``FMICallException``.

The source is ``orchestrator/cvode_callbacks.c``, built at install time (``pip install -e .``, pyproject.toml:
``-ffp-contract=off``, no fused multiply-adds, so that the arithmetic is the Python path's) as
``orchestrator/ext/cvode_callbacks`` and loaded with ctypes. Its structs are declared once, there, and described
to Python (``orchestrator_describe``: ``cstructs``).
"""

from __future__ import annotations

import ctypes
from ctypes import Structure, c_char_p, c_double, c_int, c_long, c_void_p

from orchestrator import cbuild, cstructs


FUNCTIONS = {1: "fmi2SetTime", 2: "fmi2SetContinuousStates", 3: "fmi2GetDerivatives", 4: "fmi2GetEventIndicators",
             5: "fmi2GetContinuousStates", 6: "fmi2CompletedIntegratorStep", 7: "fmi2GetNominalsOfContinuousStates"}


def _load() -> tuple[ctypes.CDLL, dict[str, type[Structure]]]:
    lib = ctypes.CDLL(str(cbuild.built("cvode_callbacks")))
    for name in ("orchestrator_rhs", "orchestrator_root", "orchestrator_linsys", "orchestrator_ls_type",
                 "orchestrator_ls_setup", "orchestrator_ls_solve"):
        getattr(lib, name).restype = c_int
    lib.orchestrator_pass.argtypes = [c_void_p, c_double, c_double]
    lib.orchestrator_input_restart.argtypes = [c_void_p, c_double]
    for name in ("orchestrator_pass", "orchestrator_input_restart"):
        getattr(lib, name).restype = c_int
    lib.orchestrator_set_beacon.argtypes = [c_void_p]
    lib.orchestrator_set_beacon.restype = None
    lib.orchestrator_describe.argtypes = [c_char_p, c_long]
    lib.orchestrator_describe.restype = c_long
    size = lib.orchestrator_describe(None, 0)
    text = ctypes.create_string_buffer(size + 1)
    lib.orchestrator_describe(text, size + 1)
    return lib, cstructs.structures(text.value.decode())


_library, _structs = _load()
# the structs of cvode_callbacks.c, as it describes them (each declared once there: cstruct.h)
Context, Pass, Reduced = _structs["Context"], _structs["Pass"], _structs["Reduced"]


def library() -> ctypes.CDLL:
    """The callbacks, built at install time."""
    return _library


def address(function: object) -> int:
    value = ctypes.cast(function, c_void_p).value  # type: ignore[arg-type]
    assert value is not None
    return value


__all__ = ["Context", "FUNCTIONS", "Pass", "Reduced", "library", "address"]
