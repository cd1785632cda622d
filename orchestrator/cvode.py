"""CVODE for the Model-Exchange plant with its callbacks calling the FMU directly.

The solver of ``fmpy.sundials.CVodeSolver`` (FMPy's bundled SUNDIALS, BDF, Newton's method with a dense
linear solver, root finding on the event indicators; the same tolerances) with three differences: a CVODE
stop time at every target (the master's semantics); callbacks that take plain pointers and call the FMU's C
functions directly (``orchestrator.fmi``) instead of going through FMPy's wrappers and ctypes pointer objects
(the right-hand side is evaluated thousands of times per simulated second); and our own Newton matrix and
linear solver (``NewtonSystem``), because the master restarts the integrator (``CVodeReInit``) at every input
change and every event, thousands of times in a walking trial:

- CVODE starts every restart with a new Newton matrix; its internal difference-quotient Jacobian costs a
  right-hand side per state. Ours (``CVodeSetLinSysFn``) is the same kind of forward difference quotient, and
  kept: the kept one serves those requests as long as Newton's method converges with it and it is younger
  than ``MAX_JACOBIAN_AGE`` steps; every other request (CVODE's own periodic refresh, a convergence failure)
  gets a fresh one.
- The linear solver factors only the states that need it: a state whose Jacobian column has nothing off the
  diagonal (energy accumulators, locked joints, points out of contact; 29 of 47 while walking) appears in no
  other equation, so it is solved from its own row after an LU of the others. The same solution as an LU of
  the whole matrix, at a fraction of the cost.

Both run in C (``orchestrator.native``), on SUNDIALS' own LU kernels. FMPy's ``CVodeSolver`` (the path of
FMPy's wrappers, ``orchestrator.plant``) uses the same ``NewtonSystem``, so both paths give the same results.
"""

from __future__ import annotations

import ctypes
from ctypes import CFUNCTYPE, POINTER, Structure, byref, c_double, c_int, c_long, c_longlong, c_void_p, cast
from typing import Any

import numpy as np
from fmpy.fmi1 import FMICallException

from orchestrator import beacon, native
from orchestrator.fmi import FMI2_WARNING, ModelCalls

# CVODE steps over which a kept Jacobian may serve restarts (CVODE itself refreshes it every 51 steps of one run,
# but a run between two restarts is mostly shorter than that)
MAX_JACOBIAN_AGE = 200


def _function(library: Any, name: str, restype: Any, *argtypes: Any) -> Any:
    """A SUNDIALS function with its own types (FMPy's declarations of the same symbols stay untouched)."""
    return CFUNCTYPE(restype, *argtypes)(native.address(getattr(library, name)))


_LS_OPS = ("gettype", "getid", "setatimes", "setpreconditioner", "setscalingvectors", "setoptions", "setzeroguess",
           "initialize", "setup", "solve", "numiters", "resnorm", "lastflag", "space", "resid", "free")


class _LinearSolverOps(Structure):
    """struct _generic_SUNLinearSolver_Ops of SUNDIALS 7 (checked against the dense solver's at run time)."""

    _fields_ = [(name, c_void_p) for name in _LS_OPS]


class _LinearSolver(Structure):
    _fields_ = [("content", c_void_p), ("ops", POINTER(_LinearSolverOps)), ("sunctx", c_void_p)]


_layout: bool | None = None


def _ops_layout_ok(x: Any, matrix: Any, sunctx: Any) -> bool:
    """Whether the SUNLinearSolver_Ops layout above is the library's: the dense solver's functions sit where
    we would put ours."""
    global _layout
    if _layout is None:
        from fmpy.sundials import SUNLinSol_Dense
        from fmpy.sundials.libraries import sundials_sunlinsoldense as dense

        ops = cast(SUNLinSol_Dense(x, matrix, sunctx), POINTER(_LinearSolver)).contents.ops.contents
        _layout = (ops.gettype == native.address(dense.SUNLinSolGetType_Dense)
                   and ops.setup == native.address(dense.SUNLinSolSetup_Dense)
                   and ops.solve == native.address(dense.SUNLinSolSolve_Dense)
                   and ops.lastflag == native.address(dense.SUNLinSolLastFlag_Dense))
    return _layout


