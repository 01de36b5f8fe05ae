/* fj_motor_pd.h: the motor-side PD / impedance law (Kim & Chung), one joint at one tick.
 * The native MotorPD block (cpp/src/motor_controllers.cpp) and the generated C both run
 * this code.
 *
 *   u = -K_C (theta - theta_d) - K_D (dtheta - dtheta_d)
 *
 * theta_d: the motor set-point of an outer block, else the link reference q_d (the
 * caller picks it); dtheta_d = 0 unless the set-point velocity is tracked.  No state.
 */
#ifndef FJ_MOTOR_PD_H
#define FJ_MOTOR_PD_H

#ifndef FJ_EMBEDDED
#include "fj_real.h"
#endif

typedef struct {
    fj_real Kc;  /* motor stiffness K_C [Nm/rad] */
    fj_real Kd;  /* motor damping K_D [Nm s/rad] */
} fj_motor_pd;

/* u of one joint; *e = theta - theta_d. */
FJ_INLINE fj_real fj_motor_pd_step(const fj_motor_pd *p, fj_real th, fj_real dth,
                                       fj_real th_d, fj_real dth_d, fj_real *e)
{
    const fj_real err = th - th_d;
    const fj_real de = dth - dth_d;
    *e = err;
    return -p->Kc * err - p->Kd * de;
}

#endif /* FJ_MOTOR_PD_H */
