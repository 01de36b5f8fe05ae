/* fj_friction.h: motor-side friction laws (Le-Tien & Albu-Schaeffer, Table II) and the
 * LuGre friction compensation of the Le-Tien blocks, one joint.  The core's friction
 * models (cpp/include/flexjoint/friction.hpp: the plant, the compensation, the binding)
 * and the generated C both run this code.
 *
 *   level      g(v, tau_s) = f_c + f_l |tau_s| + (f_s - f_c) exp(-(v/v_s)^2)
 *   static     tau_f = -(f_v v + g tanh(v / v_eps))  (Coulomb, Stribeck), -f_v v (viscous)
 *   LuGre      a = sigma0 |v| / max(g, 1e-12), dz/dt = v - a z,
 *              tau_f = -(sigma0 z + sigma1 dz/dt + f_v v)
 *   compensation (fj_lugre_comp_step): tau_f_hat of the tick, then z advanced exactly
 *              over Ts with v, tau_s held (z += v Ts when a Ts <= 1e-12).
 */
#ifndef FJ_FRICTION_H
#define FJ_FRICTION_H

#ifndef FJ_EMBEDDED
#include "fj_real.h"
#endif

/* kinds: as FrictionKind of the core */
#define FJ_FRICTION_NONE 0
#define FJ_FRICTION_VISCOUS 1
#define FJ_FRICTION_COULOMB 2
#define FJ_FRICTION_STRIBECK 3
#define FJ_FRICTION_LUGRE 4

typedef struct {
    int kind;        /* FJ_FRICTION_... */
    fj_real f_v;     /* viscous [Nm s/rad] */
    fj_real f_c;     /* Coulomb level [Nm] */
    fj_real f_s;     /* static level [Nm] */
    fj_real v_s;     /* Stribeck velocity [rad/s] */
    fj_real f_l;     /* load dependence [-] */
    fj_real sigma0;  /* bristle stiffness [Nm/rad] */
    fj_real sigma1;  /* bristle damping [Nm s/rad] */
    fj_real v_eps;   /* sgn smoothing of the static models [rad/s] */
} fj_friction;

FJ_INLINE fj_real fj_friction_level(fj_real f_c, fj_real f_s, fj_real v_s, fj_real f_l,
                                        fj_real v, fj_real ts)
{
    fj_real g = f_c + f_l * FJ_FABS(ts);
    if (f_s != f_c) {
        const fj_real r = v / v_s;
        const fj_real r2 = r * r;
        g += (f_s - f_c) * FJ_EXP(-r2);
    }
    return g;
}

/* The friction torque of the memoryless kinds (0 for none and LuGre). */
FJ_INLINE fj_real fj_friction_static(const fj_friction *p, fj_real v, fj_real ts)
{
    if (p->kind == FJ_FRICTION_VISCOUS) return -p->f_v * v;
    if (p->kind == FJ_FRICTION_COULOMB || p->kind == FJ_FRICTION_STRIBECK) {
        const fj_real s = FJ_TANH(v / p->v_eps);
        return -(p->f_v * v + fj_friction_level(p->f_c, p->f_s, p->v_s, p->f_l, v, ts) * s);
    }
    return FJ_C(0.0);
}

/* LuGre decay rate a = sigma0 |v| / g of dz/dt = v - a z, for the level g. */
FJ_INLINE fj_real fj_lugre_rate(fj_real sigma0, fj_real v, fj_real g)
{
    return sigma0 * FJ_FABS(v) / (g > FJ_C(1e-12) ? g : FJ_C(1e-12));
}

FJ_INLINE fj_real fj_lugre_torque(fj_real sigma0, fj_real sigma1, fj_real f_v, fj_real z,
                                      fj_real zdot, fj_real v)
{
    return -(sigma0 * z + sigma1 * zdot + f_v * v);
}

/* The LuGre compensation of one tick: tau_f_hat for the motor velocity v and the joint
 * torque ts; the bristle state z (LuGre kind only) advanced over Ts. */
FJ_INLINE fj_real fj_lugre_comp_step(const fj_friction *p, fj_real *z, fj_real Ts,
                                         fj_real v, fj_real ts)
{
    if (p->kind == FJ_FRICTION_LUGRE) {
        const fj_real g = fj_friction_level(p->f_c, p->f_s, p->v_s, p->f_l, v, ts);
        const fj_real a = fj_lugre_rate(p->sigma0, v, g);
        const fj_real zdot = v - a * *z;
        const fj_real fhat = fj_lugre_torque(p->sigma0, p->sigma1, p->f_v, *z, zdot, v);
        if (a * Ts > FJ_C(1e-12)) {
            const fj_real zss = v / a;
            *z = zss + (*z - zss) * FJ_EXP(-a * Ts);
        } else {
            *z += v * Ts;
        }
        return fhat;
    }
    return fj_friction_static(p, v, ts);
}

#endif /* FJ_FRICTION_H */