class NewtonSystem:
    """The Newton iteration's matrix and linear solver for one CVODE instance (see the module docstring).

    Gives CVODE its own Newton solver (CVODE's default one, created here for a handle on its failure count), a
    linear-system function (``CVodeSetLinSysFn``: the kept or a fresh Jacobian into I - gamma J) and the linear
    solver (a SUNLinearSolver of ours, or SUNDIALS' dense one should its structure not be as expected), all in
    C (``orchestrator.native``); ``context`` is CVODE's user data, its FMI functions the right-hand side of the
    difference quotient. Call ``before_reinit`` just before each ``CVodeReInit``.
    """

    def __init__(self, cvode_mem: int, sunctx: Any, x: Any, matrix: Any, nx: int, nominal: np.ndarray,
                 context: Any) -> None:
        """``nominal``: the states' nominal values (the increments' scale), kept up to date by the caller."""
        from fmpy.sundials import SUNLinSol_Dense
        from fmpy.sundials.libraries import (sundials_core, sundials_cvode, sundials_nvecserial,
                                             sundials_sunmatrixdense)

        n = nx
        lib = native.library()
        self.cvode_mem = cvode_mem
        self.nx = n
        self.context = context
        self.linear = native.Reduced()
        self.nominal = nominal
        self.kept = np.zeros((n, n))  # kept[col] is column col (column-major, like the dense matrix)
        self.coupled = np.zeros(n, dtype=np.int32)
        self._count = c_long(0)
        self._num_steps = _function(sundials_cvode, "CVodeGetNumSteps", c_int, c_void_p, c_void_p)
        self._num_nls_fails = _function(sundials_cvode, "CVodeGetNumNonlinSolvConvFails", c_int, c_void_p, c_void_p)
        self._solve_fails = _function(sundials_cvode, "SUNNonlinSolGetNumConvFails_Newton", c_int, c_void_p,
                                      c_void_p)
        self._matrix_data = _function(sundials_sunmatrixdense, "SUNDenseMatrix_Data", c_void_p, c_void_p)
        self._data = _function(sundials_nvecserial, "N_VGetArrayPointer_Serial", c_void_p, c_void_p)
        self._getrf = _function(sundials_core, "SUNDlsMat_denseGETRF", c_longlong, c_void_p, c_longlong, c_longlong,
                                c_void_p)
        self._getrs = _function(sundials_core, "SUNDlsMat_denseGETRS", None, c_void_p, c_longlong, c_void_p, c_void_p)
        self._matvec = _function(sundials_core, "SUNDlsMat_denseMatvec", None, c_void_p, c_void_p, c_void_p,
                                 c_longlong, c_longlong)
        self._free_nls = _function(sundials_cvode, "SUNNonlinSolFree_Newton", c_int, c_void_p)
        self._free_empty = _function(sundials_core, "SUNLinSolFreeEmpty", None, c_void_p)
        set_nls = _function(sundials_cvode, "CVodeSetNonlinearSolver", c_int, c_void_p, c_void_p)
        set_linear_solver = _function(sundials_cvode, "CVodeSetLinearSolver", c_int, c_void_p, c_void_p, c_void_p)
        set_linsys = _function(sundials_cvode, "CVodeSetLinSysFn", c_int, c_void_p, c_void_p)
        ctx = cast(sunctx, c_void_p).value

        self.nls = _function(sundials_cvode, "SUNNonlinSol_Newton", c_void_p, c_void_p, c_void_p)(
            cast(x, c_void_p).value, ctx)
        if not self.nls:
            raise RuntimeError("a CVODE set-up call failed")
        _ok(set_nls(cvode_mem, self.nls))

        # the linear solver's workspace (Reduced in cvode_callbacks.c)
        self.rest = np.zeros(n, dtype=np.int64)
        self.diag = np.zeros(n, dtype=np.int64)
        self.pivots = np.zeros(n, dtype=np.int64)
        self.packed = np.zeros(n * n)
        self.below = np.zeros(n * n)
        self.diag_values = np.zeros(n)
        self.work = np.zeros(n)
        self.product = np.zeros(n)
        self.columns = np.zeros(n, dtype=np.uint64)  # column pointers for the kernels (double **)
        self.below_columns = np.zeros(n, dtype=np.uint64)
        r = self.linear
        r.n, r.data = n, native.address(self._data)
        r.getrf, r.getrs, r.matvec = (native.address(f) for f in (self._getrf, self._getrs, self._matvec))
        for name in ("rest", "diag", "pivots", "packed", "below", "diag_values", "work", "product", "columns",
                     "below_columns"):
            setattr(r, name, getattr(self, name).ctypes.data)
        matrix_address = cast(matrix, c_void_p).value
        if _ops_layout_ok(x, matrix, sunctx):
            self.solver = _function(sundials_core, "SUNLinSolNewEmpty", c_void_p, c_void_p)(ctx)
            if not self.solver:
                raise RuntimeError("a CVODE set-up call failed")
            solver = cast(self.solver, POINTER(_LinearSolver)).contents
            solver.content = ctypes.addressof(r)
            ops = solver.ops.contents
            ops.gettype, ops.setup, ops.solve, ops.lastflag = (native.address(getattr(lib, name)) for name in (
                "orchestrator_ls_type", "orchestrator_ls_setup", "orchestrator_ls_solve", "orchestrator_ls_last_flag"))
            self._own_solver = True
        else:
            self.solver = cast(SUNLinSol_Dense(x, matrix, sunctx), c_void_p).value
            self._own_solver = False
            r.full = 1
        _ok(set_linear_solver(cvode_mem, self.solver, matrix_address))

        c = self.context
        c.cvode_mem, c.nls, c.nx = cvode_mem, self.nls, n
        c.num_steps = native.address(self._num_steps)
        c.num_nls_fails = native.address(self._num_nls_fails)
        c.solve_fails = native.address(self._solve_fails)
        c.matrix_data = native.address(self._matrix_data)
        c.nominal = self.nominal.ctypes.data
        c.kept = self.kept.ctypes.data
        c.coupled = self.coupled.ctypes.data
        c.max_age = MAX_JACOBIAN_AGE
        c.linear = ctypes.addressof(r)
        _ok(set_linsys(cvode_mem, native.address(lib.orchestrator_linsys)))

    def _get(self, function: Any, handle: int) -> int:
        function(handle, byref(self._count))
        return self._count.value

    # ---- restarts and the end -----------------------------------------------------------------------------
    def before_reinit(self) -> None:
        """CVODE counts its steps from 0 again after CVodeReInit: the age of the kept Jacobian counts on."""
        self.context.steps_base += self._get(self._num_steps, self.cvode_mem)

    def free(self) -> None:
        """After CVodeFree (CVODE owns neither the Newton solver nor the linear solver it was given)."""
        if self.nls:
            self._free_nls(self.nls)
            self.nls = None
        if self._own_solver and self.solver:
            cast(self.solver, POINTER(_LinearSolver)).contents.content = None
            self._free_empty(self.solver)
            self.solver = None


