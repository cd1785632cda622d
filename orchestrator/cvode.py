"""CVODE for the Model-Exchange plant with its callbacks calling the FMU directly.

The same solver as ``fmpy.sundials.CVodeSolver`` (FMPy's bundled SUNDIALS, BDF, dense Newton, root finding on
the event indicators; the same set-up calls in the same order, the same tolerances), with two differences
that cost nothing in results: a CVODE stop time at every target (the master's semantics) and callbacks
that take plain pointers and call the FMU's C functions directly (``orchestrator.fmi``) instead of going
through FMPy's wrappers and ctypes pointer objects. The right-hand side is evaluated thousands of times per
simulated second, so this is where most of a Model-Exchange run's Python overhead was.
"""

from __future__ import annotations

import ctypes
from ctypes import CFUNCTYPE, byref, c_double, c_int, c_void_p, cast
from typing import Any

import numpy as np
from fmpy.fmi1 import FMICallException

from orchestrator import native
from orchestrator.fmi import FMI2_WARNING, ModelCalls

_RHS = CFUNCTYPE(c_int, c_double, c_void_p, c_void_p, c_void_p)  # t, N_Vector y, N_Vector ydot, user data
_ROOT = CFUNCTYPE(c_int, c_double, c_void_p, c_void_p, c_void_p)  # t, N_Vector y, realtype *gout, user data


