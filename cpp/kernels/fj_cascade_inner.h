/* fj_cascade_inner.h: Le-Tien's inner loop (eq. 10) and, with tracking = 0, the
 * set-point state feedback of Albu-Schaeffer & Hirzinger (controller 2), one joint at
 * one tick.  The native CascadeInner block (cpp/src/cascade.cpp) and the generated C both
 * run this code.
 *
 *   tracking:  u = J ddtheta_d + tau_d + K_P e + K_D de + K_T e_tau + K_S de_tau
 *   else:      u = tau_d + K_P e - K_D dtheta + K_T e_tau - K_S dtau_s
 *   then u += K_I xi, xi += Ts e (integrators), u -= tau_f_hat (has_friction);
 *   e = theta_d - theta, e_tau = tau_d - tau_s, de, de_tau their rates.
 *
 * The set-point from fj_setpoint_get.  State: xi (integrators only).
 */
#ifndef FJ_CASCADE_INNER_H
#define FJ_CASCADE_INNER_H

#ifndef FJ_EMBEDDED
#include "fj_real.h"
#include "fj_setpoint.h"
#endif

typedef struct {
    fj_real J;   /* motor inertia of J ddtheta_d [kg m^2] */
    fj_real KP;  /* [Nm/rad] */
    fj_real KI;  /* [Nm/(rad s)] */
    fj_real KD;  /* [Nm s/rad] */
    fj_real KT;  /* [-] */
    fj_real KS;  /* [s] */
    fj_real Ts;  /* period [s] */
    int tracking;
    int integrators;
} fj_cascade_inner;

/* u of one joint (th, dth, ts, dts: theta, dtheta, tau_s, dtau_s); *e = theta_d - theta,
 * *et = tau_d - tau_s. */
FJ_INLINE fj_real fj_cascade_inner_step(const fj_cascade_inner *p, fj_real *xi,
                                            const fj_setpoint *sp, fj_real th, fj_real dth,
                                            fj_real ts, fj_real dts, int has_friction,
                                            fj_real fhat, fj_real *e, fj_real *et)
{
    const fj_real err = sp->th - th;
    const fj_real ert = sp->td - ts;
    fj_real de, det, u;
    if (p->tracking) {
        de = sp->dth - dth;
        det = sp->dtd - dts;
        u = p->J * sp->ddth + sp->td;
    } else {
        de = -dth;
        det = -dts;
        u = sp->td;
    }
    u += p->KP * err + p->KD * de + p->KT * ert + p->KS * det;
    if (p->integrators) {
        u += p->KI * *xi;
        *xi += p->Ts * err;
    }
    if (has_friction) u -= fhat;
    *e = err;
    *et = ert;
    return u;
}

#endif /* FJ_CASCADE_INNER_H */