def context(instance: Any, nx: int, nz: int, discrete: bool) -> Any:
    """The C callbacks' context (``native.Context``) for an FMU instance: its FMI functions, called directly."""
    from fmpy.sundials.libraries import sundials_nvecserial

    functions = instance._functions
    return native.Context(
        component=instance.component, set_time=native.address(functions["fmi2SetTime"]),
        set_x=native.address(functions["fmi2SetContinuousStates"]),
        get_dx=native.address(functions["fmi2GetDerivatives"]),
        get_z=native.address(functions["fmi2GetEventIndicators"]),
        data=native.address(sundials_nvecserial.N_VGetArrayPointer_Serial), nx=nx, nz=nz, discrete=int(discrete))


class DirectCvode:
    """``advance(t_next) -> (root found, roots, t reached)`` with a stop time at t_next; ``reset(t)``."""

    def __init__(self, nx: int, nz: int, calls: ModelCalls, start: float, max_step: float, rtol: float,
                 max_num_steps: int = 100000) -> None:
        from fmpy.sundials import (CV_BDF, CVodeCreate, CVodeInit, CVodeRootInit, CVodeSetMaxNumSteps, CVodeSetMaxStep, CVodeSetNoInactiveRootWarn,
                                   CVodeSVtolerances, CVRhsFn, CVRootFn, N_VNew_Serial, NV_DATA_S, SUN_COMM_NULL,
                                   SUNContext, SUNContext_Create, SUNContext_PushErrHandler, SUNDenseMatrix,
                                   SUNErrHandlerFn)
        from fmpy.sundials.cvode import CV_NORMAL, CV_ROOT_RETURN, CVodeGetRootInfo, CVodeReInit, sundials_cvode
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
        self._CVodeGetRootInfo, self._CVodeReInit = CVodeGetRootInfo, CVodeReInit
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
        self.npabstol = np.ctypeslib.as_array(self.pabstol, (self.nx,))
        self.nominal = np.ones(self.nx)
        if self.discrete:
            np.ctypeslib.as_array(self.px, (self.nx,))[:] = 1.0
        else:
            self._get_x()
            self._get_nominals()
        np.multiply(self.nominal, self.reltol, out=self.npabstol)
        self.cvode_mem = CVodeCreate(CV_BDF, self.sunctx)
        lib = native.library()
        # the C callbacks (orchestrator.native), their context passed as CVODE's user data
        self.context = context(calls.instance, self.nx, self.nz, self.discrete)
        set_user_data = CFUNCTYPE(c_int, c_void_p, c_void_p)(native.address(sundials_cvode.CVodeSetUserData))
        _ok(set_user_data(self.cvode_mem, ctypes.addressof(self.context)))
        self._rhs_typed = cast(native.address(lib.orchestrator_rhs), CVRhsFn)
        self._root_typed = cast(native.address(lib.orchestrator_root), CVRootFn)
        self._ehfun = SUNErrHandlerFn(self._error_handler)
        _ok(CVodeInit(self.cvode_mem, self._rhs_typed, start, self.x))
        _ok(CVodeSVtolerances(self.cvode_mem, rtol, self.abstol))
        _ok(CVodeRootInit(self.cvode_mem, self.nz, self._root_typed))
        self.A = SUNDenseMatrix(self.nx, self.nx, self.sunctx)
        self.newton = NewtonSystem(self.cvode_mem, self.sunctx, self.x, self.A, self.nx, self.nominal, self.context)
        _ok(CVodeSetMaxStep(self.cvode_mem, max_step))
        _ok(CVodeSetMaxNumSteps(self.cvode_mem, max_num_steps))
        _ok(CVodeSetNoInactiveRootWarn(self.cvode_mem))
        _ok(SUNContext_PushErrHandler(self.sunctx, self._ehfun, None))
        self._t_ret = realtype(0.0)
        self._t_ret_address = ctypes.addressof(self._t_ret)
        self.x_address = cast(self.x, c_void_p).value
        # CVode with plain pointers (FMPy's declaration converts its typed arguments on every call)
        self._cvode = _function(sundials_cvode, "CVode", c_int, c_void_p, c_double, c_void_p, c_void_p, c_int)
        self._no_roots = np.zeros(self.nz, dtype=np.int32)
        self._no_roots.flags.writeable = False

    # ---- FMU access ---------------------------------------------------------------------------------------
    def _get_x(self) -> None:
        beacon.enter(self.component, "fmi2GetContinuousStates")
        status = self.calls.get_x_fn(self.component, self.px_address, self.nx)
        beacon.leave()
        if status > FMI2_WARNING:
            raise FMICallException(function="fmi2GetContinuousStates", status=status)

    def _set_x(self) -> None:
        beacon.enter(self.component, "fmi2SetContinuousStates")
        status = self.calls.set_x_fn(self.component, self.px_address, self.nx)
        beacon.leave()
        if status > FMI2_WARNING:
            raise FMICallException(function="fmi2SetContinuousStates", status=status)

    def _get_nominals(self) -> None:
        beacon.enter(self.component, "fmi2GetNominalsOfContinuousStates")
        status = self.calls.get_nominals_fn(self.component, self.nominal.ctypes.data, self.nx)
        beacon.leave()
        if status > FMI2_WARNING:
            raise FMICallException(function="fmi2GetNominalsOfContinuousStates", status=status)

    # ---- CVODE's errors ------------------------------------------------------------------------------------
    def _error_handler(self, line: Any, func: Any, file: Any, msg: Any, err_code: Any, err_user_data: Any,
                       sunctx: Any) -> None:
        self.error_info = (err_code, func.decode("utf-8"), file.decode("utf-8"), msg.decode("utf-8"))

    # ---- integration --------------------------------------------------------------------------------------
    def advance(self, t_next: float) -> tuple[bool, np.ndarray, float]:
        self.failure = None
        if not self.discrete:
            self._get_x()
        self._set_stop_time(self.cvode_mem, t_next)
        self.context.failed_function = 0
        flag = self._cvode(self.cvode_mem, t_next, self.x_address, self._t_ret_address, self._CV_NORMAL)
        self._raise_fmi_failure()
        if self.failure is not None:
            raise self.failure
        if not self.discrete:
            self._set_x()
        if flag == self._CV_ROOT_RETURN:
            roots = np.zeros(self.nz, dtype=np.int32)
            self._CVodeGetRootInfo(self.cvode_mem, np.ctypeslib.as_ctypes(roots))
            return True, roots, self._t_ret.value
        if flag < 0:
            raise self._cvode_error(flag, "CVode")
        return False, self._no_roots, self._t_ret.value

    def _raise_fmi_failure(self) -> None:
        """An FMI call that failed in the C code (a callback, or NativePass) as FMPy's exception."""
        context = self.context
        if context.failed_function:
            raise FMICallException(function=native.FUNCTIONS[context.failed_function], status=context.failed_status)

    def _cvode_error(self, flag: int, function: str) -> RuntimeError:
        info = self.error_info or (flag, function, "", "")
        return RuntimeError(f"CVODE failed (code {info[0]}) in {info[1]}: {info[3]}")

    def native_pass(self, needs_completed: bool, z_now: np.ndarray, z_prev: np.ndarray) -> NativePass:
        return NativePass(self, needs_completed, z_now, z_prev)

    @property
    def callback_counts(self) -> tuple[int, int]:
        """(right-hand-side, root-function) evaluations so far."""
        return self.context.rhs_calls, self.context.root_calls

    def reset(self, time: float) -> None:
        if not self.discrete:
            self._get_x()
            self._get_nominals()
            np.multiply(self.nominal, self.reltol, out=self.npabstol)
        self.newton.before_reinit()
        self._CVodeReInit(self.cvode_mem, time, self.x)

    def __del__(self) -> None:
        try:
            self._free(byref(c_void_p(self.cvode_mem)))
            self.newton.free()
        except Exception:
            pass


