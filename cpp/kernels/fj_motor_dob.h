/* fj_motor_dob.h: Kim & Chung's motor-side disturbance observer (IROS 2014, Fig. 3), the
 * arithmetic of one joint at one tick.  The native MotorDOB block (cpp/src/dob.cpp) and
 * the generated C (flexjoint export c) both run this code.
 *
 *   e_n   = theta_n - theta,  de = dtheta_n - dtheta
 *   tau_a = C0(z) e_n + c1 de                 (C(s) = c1 s + C0(s))
 *   tau_k = p / dtheta_n if p = de tau_s < 0 and |dtheta_n| >= eps, else 0  (eqs. 6-8;
 *           eps <= 0 disables it)
 *   u     = tau_c + tau_k + tau_a             (tau_c: the wrapped controller's command)
 *   nominal motor Bn ddtheta_n + Dn dtheta_n = tau_c + tau_k - tau_s, advanced over the
 *   tick by its exact zero-order-hold discretisation:
 *   theta_n += psi dtheta_n + gth w,  dtheta_n = phi dtheta_n + gw w,  w = tau_c + tau_k - tau_s.
 *
 * Parameters: fj_motor_dob (per joint; fj_motor_dob_configure computes the ZOH
 * coefficients from Bn, Dn and Ts) and the filter C0 (fj_dss).  State: fj_motor_dob_state
 * (the nominal motor) and C0's state array.  The nominal motor starts where the measured
 * one is (fj_motor_dob_start at the first tick).
 */
#ifndef FJ_MOTOR_DOB_H
#define FJ_MOTOR_DOB_H

#ifndef FJ_EMBEDDED
#include "fj_dss.h"
#include "fj_real.h"
#endif

typedef struct {
    fj_real c1;   /* derivative gain of C(s) = c1 s + C0(s) [Nm s/rad] */
    fj_real eps;  /* passivity-term threshold [rad/s] (<= 0: off) */
    fj_real phi;  /* nominal ZOH: e^{-a Ts}, a = Dn/Bn */
    fj_real psi;  /* nominal ZOH: (1 - phi)/a [s] */
    fj_real gw;   /* nominal ZOH: psi/Bn */
    fj_real gth;  /* nominal ZOH: (Ts - psi)/(a Bn) */
} fj_motor_dob;

typedef struct {
    fj_real th_n;   /* nominal motor angle theta_n [rad] */
    fj_real dth_n;  /* nominal motor velocity [rad/s] */
} fj_motor_dob_state;

/* What one tick computed (the native block logs it). */
typedef struct {
    fj_real u, e_n, tau_a, tau_k;
} fj_motor_dob_out;

/* The parameters for Bn > 0 [kg m^2], Dn >= 0 [Nm s/rad] at the period Ts [s]: exact ZOH
 * of B dw/dt = -D w + u, dth/dt = w (a series in x = a Ts below 1e-6: D -> 0). */
FJ_INLINE void fj_motor_dob_configure(fj_motor_dob *p, double Bn, double Dn, double c1,
                                          double eps, double Ts)
{
    const double B = Bn, a = Dn / Bn, x = a * Ts;
    double phi, psi, gth;
    if (x < 1e-6) {
        psi = Ts * (1.0 - x / 2.0 + x * x / 6.0);
        gth = Ts * Ts * (0.5 - x / 6.0 + x * x / 24.0) / B;
        phi = 1.0 - x + x * x / 2.0;
    } else {
        const double one_minus_phi = -expm1(-x);
        phi = 1.0 - one_minus_phi;
        psi = one_minus_phi / a;
        gth = (Ts - psi) / (a * B);
    }
    p->c1 = (fj_real)c1;
    p->eps = (fj_real)eps;
    p->phi = (fj_real)phi;
    p->psi = (fj_real)psi;
    p->gw = (fj_real)(psi / B);
    p->gth = (fj_real)gth;
}

FJ_INLINE void fj_motor_dob_reset(fj_motor_dob_state *s)
{
    s->th_n = FJ_C(0.0);
    s->dth_n = FJ_C(0.0);
}

/* The first tick: the nominal motor starts at the measured (theta, dtheta). */
FJ_INLINE void fj_motor_dob_start(fj_motor_dob_state *s, fj_real th, fj_real dth)
{
    s->th_n = th;
    s->dth_n = dth;
}

/* One tick: measured th, dth, ts (theta, dtheta, tau_s) and the wrapped command tau_c;
 * C0 with its state c0_x and scratch c0_tmp (C0->m values each). */
FJ_INLINE void fj_motor_dob_step(const fj_motor_dob *p, const fj_dss *C0, fj_real *c0_x,
                                     fj_real *c0_tmp, fj_motor_dob_state *s, fj_real th,
                                     fj_real dth, fj_real ts, fj_real tau_c,
                                     fj_motor_dob_out *o)
{
    const fj_real e_n = s->th_n - th;
    const fj_real de = s->dth_n - dth;
    const fj_real tau_a = fj_dss_step(C0, c0_x, c0_tmp, e_n) + p->c1 * de;
    fj_real tk = FJ_C(0.0), w, v;
    if (p->eps > FJ_C(0.0)) {
        const fj_real pw = de * ts;
        if (pw < FJ_C(0.0) && FJ_FABS(s->dth_n) >= p->eps) tk = pw / s->dth_n;
    }
    o->u = tau_c + tk + tau_a;
    o->e_n = e_n;
    o->tau_a = tau_a;
    o->tau_k = tk;
    w = tau_c + tk - ts;
    v = s->dth_n;
    s->th_n += p->psi * v + p->gth * w;
    s->dth_n = p->phi * v + p->gw * w;
}

#endif /* FJ_MOTOR_DOB_H */
