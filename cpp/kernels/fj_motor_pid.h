/* fj_motor_pid.h: Le-Tien's controller 1, PID on the motor position, one joint at one
 * tick.  The native MotorPID block (cpp/src/motor_controllers.cpp) and the generated C
 * both run this code.
 *
 *   u = tau_ff + K_P e + K_D de + K_I xi - tau_f_hat,  e = theta_d - theta,
 *   de = dtheta_d - dtheta,  xi += Ts e (forward Euler: u_k uses the integral up to t_k)
 *
 * tau_ff = tau_d of the outer loop when ff; the set-point from fj_setpoint_get; the
 * friction estimate tau_f_hat is subtracted when has_friction.  State: xi.
 */
#ifndef FJ_MOTOR_PID_H
#define FJ_MOTOR_PID_H

#ifndef FJ_EMBEDDED
#include "fj_real.h"
#include "fj_setpoint.h"
#endif

typedef struct {
    fj_real KP;  /* [Nm/rad] */
    fj_real KI;  /* [Nm/(rad s)] */
    fj_real KD;  /* [Nm s/rad] */
    fj_real Ts;  /* period [s] */
    int ff;      /* torque feed-forward tau_d */
} fj_motor_pid;

/* u of one joint; *e = theta_d - theta. */
FJ_INLINE fj_real fj_motor_pid_step(const fj_motor_pid *p, fj_real *xi,
                                        const fj_setpoint *sp, fj_real th, fj_real dth,
                                        int has_friction, fj_real fhat, fj_real *e)
{
    const fj_real err = sp->th - th;
    const fj_real de = sp->dth - dth;
    fj_real u = (p->ff ? sp->td : FJ_C(0.0)) + p->KP * err + p->KD * de + p->KI * *xi;
    *xi += p->Ts * err;
    if (has_friction) u -= fhat;
    *e = err;
    return u;
}

#endif /* FJ_MOTOR_PID_H */
