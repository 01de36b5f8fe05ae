/* fj_friction_observer.h: the motor-side friction observer (Le-Tien et al. 2010) of the
 * Le-Tien blocks, one joint.  The native FrictionObserver (cpp/src/friction_compensation.cpp)
 * and the generated C both run this code.  With the nominal motor Bn ddtheta + tau_s =
 * u + tau_f:
 *
 *   r = L (Bn dtheta - I)   (the estimate tau_f_hat, before the command of the tick),
 *   I += Ts (u - tau_s + r) (after it; dr/dt = L (tau_f - r)),
 *
 * I starting at Bn dtheta on the first tick.  State: I [Nm s].
 */
#ifndef FJ_FRICTION_OBSERVER_H
#define FJ_FRICTION_OBSERVER_H

#ifndef FJ_EMBEDDED
#include "fj_real.h"
#endif

typedef struct {
    fj_real Bn;  /* nominal motor inertia [kg m^2] */
    fj_real L;   /* observer bandwidth [rad/s] */
    fj_real Ts;  /* period [s] */
} fj_friction_observer;

FJ_INLINE void fj_friction_observer_start(const fj_friction_observer *p, fj_real *I,
                                              fj_real dth)
{
    *I = p->Bn * dth;
}

/* r = tau_f_hat of the tick. */
FJ_INLINE fj_real fj_friction_observer_estimate(const fj_friction_observer *p,
                                                    const fj_real *I, fj_real dth)
{
    return p->L * (p->Bn * dth - *I);
}

/* After the command u of the tick (tau_s measured, r the tick's estimate). */
FJ_INLINE void fj_friction_observer_applied(const fj_friction_observer *p, fj_real *I,
                                                fj_real u, fj_real ts, fj_real r)
{
    *I += p->Ts * (u - ts + r);
}

#endif /* FJ_FRICTION_OBSERVER_H */
