/* fj_setpoint.h: the motor-level set-point an inner loop follows (Le-Tien), one joint
 * at one tick: the outer loop's set-point, extrapolated to first order over the time dt
 * since the outer loop's last tick, or the link reference when no outer loop writes one.
 * The native SetpointSource (cpp/src/block.cpp) and the generated C both run this code.
 */
#ifndef FJ_SETPOINT_H
#define FJ_SETPOINT_H

#ifndef FJ_EMBEDDED
#include "fj_real.h"
#endif

typedef struct {
    fj_real th, dth, ddth; /* theta_d, dtheta_d, ddtheta_d */
    fj_real td, dtd;       /* tau_d, dtau_d */
} fj_setpoint;

/* outer != 0: th = theta_d + dtheta_d dt, dth = dtheta_d + ddtheta_d dt,
 * ddth = ddtheta_d, td = tau_d + dtau_d dt, dtd = dtau_d; else the reference q_d, dq_d,
 * ddq_d and no torque set-point. */
FJ_INLINE void fj_setpoint_get(fj_setpoint *sp, int outer, fj_real dt, fj_real theta_d,
                                   fj_real dtheta_d, fj_real ddtheta_d, fj_real tau_d,
                                   fj_real dtau_d, fj_real q_d, fj_real dq_d, fj_real ddq_d)
{
    if (!outer) {
        sp->th = q_d;
        sp->dth = dq_d;
        sp->ddth = ddq_d;
        sp->td = FJ_C(0.0);
        sp->dtd = FJ_C(0.0);
        return;
    }
    sp->th = theta_d + dtheta_d * dt;
    sp->dth = dtheta_d + ddtheta_d * dt;
    sp->ddth = ddtheta_d;
    sp->td = tau_d + dtau_d * dt;
    sp->dtd = dtau_d;
}

#endif /* FJ_SETPOINT_H */
