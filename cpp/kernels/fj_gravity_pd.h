/* fj_gravity_pd.h: the motor PD with gravity compensation of Kim & Chung (eq. 43), one
 * joint at one tick.  The native GravityCompPD block and the generated C both run this
 * code; the gravity g(q_d) of the link model is the caller's (the core's link models,
 * the closed-form ones in the generated C).
 *
 *   theta_d = q_d + g(q_d) / K,   u = -K_C (theta - theta_d) - K_D dtheta + g(q_d)
 */
#ifndef FJ_GRAVITY_PD_H
#define FJ_GRAVITY_PD_H

#ifndef FJ_EMBEDDED
#include "fj_real.h"
#endif

typedef struct {
    fj_real Kc;  /* motor stiffness K_C [Nm/rad] */
    fj_real Kd;  /* motor damping K_D [Nm s/rad] */
    fj_real K;   /* joint stiffness [Nm/rad] (> 0) */
} fj_gravity_pd;

/* u of one joint for the reference q_d and its gravity g; *th_d the motor set-point,
 * *e = theta - theta_d. */
FJ_INLINE fj_real fj_gravity_pd_step(const fj_gravity_pd *p, fj_real th, fj_real dth,
                                         fj_real q_d, fj_real g, fj_real *th_d, fj_real *e)
{
    const fj_real thd = q_d + g / p->K;
    const fj_real err = th - thd;
    *th_d = thd;
    *e = err;
    return -p->Kc * err - p->Kd * dth + g;
}

#endif /* FJ_GRAVITY_PD_H */
