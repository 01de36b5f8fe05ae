/* fj_inertia_reshaping.h: Kim & Chung's inertia reshaping (eq. 42) around a motor-level
 * controller's command tau_c, one joint at one tick.  The native InertiaReshaping block
 * and the generated C both run this code.
 *
 *   u = r tau_c + (1 - r) tau_s,   r = B / B_theta
 */
#ifndef FJ_INERTIA_RESHAPING_H
#define FJ_INERTIA_RESHAPING_H

#ifndef FJ_EMBEDDED
#include "fj_real.h"
#endif

typedef struct {
    fj_real r;  /* r = B / B_theta (> 0) */
} fj_inertia_reshaping;

FJ_INLINE fj_real fj_inertia_reshaping_step(const fj_inertia_reshaping *p, fj_real tau_c,
                                                fj_real ts)
{
    return p->r * tau_c + (FJ_C(1.0) - p->r) * ts;
}

#endif /* FJ_INERTIA_RESHAPING_H */
