/*
 * Compares the plant's N_Vector operations (plant_src/vector_ops.c) with SUNDIALS' serial vector bit for bit:
 * every special case of the linear sum (coefficients 1, -1, 0, equal, opposite, other) with every aliasing of
 * its output, the fused and array operations against SUNDIALS' generic fallbacks (fused operations off), the
 * norms. Prints one line per mismatch and "checked N" at the end; exits 1 on a mismatch.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include "vector_ops.h"

#define LEN 37 /* not a multiple of the vector width: the loops' remainders run too */
#define MAXV 6

static long checked, failed;
static unsigned long long seed = 88172645463325252ull;

static double uniform(void) { /* xorshift: the same numbers on every machine */
    seed ^= seed << 13;
    seed ^= seed >> 7;
    seed ^= seed << 17;
    return (double)(seed >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

static void fill(N_Vector v) {
    int i;
    for (i = 0; i < LEN; i++) NV_Ith_S(v, i) = uniform() * (i % 3 == 0 ? 1e3 : 1.0);
}

static void same(const char *what, N_Vector ref, N_Vector ours) {
    checked++;
    if (memcmp(NV_DATA_S(ref), NV_DATA_S(ours), sizeof(double) * LEN) != 0) {
        failed++;
        printf("mismatch: %s\n", what);
    }
}

static void same_value(const char *what, double ref, double ours) {
    checked++;
    if (memcmp(&ref, &ours, sizeof ref) != 0) {
        failed++;
        printf("mismatch: %s (%.17g against %.17g)\n", what, ref, ours);
    }
}

/* a pair of vectors with equal contents: r (SUNDIALS' operations) and o (ours) */
typedef struct {
    N_Vector r, o;
} Pair;

static Pair pair(N_Vector sundials_template, N_Vector ours_template) {
    Pair p;
    p.r = N_VClone(sundials_template);
    p.o = N_VClone(ours_template);
    fill(p.r);
    memcpy(NV_DATA_S(p.o), NV_DATA_S(p.r), sizeof(double) * LEN);
    return p;
}

/* o's contents from r's */
static void sync(Pair *p) { memcpy(NV_DATA_S(p->o), NV_DATA_S(p->r), sizeof(double) * LEN); }

static void copy_pair(Pair *to, const Pair *from) {
    memcpy(NV_DATA_S(to->r), NV_DATA_S(from->r), sizeof(double) * LEN);
    sync(to);
}

int main(void) {
    static const double coefficients[] = {1.0, -1.0, 0.0, 0.5, -2.0, 3.7, -0.3};
    const int nc = (int)(sizeof coefficients / sizeof coefficients[0]);
    SUNContext ctx;
    N_Vector ts, to;
    Pair x, y, z, X[MAXV], Y[MAXV], Z[MAXV];
    char what[160];
    int ia, ib, alias, k, nvec;
    if (SUNContext_Create(NULL, &ctx) != 0) return 2;
    ts = N_VNew_Serial(LEN, ctx);
    to = N_VNew_Serial(LEN, ctx);
    vector_ops_install(to);
    x = pair(ts, to);
    y = pair(ts, to);
    z = pair(ts, to);
    for (k = 0; k < MAXV; k++) {
        X[k] = pair(ts, to);
        Y[k] = pair(ts, to);
        Z[k] = pair(ts, to);
    }

    /* linear sum: z separate, z = x, z = y */
    for (ia = 0; ia < nc; ia++)
        for (ib = 0; ib < nc + 1; ib++)
            for (alias = 0; alias < 3; alias++) {
                double a = coefficients[ia], b = ib < nc ? coefficients[ib] : a; /* ib = nc: b = a */
                Pair xs = pair(ts, to), ys = pair(ts, to), *out = alias == 1 ? &xs : alias == 2 ? &ys : &z;
                N_VLinearSum_Serial(a, xs.r, b, ys.r, out->r);
                N_VLinearSum(a, xs.o, b, ys.o, out->o);
                snprintf(what, sizeof what, "N_VLinearSum a = %g, b = %g, output %s", a, b,
                         alias == 1 ? "x" : alias == 2 ? "y" : "z");
                same(what, out->r, out->o);
                N_VDestroy(xs.r);
                N_VDestroy(xs.o);
                N_VDestroy(ys.r);
                N_VDestroy(ys.o);
            }
    /* b = -a */
    for (ia = 0; ia < nc; ia++) {
        double a = coefficients[ia];
        N_VLinearSum_Serial(a, x.r, -a, y.r, z.r);
        N_VLinearSum(a, x.o, -a, y.o, z.o);
        snprintf(what, sizeof what, "N_VLinearSum a = %g, b = %g", a, -a);
        same(what, z.r, z.o);
    }

    /* scale (also in place), constant */
    for (ia = 0; ia < nc; ia++) {
        double c = coefficients[ia];
        N_VScale_Serial(c, x.r, z.r);
        N_VScale(c, x.o, z.o);
        snprintf(what, sizeof what, "N_VScale c = %g", c);
        same(what, z.r, z.o);
        copy_pair(&z, &y);
        N_VScale_Serial(c, z.r, z.r);
        N_VScale(c, z.o, z.o);
        snprintf(what, sizeof what, "N_VScale c = %g in place", c);
        same(what, z.r, z.o);
        N_VConst_Serial(c, z.r);
        N_VConst(c, z.o);
        same("N_VConst", z.r, z.o);
    }

    /* norms, with weights of mixed sizes */
    for (k = 0; k < 20; k++) {
        fill(x.r);
        fill(y.r);
        sync(&x);
        sync(&y);
        same_value("N_VWrmsNorm", N_VWrmsNorm_Serial(x.r, y.r), N_VWrmsNorm(x.o, y.o));
        same_value("N_VMaxNorm", N_VMaxNorm_Serial(x.r), N_VMaxNorm(x.o));
    }

    /* fused and array operations against SUNDIALS' fallbacks (the serial vector's fused operations are off) */
    for (nvec = 1; nvec <= MAXV; nvec++)
        for (ia = 0; ia < nc; ia++) {
            double c[MAXV];
            N_Vector Xr[MAXV], Xo[MAXV], Yr[MAXV], Yo[MAXV], Zr[MAXV], Zo[MAXV];
            for (k = 0; k < nvec; k++) {
                c[k] = k == 0 ? coefficients[ia] : coefficients[(ia + 3 * k) % nc];
                sync(&X[k]);
                sync(&Y[k]);
                Xr[k] = X[k].r, Xo[k] = X[k].o, Yr[k] = Y[k].r, Yo[k] = Y[k].o, Zr[k] = Z[k].r, Zo[k] = Z[k].o;
            }
            N_VLinearCombination(nvec, c, Xr, z.r);
            N_VLinearCombination(nvec, c, Xo, z.o);
            snprintf(what, sizeof what, "N_VLinearCombination of %d, c0 = %g", nvec, c[0]);
            same(what, z.r, z.o);
            N_VLinearCombination(nvec, c, Xr, Xr[0]); /* into X[0] */
            N_VLinearCombination(nvec, c, Xo, Xo[0]);
            snprintf(what, sizeof what, "N_VLinearCombination of %d into X[0], c0 = %g", nvec, c[0]);
            same(what, X[0].r, X[0].o);
            N_VScaleAddMulti(nvec, c, x.r, Yr, Zr);
            N_VScaleAddMulti(nvec, c, x.o, Yo, Zo);
            for (k = 0; k < nvec; k++) {
                snprintf(what, sizeof what, "N_VScaleAddMulti of %d, vector %d", nvec, k);
                same(what, Z[k].r, Z[k].o);
            }
            N_VScaleAddMulti(nvec, c, x.r, Yr, Yr); /* in place */
            N_VScaleAddMulti(nvec, c, x.o, Yo, Yo);
            for (k = 0; k < nvec; k++) {
                snprintf(what, sizeof what, "N_VScaleAddMulti of %d in place, vector %d", nvec, k);
                same(what, Y[k].r, Y[k].o);
            }
            N_VScaleVectorArray(nvec, c, Xr, Zr);
            N_VScaleVectorArray(nvec, c, Xo, Zo);
            for (k = 0; k < nvec; k++) {
                snprintf(what, sizeof what, "N_VScaleVectorArray of %d, vector %d", nvec, k);
                same(what, Z[k].r, Z[k].o);
            }
            N_VScaleVectorArray(nvec, c, Xr, Xr);
            N_VScaleVectorArray(nvec, c, Xo, Xo);
            for (k = 0; k < nvec; k++) {
                snprintf(what, sizeof what, "N_VScaleVectorArray of %d in place, vector %d", nvec, k);
                same(what, X[k].r, X[k].o);
            }
        }
    printf("checked %ld\n", checked);
    return failed ? 1 : 0;
}