class DirectCvode:
    """``advance(t_next) -> (root found, roots, t reached)`` with a stop time at t_next; ``reset(t)``."""

    def __init__(self, nx: int, nz: int, calls: ModelCalls, start: float, max_step: float, rtol: float,
                 max_num_steps: int = 100000, native_callbacks: bool = True) -> None:
        from fmpy.sundials import (CV_BDF, CVodeCreate, CVodeInit, CVodeRootInit, CVodeSetLinearSolver,
                                   CVodeSetMaxNumSteps, CVodeSetMaxStep, CVodeSetNoInactiveRootWarn,
                                   CVodeSVtolerances, CVRhsFn, CVRootFn, N_VNew_Serial, NV_DATA_S, SUN_COMM_NULL,
                                   SUNContext, SUNContext_Create, SUNContext_PushErrHandler, SUNDenseMatrix,
                                   SUNErrHandlerFn, SUNLinSol_Dense)
        from fmpy.sundials.cvode import CV_NORMAL, CV_ROOT_RETURN, CVode, CVodeGetRootInfo, CVodeReInit, sundials_cvode
        from fmpy.sundials.libraries import sundials_nvecserial
        from fmpy.sundials.sundials_types import realtype

        self.calls = calls
        self.component = calls.component
        self.error_info: tuple[Any, ...] | None = None
        self.failure: BaseException | None = None
        self.reltol = rtol
        self.discrete = nx == 0
        self.nx = 1 if self.discrete else nx  # FMPy's dummy state for models without states
        self.nz = nz
        self._CVode, self._CVodeGetRootInfo, self._CVodeReInit = CVode, CVodeGetRootInfo, CVodeReInit
        self._CV_NORMAL, self._CV_ROOT_RETURN, self._realtype = CV_NORMAL, CV_ROOT_RETURN, realtype
        self._set_stop_time = CFUNCTYPE(c_int, c_void_p, c_double)(cast(sundials_cvode.CVodeSetStopTime,
                                                                         c_void_p).value)
        self._data = CFUNCTYPE(c_void_p, c_void_p)(cast(sundials_nvecserial.N_VGetArrayPointer_Serial,
                                                        c_void_p).value)
        self._free = sundials_cvode.CVodeFree

        self.sunctx = SUNContext()
        _ok(SUNContext_Create(SUN_COMM_NULL, byref(self.sunctx)))
        self.x = N_VNew_Serial(self.nx, self.sunctx)
        self.abstol = N_VNew_Serial(self.nx, self.sunctx)
        self.px = NV_DATA_S(self.x)
        self.pabstol = NV_DATA_S(self.abstol)
        self.px_address = cast(self.px, c_void_p).value
        self.pabstol_address = cast(self.pabstol, c_void_p).value
        self.npabstol = np.ctypeslib.as_array(self.pabstol, (self.nx,))
        if self.discrete:
            np.ctypeslib.as_array(self.px, (self.nx,))[:] = 1.0
            self.npabstol[:] = 1.0
        else:
            self._get_x()
            self._get_nominals()
        self.npabstol *= self.reltol
        self.cvode_mem = CVodeCreate(CV_BDF, self.sunctx)
        lib = native.library() if native_callbacks else None
        self.context: native.Context | None = None
        if lib is not None:  # C callbacks (orchestrator.native), their context passed as CVODE's user data
            functions = calls.instance._functions
            self.context = native.Context(
                component=self.component, set_time=native.address(functions["fmi2SetTime"]),
                set_x=native.address(functions["fmi2SetContinuousStates"]),
                get_dx=native.address(functions["fmi2GetDerivatives"]),
                get_z=native.address(functions["fmi2GetEventIndicators"]),
                data=native.address(sundials_nvecserial.N_VGetArrayPointer_Serial), nx=self.nx, nz=self.nz,
                discrete=int(self.discrete))
            set_user_data = CFUNCTYPE(c_int, c_void_p, c_void_p)(native.address(sundials_cvode.CVodeSetUserData))
            _ok(set_user_data(self.cvode_mem, ctypes.addressof(self.context)))
            self._rhs_typed = cast(native.address(lib.orchestrator_rhs), CVRhsFn)
            self._root_typed = cast(native.address(lib.orchestrator_root), CVRootFn)
        else:
            self._rhs = _RHS(self._f)
            self._root = _ROOT(self._g)
            self._rhs_typed = cast(self._rhs, CVRhsFn)
            self._root_typed = cast(self._root, CVRootFn)
        self._ehfun = SUNErrHandlerFn(self._error_handler)
        _ok(CVodeInit(self.cvode_mem, self._rhs_typed, start, self.x))
        _ok(CVodeSVtolerances(self.cvode_mem, rtol, self.abstol))
        _ok(CVodeRootInit(self.cvode_mem, self.nz, self._root_typed))
        self.A = SUNDenseMatrix(self.nx, self.nx, self.sunctx)
        self.LS = SUNLinSol_Dense(self.x, self.A, self.sunctx)
        _ok(CVodeSetLinearSolver(self.cvode_mem, self.LS, self.A))
        _ok(CVodeSetMaxStep(self.cvode_mem, max_step))
        _ok(CVodeSetMaxNumSteps(self.cvode_mem, max_num_steps))
        _ok(CVodeSetNoInactiveRootWarn(self.cvode_mem))
        _ok(SUNContext_PushErrHandler(self.sunctx, self._ehfun, None))
        self._t_ret = realtype(0.0)
        self._p_t_ret = byref(self._t_ret)
        self.roots = np.zeros(self.nz, dtype=np.int32)

    # ---- FMU access ---------------------------------------------------------------------------------------
    def _get_x(self) -> None:
        status = self.calls.get_x_fn(self.component, self.px_address, self.nx)
        if status > FMI2_WARNING:
            raise FMICallException(function="fmi2GetContinuousStates", status=status)

    def _set_x(self) -> None:
        status = self.calls.set_x_fn(self.component, self.px_address, self.nx)
        if status > FMI2_WARNING:
            raise FMICallException(function="fmi2SetContinuousStates", status=status)

    def _get_nominals(self) -> None:
        status = self.calls.get_nominals_fn(self.component, self.pabstol_address, self.nx)
        if status > FMI2_WARNING:
            raise FMICallException(function="fmi2GetNominalsOfContinuousStates", status=status)

    # ---- CVODE callbacks: an FMI error stops CVODE and is re-raised after it returns ------------------------
    def _f(self, t: float, y: int, ydot: int, user_data: int) -> int:
        calls = self.calls
        component = self.component
        status = calls.set_time_fn(component, t)
        if status > FMI2_WARNING:
            self.failure = FMICallException(function="fmi2SetTime", status=status)
            return -1
        if self.discrete:
            ctypes.memset(self._data(ydot), 0, 8)
            return 0
        status = calls.set_x_fn(component, self._data(y), self.nx)
        if status > FMI2_WARNING:
            self.failure = FMICallException(function="fmi2SetContinuousStates", status=status)
            return -1
        status = calls.get_dx_fn(component, self._data(ydot), self.nx)
        if status > FMI2_WARNING:
            self.failure = FMICallException(function="fmi2GetDerivatives", status=status)
            return -1
        return 0

    def _g(self, t: float, y: int, gout: int, user_data: int) -> int:
        calls = self.calls
        component = self.component
        status = calls.set_time_fn(component, t)
        if status > FMI2_WARNING:
            self.failure = FMICallException(function="fmi2SetTime", status=status)
            return -1
        if not self.discrete:
            status = calls.set_x_fn(component, self._data(y), self.nx)
            if status > FMI2_WARNING:
                self.failure = FMICallException(function="fmi2SetContinuousStates", status=status)
                return -1
        status = calls.get_z_fn(component, gout, self.nz)
        if status > FMI2_WARNING:
            self.failure = FMICallException(function="fmi2GetEventIndicators", status=status)
            return -1
        return 0

    def _error_handler(self, line: Any, func: Any, file: Any, msg: Any, err_code: Any, err_user_data: Any,
                       sunctx: Any) -> None:
        self.error_info = (err_code, func.decode("utf-8"), file.decode("utf-8"), msg.decode("utf-8"))

    # ---- integration --------------------------------------------------------------------------------------
    def advance(self, t_next: float) -> tuple[bool, np.ndarray, float]:
        self.failure = None
        if not self.discrete:
            self._get_x()
        self._set_stop_time(self.cvode_mem, t_next)
        context = self.context
        if context is not None:
            context.failed_function = 0
        flag = self._CVode(self.cvode_mem, t_next, self.x, self._p_t_ret, self._CV_NORMAL)
        if context is not None and context.failed_function:
            raise FMICallException(function=native.FUNCTIONS[context.failed_function], status=context.failed_status)
        if self.failure is not None:
            raise self.failure
        if not self.discrete:
            self._set_x()
        roots = np.zeros(self.nz, dtype=np.int32)
        if flag == self._CV_ROOT_RETURN:
            self._CVodeGetRootInfo(self.cvode_mem, np.ctypeslib.as_ctypes(roots))
        elif flag < 0:
            info = self.error_info or (flag, "CVode", "", "")
            raise RuntimeError(f"CVODE failed (code {info[0]}) in {info[1]}: {info[3]}")
        return flag == self._CV_ROOT_RETURN, roots, self._t_ret.value

    @property
    def callback_counts(self) -> tuple[int, int] | None:
        """(right-hand-side, root-function) evaluations so far with the C callbacks, else None."""
        return None if self.context is None else (self.context.rhs_calls, self.context.root_calls)

    def reset(self, time: float) -> None:
        if not self.discrete:
            self._get_x()
            self._get_nominals()
            self.npabstol *= self.reltol
        self._CVodeReInit(self.cvode_mem, time, self.x)

    def __del__(self) -> None:
        try:
            self._free(byref(c_void_p(self.cvode_mem)))
        except Exception:
            pass


def _ok(status: int) -> None:
    if status != 0:
        raise RuntimeError("a CVODE set-up call failed")