class NativePass:
    """Two pieces of ``MePlant`` in C (``orchestrator.native``), with the FMI calls its Python code makes:

    - ``run(target, end)``: one pass of ``MePlant.advance``'s loop that integrates (``orchestrator_pass``):
      CVode to target, then the step and state events there; returns the pass (root, time, enter, terminate,
      crossed: the signs of z_now differ from those of z_prev; finished: it reached ``end``, the interval's
      end, with nothing to handle, and made advance's last call; NaN: never).
    - ``input_restart(time)``: after continuous inputs changed (``orchestrator_input_restart``): the indicators
      compared with z_prev; true when they crossed (the caller handles the event), else ``DirectCvode.reset``
      and z_prev = z_now.

    Failures raise as the Python code does. The caller keeps the buffers z_now and z_prev alive and in place."""

    def __init__(self, solver: DirectCvode, needs_completed: bool, z_now: np.ndarray, z_prev: np.ndarray) -> None:
        from fmpy.sundials.cvode import CVodeReInit

        lib = native.library()
        self.solver = solver
        functions = solver.calls.instance._functions
        self.state = native.Pass(
            context=ctypes.addressof(solver.context), get_x=native.address(functions["fmi2GetContinuousStates"]),
            completed=native.address(functions["fmi2CompletedIntegratorStep"]),
            set_stop_time=native.address(solver._set_stop_time), cvode=native.address(solver._cvode),
            x=solver.x_address, z_now=z_now.ctypes.data, z_prev=z_prev.ctypes.data,
            needs_completed=int(needs_completed), normal=solver._CV_NORMAL, root_return=solver._CV_ROOT_RETURN,
            get_nominals=native.address(functions["fmi2GetNominalsOfContinuousStates"]),
            reinit=native.address(CVodeReInit), abstol=solver.npabstol.ctypes.data, rtol=solver.reltol)
        self._address = ctypes.addressof(self.state)
        self._pass, self._restart = lib.orchestrator_pass, lib.orchestrator_input_restart

    def _raise(self, function: str) -> None:
        self.solver._raise_fmi_failure()
        raise self.solver._cvode_error(self.state.flag, function)

    def run(self, target: float, end: float) -> native.Pass:
        if self._pass(self._address, target, end) != 0:
            self._raise("CVode")
        return self.state

    def input_restart(self, time: float) -> bool:
        if self._restart(self._address, time) != 0:
            self._raise("CVodeReInit")
        return bool(self.state.crossed)


def _ok(status: int) -> None:
    if status != 0:
        raise RuntimeError("a CVODE set-up call failed")
