/* fj_classic_dob.h: the classic disturbance observer of Lee & Jung (one-wheel robot,
 * Fig. 7) around an outer controller, one joint at one tick.  The native ClassicDOB
 * block (cpp/src/dob.cpp) and the generated C both run this code.
 *
 *   d_hat[k] = (Pn^-1 Q)(z) y[k] - Q(z) u[k],   u[k] = v[k] - d_hat[k]
 *
 * with the algebraic loop through the direct feedthrough D_q of Q(z) solved exactly:
 *   u[k] = (v[k] - (Pn^-1 Q)(z) y[k] + C_q x_q[k]) / (1 - D_q).
 *
 * Parameters: the two filters (fj_dss; D_q is Q's D, != 1).  State: their state arrays.
 */
#ifndef FJ_CLASSIC_DOB_H
#define FJ_CLASSIC_DOB_H

#ifndef FJ_EMBEDDED
#include "fj_dss.h"
#include "fj_real.h"
#endif

typedef struct {
    fj_dss pnq;  /* (Pn^-1 Q)(z): y -> (Pn^-1 Q) y */
    fj_dss q;    /* Q(z): u -> Q u */
} fj_classic_dob;

/* The law, whatever realises the filters: py = (Pn^-1 Q)(z) y[k], q0 = Q's output for
 * the input 0 (its state's part), dq = Q's direct feedthrough.  Returns u[k]; *d_hat
 * the disturbance estimate. */
FJ_INLINE fj_real fj_classic_dob_law(fj_real v, fj_real py, fj_real q0, fj_real dq,
                                     fj_real *d_hat)
{
    const fj_real u = (v - py + q0) / (FJ_C(1.0) - dq);
    *d_hat = py - (q0 + dq * u);
    return u;
}

/* One tick: v the outer controller's command, y the measured position; the filters'
 * states pnq_x, q_x and a scratch tmp (max order values).  Returns u; *d_hat the
 * disturbance estimate. */
FJ_INLINE fj_real fj_classic_dob_step(const fj_classic_dob *p, fj_real *pnq_x,
                                          fj_real *q_x, fj_real *tmp, fj_real v, fj_real y,
                                          fj_real *d_hat)
{
    const fj_real py = fj_dss_step(&p->pnq, pnq_x, tmp, y);
    const fj_real qx = fj_dss_output(&p->q, q_x, FJ_C(0.0)); /* C_q x_q[k] */
    const fj_real u = fj_classic_dob_law(v, py, qx, p->q.D, d_hat);
    (void)fj_dss_step(&p->q, q_x, tmp, u);
    return u;
}

#endif /* FJ_CLASSIC_DOB_H */
