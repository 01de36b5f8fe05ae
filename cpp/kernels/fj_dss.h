/* fj_dss.h: a discrete SISO filter in state-space form (the kernel of DiscreteSS):
 *
 *     y[k] = C x[k] + D u[k],   x[k+1] = A x[k] + B u[k],   A: m x m, row-major.
 *
 * Parameters (fj_dss) point to constant arrays owned by the caller; the state is the
 * caller's array x[m], and fj_dss_step needs a scratch array tmp[m] (no heap).  m = 0 is
 * a static gain y = D u.
 *
 * The order of the sums is fixed and written out here (the native core's results, and
 * the generated code's, depend on it bit for bit):
 *   - C x is the pairwise reduction of fj_dss_dot (two pairs of running sums, as the
 *     2-lane vectorised dot product the core used before the kernels);
 *   - each row of A x is summed from 0 in column order, then B u is added.
 */
#ifndef FJ_DSS_H
#define FJ_DSS_H

#ifndef FJ_EMBEDDED
#include "fj_real.h"
#endif

typedef struct {
    int m;             /* order (0: static gain) */
    const fj_real *A;  /* m * m, row-major */
    const fj_real *B;  /* m */
    const fj_real *C;  /* m */
    fj_real D;         /* direct feedthrough */
} fj_dss;

/* sum_k c[k] x[k] in a fixed order: for m < 4 left to right; else lanes (a, b) start at
 * terms 0 and 1, lanes (c, d) at 2 and 3, each lane adds every 4th term while 4 remain,
 * then a += c, b += d, then the next pair of terms if two remain, then a + b, then the
 * last odd term. */
FJ_INLINE fj_real fj_dss_dot(int m, const fj_real *c, const fj_real *x)
{
    int k;
    fj_real a, b, res;
    const int size = (m / 2) * 2, size2 = (m / 4) * 4;
    if (m == 0) return FJ_C(0.0);
    if (m == 1) return c[0] * x[0];
    a = c[0] * x[0];
    b = c[1] * x[1];
    if (size > 2) {
        fj_real cc = c[2] * x[2], dd = c[3] * x[3];
        for (k = 4; k < size2; k += 4) {
            a = a + c[k] * x[k];
            b = b + c[k + 1] * x[k + 1];
            cc = cc + c[k + 2] * x[k + 2];
            dd = dd + c[k + 3] * x[k + 3];
        }
        a = a + cc;
        b = b + dd;
        if (size > size2) {
            a = a + c[size2] * x[size2];
            b = b + c[size2 + 1] * x[size2 + 1];
        }
    }
    res = a + b;
    for (k = size; k < m; ++k) res = res + c[k] * x[k];
    return res;
}

/* y = C x + D u, the state unchanged. */
FJ_INLINE fj_real fj_dss_output(const fj_dss *f, const fj_real *x, fj_real u)
{
    return fj_dss_dot(f->m, f->C, x) + f->D * u;
}

/* The state of a filter at rest. */
FJ_INLINE void fj_dss_reset(const fj_dss *f, fj_real *x)
{
    int i;
    for (i = 0; i < f->m; ++i) x[i] = FJ_C(0.0);
}

/* y[k] = C x[k] + D u[k]; then x = A x + B u (tmp: m values of scratch). */
FJ_INLINE fj_real fj_dss_step(const fj_dss *f, fj_real *x, fj_real *tmp, fj_real u)
{
    int i, j;
    const int m = f->m;
    const fj_real y = fj_dss_output(f, x, u);
    for (i = 0; i < m; ++i) {
        fj_real t = FJ_C(0.0);
        for (j = 0; j < m; ++j) t = t + f->A[i * m + j] * x[j];
        tmp[i] = t;
    }
    for (i = 0; i < m; ++i) x[i] = tmp[i] + f->B[i] * u;
    return y;
}

#endif /* FJ_DSS_H */
