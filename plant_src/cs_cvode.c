/*
 * Co-Simulation: doStep integrates the plant with SUNDIALS CVODE 6.x (BDF, dense direct solver, root
 * finding on the event indicators) inside the FMU. The integrator is restarted at every communication
 * point from the states in the variable array (inputs change there), so a step depends only on the FMU
 * state: get/set FMU state and continue is bit-identical. Events inside a step (contact onset, stick/slip,
 * end stops, falls) stop the integrator at the root, which is then restarted there.
 */
#include <math.h>
#include <stdlib.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "fmu_glue.h"
#include "model_io.h"

typedef struct {
    SUNContext ctx;
    N_Vector y, abstol;
    SUNMatrix A;
    SUNLinearSolver LS;
    void *mem;
    int initialized; /* CVodeInit done */
} CvodeWork;

static int rhs(realtype t, N_Vector y, N_Vector ydot, void *user_data) {
    FmuInstance *inst = (FmuInstance *)user_data;
    return plant_evaluate_at(inst, t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), NULL) == 0 ? 0 : 1;
}

static int roots(realtype t, N_Vector y, realtype *g, void *user_data) {
    FmuInstance *inst = (FmuInstance *)user_data;
    double dx[NX];
    PlantOutputs o;
    if (plant_evaluate_at(inst, t, N_VGetArrayPointer(y), dx, &o) != 0) return 1;
    plant_event_indicators(&inst->s.m.params, &o, g);
    return 0;
}

static void error_handler(int code, const char *module, const char *function, char *msg, void *user_data) {
    const FmuInstance *inst = (const FmuInstance *)user_data;
    fmu_log(inst, code < 0 ? fmi2Warning : fmi2OK, "logWarning", "%s %s (%d): %s", module, function, code, msg);
}

void plant_cs_free(FmuInstance *inst) {
    CvodeWork *w = (CvodeWork *)inst->workspace;
    if (w == NULL) return;
    if (w->mem) CVodeFree(&w->mem);
    if (w->LS) SUNLinSolFree(w->LS);
    if (w->A) SUNMatDestroy(w->A);
    if (w->y) N_VDestroy(w->y);
    if (w->abstol) N_VDestroy(w->abstol);
    if (w->ctx) SUNContext_Free(&w->ctx);
    free(w);
    inst->workspace = NULL;
}

static CvodeWork *work(FmuInstance *inst) {
    CvodeWork *w = (CvodeWork *)inst->workspace;
    if (w) return w;
    w = (CvodeWork *)calloc(1, sizeof *w);
    if (w == NULL) return NULL;
    inst->workspace = w;
    if (SUNContext_Create(NULL, &w->ctx) != 0) goto fail;
    w->y = N_VNew_Serial(NX, w->ctx);
    w->abstol = N_VNew_Serial(NX, w->ctx);
    if (!w->y || !w->abstol) goto fail;
    w->mem = CVodeCreate(CV_BDF, w->ctx);
    if (!w->mem) goto fail;
    w->A = SUNDenseMatrix(NX, NX, w->ctx);
    if (!w->A) goto fail;
    w->LS = SUNLinSol_Dense(w->y, w->A, w->ctx);
    if (!w->LS) goto fail;
    return w;
fail:
    plant_cs_free(inst);
    return NULL;
}

fmi2Status model_do_step(FmuInstance *inst, fmi2Real t, fmi2Real h) {
    CvodeWork *w = work(inst);
    double *y, tret = t, tend = t + h;
    const fmi2Real *r = inst->s.r;
    int k, flag, terminate = 0, restarts = 0;
    PlantOutputs o;
    double dx[NX];
    if (w == NULL) return fmu_error(inst, "fmi2DoStep: out of memory for the integrator");
    y = N_VGetArrayPointer(w->y);
    plant_read_states(inst, y);
    for (k = 0; k < NX; k++) N_VGetArrayPointer(w->abstol)[k] = r[VR_cs_abs_tol] * fmu_state_nominal[k];
    if (!w->initialized) {
        if (CVodeInit(w->mem, rhs, t, w->y) != CV_SUCCESS) return fmu_error(inst, "fmi2DoStep: CVodeInit failed");
        if (CVodeSetLinearSolver(w->mem, w->LS, w->A) != CV_SUCCESS)
            return fmu_error(inst, "fmi2DoStep: CVodeSetLinearSolver failed");
        if (CVodeRootInit(w->mem, NZ, roots) != CV_SUCCESS) return fmu_error(inst, "fmi2DoStep: CVodeRootInit failed");
        CVodeSetErrHandlerFn(w->mem, error_handler, inst);
        w->initialized = 1;
    } else if (CVodeReInit(w->mem, t, w->y) != CV_SUCCESS) {
        return fmu_error(inst, "fmi2DoStep: CVodeReInit failed");
    }
    CVodeSetUserData(w->mem, inst);
    CVodeSVtolerances(w->mem, r[VR_cs_rel_tol], w->abstol);
    CVodeSetMaxNumSteps(w->mem, 100000);
    CVodeSetMaxStep(w->mem, r[VR_cs_max_step] > 0 ? r[VR_cs_max_step] : 0.0);
    CVodeSetStopTime(w->mem, tend);
    while (tret < tend) {
        flag = CVode(w->mem, tend, w->y, &tret, CV_NORMAL);
        if (flag < 0) {
            plant_read_states(inst, y); /* leave the state as it was */
            return fmu_error(inst, "fmi2DoStep: CVODE failed with flag %d at t = %.9g (step from %.9g, size %g)", flag,
                             tret, t, h);
        }
        if (flag == CV_ROOT_RETURN) {
            inst->s.time = tret;
            if (plant_evaluate_at(inst, tret, y, dx, &o) != 0)
                return fmu_error(inst, "fmi2DoStep: the right-hand side is not finite at t = %.9g", tret);
            plant_check_fall(inst, &o, &terminate);
            if (terminate) {
                plant_write_states(inst, y);
                inst->s.outputs_stale = 1;
                plant_update_outputs(inst);
                inst->s.outputs_stale = 0;
                fmu_log(inst, fmi2Discard, "logDiscard",
                        "fmi2DoStep: the model fell at t = %.9g s (stop_on_fall): the step ends there", tret);
                return fmi2Discard;
            }
            if (tret < tend) {
                if (++restarts > 10000)
                    return fmu_error(inst, "fmi2DoStep: more than 10000 events in one step (chattering at t = %.9g)", tret);
                if (CVodeReInit(w->mem, tret, w->y) != CV_SUCCESS)
                    return fmu_error(inst, "fmi2DoStep: CVodeReInit failed at t = %.9g", tret);
            }
        }
    }
    inst->s.time = tend;
    plant_write_states(inst, y);
    inst->s.outputs_stale = 1;
    if (plant_evaluate_at(inst, tend, y, dx, &o) == 0) plant_check_fall(inst, &o, &terminate);
    return fmi2OK;
}
