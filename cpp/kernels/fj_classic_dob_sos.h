/* fj_classic_dob_sos.h: the classic disturbance observer of Lee & Jung (fj_classic_dob.h)
 * with both filters as cascades of second-order sections (fj_sos.h), one joint at one
 * tick.  The law is the same, fj_classic_dob_law of fj_classic_dob.h,
 *
 *   d_hat[k] = (Pn^-1 Q)(z) y[k] - Q(z) u[k],   u[k] = v[k] - d_hat[k],
 *   u[k] = (v[k] - (Pn^-1 Q)(z) y[k] + Q_0[k]) / (1 - D_q),
 *
 * Q_0[k] the output of Q's cascade for the input 0 and D_q its direct feedthrough (the
 * product of its sections' b0; != 1).  The native ClassicDOB block with
 * realization "sos" (cpp/src/dob.cpp) and the generated C both run this code.
 *
 * Parameters: the two cascades (fj_sos).  State: their state arrays (2 per section).
 */
#ifndef FJ_CLASSIC_DOB_SOS_H
#define FJ_CLASSIC_DOB_SOS_H

#ifndef FJ_EMBEDDED
#include "fj_classic_dob.h"
#include "fj_real.h"
#include "fj_sos.h"
#endif

typedef struct {
  fj_sos pnq; /* (Pn^-1 Q)(z): y -> (Pn^-1 Q) y */
  fj_sos q;   /* Q(z): u -> Q u */
} fj_classic_dob_sos;

/* One tick: v the outer controller's command, y the measured position; the cascades'
 * states pnq_s, q_s.  Returns u; *d_hat the disturbance estimate. */
FJ_INLINE fj_real fj_classic_dob_sos_step(const fj_classic_dob_sos* p, fj_real* pnq_s, fj_real* q_s,
                                          fj_real v, fj_real y, fj_real* d_hat) {
  const fj_real py = fj_sos_step(&p->pnq, pnq_s, y);
  const fj_real q0 = fj_sos_free(&p->q, q_s);
  const fj_real u = fj_classic_dob_law(v, py, q0, fj_sos_feedthrough(&p->q), d_hat);
  (void)fj_sos_step(&p->q, q_s, u);
  return u;
}

#endif /* FJ_CLASSIC_DOB_SOS_H */
