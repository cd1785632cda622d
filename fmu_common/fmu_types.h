/* Types of the generated variable tables (fmu_variables.c); see fmu_glue.h. */
#ifndef FMU_TYPES_H
#define FMU_TYPES_H

typedef enum { FMU_CAUSALITY_PARAMETER, FMU_CAUSALITY_CALCULATED_PARAMETER, FMU_CAUSALITY_INPUT,
               FMU_CAUSALITY_OUTPUT, FMU_CAUSALITY_LOCAL, FMU_CAUSALITY_INDEPENDENT } FmuCausality;
typedef enum { FMU_VARIABILITY_CONSTANT, FMU_VARIABILITY_FIXED, FMU_VARIABILITY_TUNABLE,
               FMU_VARIABILITY_DISCRETE, FMU_VARIABILITY_CONTINUOUS } FmuVariability;

/* Metadata of one variable, indexed by its value reference within its type. */
typedef struct {
    const char *name;
    FmuCausality causality;
    FmuVariability variability;
    int is_state; /* a continuous state of ME: set through fmi2SetContinuousStates, not fmi2SetReal */
    int has_min, has_max;
    double min, max; /* Real and Integer only */
} FmuVariableInfo;

#endif
