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

Both run in C with ``orchestrator.native``, else in Python on the same SUNDIALS kernels: the same numbers.
The reference path (``orchestrator.plant``, FMPy's ``CVodeSolver``) uses the same ``NewtonSystem``, so the fast
and the reference paths still give the same results.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable
from ctypes import CFUNCTYPE, POINTER, Structure, byref, c_double, c_int, c_long, c_longlong, c_void_p, cast
from typing import Any

import numpy as np
from fmpy.fmi1 import FMICallException

from orchestrator import native
from orchestrator.fmi import FMI2_WARNING, ModelCalls

_RHS = CFUNCTYPE(c_int, c_double, c_void_p, c_void_p, c_void_p)  # t, N_Vector y, N_Vector ydot, user data
_ROOT = CFUNCTYPE(c_int, c_double, c_void_p, c_void_p, c_void_p)  # t, N_Vector y, realtype *gout, user data

# CVODE steps over which a kept Jacobian may serve restarts (CVODE itself refreshes it every 51 steps of one run,
# but a run between two restarts is mostly shorter than that)
MAX_JACOBIAN_AGE = 200
SRUR = 1.4901161193847656e-08  # sqrt(DBL_EPSILON): the difference quotient's relative increment


def _function(library: Any, name: str, restype: Any, *argtypes: Any) -> Any:
    """A SUNDIALS function with its own types (FMPy's declarations of the same symbols stay untouched)."""
    return CFUNCTYPE(restype, *argtypes)(native.address(getattr(library, name)))


def _view(address: int, n: int) -> np.ndarray:
    return np.ctypeslib.as_array((c_double * n).from_address(address))


_LS_OPS = ("gettype", "getid", "setatimes", "setpreconditioner", "setscalingvectors", "setoptions", "setzeroguess",
           "initialize", "setup", "solve", "numiters", "resnorm", "lastflag", "space", "resid", "free")


class _LinearSolverOps(Structure):
    """struct _generic_SUNLinearSolver_Ops of SUNDIALS 7 (checked against the dense solver's at run time)."""

    _fields_ = [(name, c_void_p) for name in _LS_OPS]


class _LinearSolver(Structure):
    _fields_ = [("content", c_void_p), ("ops", POINTER(_LinearSolverOps)), ("sunctx", c_void_p)]


# t, N_Vector y, N_Vector fy, SUNMatrix A, jok, *jcur, gamma, user data, three N_Vector work vectors
_LINSYS = CFUNCTYPE(c_int, c_double, c_void_p, c_void_p, c_void_p, c_int, POINTER(c_int), c_double, c_void_p,
                    c_void_p, c_void_p, c_void_p)
_LS_TYPE = CFUNCTYPE(c_int, c_void_p)
_LS_SETUP = CFUNCTYPE(c_int, c_void_p, c_void_p)
_LS_SOLVE = CFUNCTYPE(c_int, c_void_p, c_void_p, c_void_p, c_void_p, c_double)
_LS_FLAG = CFUNCTYPE(c_longlong, c_void_p)
_LUFACT_FAIL = 808  # SUNLS_LUFACT_FAIL: a singular Newton matrix, recoverable (CVODE tries a smaller step)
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


class _Pattern:
    """Which states are in the LU and which are solved from their own rows, with the index arrays and the
    workspace views the Python fallback needs for it (rebuilt only when the split changes)."""

    def __init__(self, key: bytes, alone: np.ndarray, system: NewtonSystem) -> None:
        self.key = key
        self.rest, self.diag = np.flatnonzero(~alone), np.flatnonzero(alone)
        nr, nd = self.nr, self.nd = len(self.rest), len(self.diag)
        self.rest_rest, self.rest_diag = np.ix_(self.rest, self.rest), np.ix_(self.rest, self.diag)
        self.index = np.arange(nr)
        self.packed = system.packed[:nr * nr].reshape(nr, nr)
        self.below = system.below[:nr * nd].reshape(nr, nd)
        self.work, self.product, self.diag_values = system.work[:nr], system.product[:nd], system.diag_values[:nd]
        system.rest[:nr], system.diag[:nd] = self.rest, self.diag
        system.columns[:nr] = system.packed.ctypes.data + 8 * nr * np.arange(nr, dtype=np.uint64)
        system.below_columns[:nr] = system.below.ctypes.data + 8 * nd * np.arange(nr, dtype=np.uint64)


class NewtonSystem:
    """The Newton iteration's matrix and linear solver for one CVODE instance (see the module docstring).

    Gives CVODE its own Newton solver (CVODE's default one, created here for a handle on its failure count), a
    linear-system function (``CVodeSetLinSysFn``: the kept or a fresh Jacobian into I - gamma J) and the linear
    solver (a SUNLinearSolver of ours, or SUNDIALS' dense one should its structure not be as expected). In C
    with ``lib`` (``context`` is then CVODE's user data), else in Python with ``evaluate(t, y, ydot)`` (N_Vector
    addresses; the right-hand-side callback CVODE calls) as the right-hand side: ``keep_serves``,
    ``_difference_quotient``, ``_form``, ``_setup`` and ``_solve`` do what their namesakes in ``native.SOURCE``
    do, operation for operation. Call ``before_reinit`` just before each ``CVodeReInit``.
    """

    def __init__(self, cvode_mem: int, sunctx: Any, x: Any, matrix: Any, nx: int, nominal: np.ndarray,
                 lib: ctypes.CDLL | None = None, context: native.Context | None = None,
                 evaluate: Callable[[float, int, int], int] | None = None) -> None:
        """``nominal``: the states' nominal values (the increments' scale), kept up to date by the caller."""
        from fmpy.sundials import SUNLinSol_Dense
        from fmpy.sundials.libraries import (sundials_core, sundials_cvode, sundials_nvecserial,
                                             sundials_sunmatrixdense)

        n = nx
        self.cvode_mem = cvode_mem
        self.nx = n
        self.context = context if context is not None else native.Context()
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

        # the linear solver's workspace (Reduced in native.SOURCE)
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
        self._callbacks: tuple[Any, ...] = ()
        self._views: dict[int, np.ndarray] = {}
        self._pattern: _Pattern | None = None
        self._address = {name: getattr(self, name).ctypes.data for name in (
            "packed", "below", "pivots", "work", "product", "columns", "below_columns")}
        matrix_address = cast(matrix, c_void_p).value
        if _ops_layout_ok(x, matrix, sunctx):
            self.solver = _function(sundials_core, "SUNLinSolNewEmpty", c_void_p, c_void_p)(ctx)
            if not self.solver:
                raise RuntimeError("a CVODE set-up call failed")
            solver = cast(self.solver, POINTER(_LinearSolver)).contents
            solver.content = ctypes.addressof(r)
            ops = solver.ops.contents
            if lib is not None:
                ops.gettype, ops.setup, ops.solve, ops.lastflag = (native.address(getattr(lib, name)) for name in (
                    "orchestrator_ls_type", "orchestrator_ls_setup", "orchestrator_ls_solve",
                    "orchestrator_ls_last_flag"))
            else:
                self._callbacks = (_LS_TYPE(lambda solver: 0), _LS_SETUP(self._setup), _LS_SOLVE(self._solve),
                                   _LS_FLAG(lambda solver: self.linear.last_flag))
                ops.gettype, ops.setup, ops.solve, ops.lastflag = (native.address(f) for f in self._callbacks)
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
        if lib is not None:
            _ok(set_linsys(cvode_mem, native.address(lib.orchestrator_linsys)))
        else:
            assert evaluate is not None
            self._evaluate = evaluate
            self._linsys_callback = _LINSYS(self._linsys)
            _ok(set_linsys(cvode_mem, native.address(self._linsys_callback)))

    def _get(self, function: Any, handle: int) -> int:
        function(handle, byref(self._count))
        return self._count.value

    # ---- the Python fallback (native.SOURCE's functions, step for step) -----------------------------------
    def keep_serves(self) -> bool:
        c = self.context
        return bool(c.have_kept) and self._get(self._num_steps, self.cvode_mem) == 0 \
            and self._get(self._num_nls_fails, self.cvode_mem) == 0 and self._get(self._solve_fails, self.nls) == 0 \
            and c.steps_base - c.kept_at < c.max_age

    def _linsys(self, t: float, y: int, fy: int, matrix: int, jok: int, jcur: Any, gamma: float, user_data: int,
                tmp1: int, tmp2: int, tmp3: int) -> int:
        c = self.context
        jcur[0] = 0
        if not jok or not c.have_kept:
            c.jac_calls += 1
            if not self.keep_serves():
                status = self._difference_quotient(t, y, fy, tmp1)
                if status != 0:
                    return status
                jcur[0] = 1
        self._form(matrix, gamma)
        return 0

    def _difference_quotient(self, t: float, y: int, fy: int, tmp: int) -> int:
        c, n, jac = self.context, self.nx, self.kept
        yv, f0, f1 = self._vector(y), self._vector(fy), self._vector(tmp)
        for col in range(n):
            keep = float(yv[col])
            size, nominal = abs(keep), float(self.nominal[col])
            inc = SRUR * (nominal if size < nominal else size)
            yv[col] = keep + inc
            inc = float(yv[col]) - keep  # the increment actually applied
            status = self._evaluate(t, y, tmp)
            yv[col] = keep
            if status != 0:
                return status
            np.subtract(f1, f0, out=jac[col])
            jac[col] /= inc
        off = jac != 0.0
        np.fill_diagonal(off, False)
        self.coupled[:] = off.any(axis=1)
        c.have_kept = 1
        c.kept_at = c.steps_base + self._get(self._num_steps, self.cvode_mem)
        c.jac_computed += 1
        return 0

    def _form(self, matrix: int, gamma: float) -> None:
        r, n, jac = self.linear, self.nx, self.kept
        g = -gamma
        if r.full:
            a = _view(self._matrix_data(matrix), n * n).reshape(n, n)
            np.multiply(jac, g, out=a)
            a[np.arange(n), np.arange(n)] += 1.0
            return
        diagonal = g * jac.diagonal() + 1.0
        alone = (self.coupled == 0) & (diagonal != 0.0)
        key = alone.tobytes()
        if self._pattern is None or self._pattern.key != key:  # which states are in the LU changed
            self._pattern = _Pattern(key, alone, self)
        p = self._pattern
        r.nr, r.nd = p.nr, p.nd
        np.multiply(jac[p.rest_rest], g, out=p.packed)  # packed[m] is column rest[m] on the rows rest
        p.packed[p.index, p.index] += 1.0
        np.multiply(jac[p.rest_diag], g, out=p.below)
        p.diag_values[:] = diagonal[p.diag]

    def _setup(self, solver: int, matrix: int) -> int:
        r = self.linear
        r.last_flag = self._getrf(self._address["columns"], r.nr, r.nr, self._address["pivots"]) if r.nr > 0 else 0
        r.setups += 1
        r.rest_sum += r.nr
        return _LUFACT_FAIL if r.last_flag > 0 else 0

    def _vector(self, nvector: int) -> np.ndarray:
        """The data of an N_Vector as an array; CVODE passes the same few, so the views are kept (by the data's
        address: a view stays right for whatever vector of this length lives there)."""
        address = self._data(nvector)
        view = self._views.get(address)
        if view is None:
            view = self._views[address] = _view(address, self.nx)
        return view

    def _solve(self, solver: int, matrix: int, x: int, b: int, tol: float) -> int:
        p, address = self._pattern, self._address
        assert p is not None
        xv, bv = self._vector(x), self._vector(b)
        p.work[:] = bv[p.rest]
        if p.nr > 0:
            self._getrs(address["columns"], p.nr, address["pivots"], address["work"])
        if p.nd > 0:
            product: Any = 0.0
            if p.nr > 0:
                self._matvec(address["below_columns"], address["work"], address["product"], p.nd, p.nr)
                product = p.product
            xv[p.diag] = (bv[p.diag] - product) / p.diag_values
        xv[p.rest] = p.work
        self.linear.solves += 1
        return 0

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


class DirectCvode:
    """``advance(t_next) -> (root found, roots, t reached)`` with a stop time at t_next; ``reset(t)``."""

    def __init__(self, nx: int, nz: int, calls: ModelCalls, start: float, max_step: float, rtol: float,
                 max_num_steps: int = 100000, native_callbacks: bool = True) -> None:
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
        self.newton = NewtonSystem(self.cvode_mem, self.sunctx, self.x, self.A, self.nx, self.nominal, lib,
                                   self.context, lambda t, y, ydot: self._f(t, y, ydot, 0))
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
        status = self.calls.get_x_fn(self.component, self.px_address, self.nx)
        if status > FMI2_WARNING:
            raise FMICallException(function="fmi2GetContinuousStates", status=status)

    def _set_x(self) -> None:
        status = self.calls.set_x_fn(self.component, self.px_address, self.nx)
        if status > FMI2_WARNING:
            raise FMICallException(function="fmi2SetContinuousStates", status=status)

    def _get_nominals(self) -> None:
        status = self.calls.get_nominals_fn(self.component, self.nominal.ctypes.data, self.nx)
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
        if context is not None and context.failed_function:
            raise FMICallException(function=native.FUNCTIONS[context.failed_function], status=context.failed_status)

    def _cvode_error(self, flag: int, function: str) -> RuntimeError:
        info = self.error_info or (flag, function, "", "")
        return RuntimeError(f"CVODE failed (code {info[0]}) in {info[1]}: {info[3]}")

    def native_pass(self, needs_completed: bool, z_now: np.ndarray, z_prev: np.ndarray) -> NativePass | None:
        """``NativePass`` with the C callbacks, else None."""
        if native.library() is None or self.context is None:
            return None
        return NativePass(self, needs_completed, z_now, z_prev)

    @property
    def callback_counts(self) -> tuple[int, int] | None:
        """(right-hand-side, root-function) evaluations so far with the C callbacks, else None."""
        return None if self.context is None else (self.context.rhs_calls, self.context.root_calls)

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
        assert lib is not None and solver.context is not None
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
