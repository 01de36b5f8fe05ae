/* The 1-DOF testbed of flexjoint.bench.fjr1 as one hand-written C loop: the reference
 * the engine's one-at-a-time step is timed against (key engine_over_c_loop,
 * docs/performance.md).
 *
 * The same equations in the same arithmetic order as the engine (cpp/src/plant.cpp
 * step_rk4 and rhs_split, cpp/include/flexjoint/friction.hpp on the hot path,
 * cpp/src/signal.cpp for the load pulses, cpp/src/motor_controllers.cpp MotorPD with ideal
 * sensors), so that the final state is bit for bit the engine's: exponential RK4 of the
 * flexible joint with LuGre friction, the motor PD held over its period, the external
 * link torque at the start, middle and end of each step.  No log, no divergence check,
 * no bus: only the arithmetic.
 *
 * Usage: fjr1_loop STEPS PERIOD REPEATS h J B K D f_c f_s v_s f_l sigma0 sigma1 f_v Kc Kd
 *                  NPULSES {a t0 t1 ramp}...
 * (numbers as C99 hexadecimal floats, e.g. Python's float.hex(), or decimal).  Prints the
 * final q dq theta dtheta z as hexadecimal floats, then the smallest and the median CPU
 * time per step [ns] over REPEATS runs (CLOCK_THREAD_CPUTIME_ID).
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "fj_timing.h"

#define MAX_PULSES 8

/* With -DFJ_COUNT_FLOPS the loop tallies its floating-point operations as written (each
 * +, -, * and / of a double; not comparisons, fabs or negation) and its libm calls, and
 * prints the averages per step (docs/performance.md, "the physical limit"). */
#ifdef FJ_COUNT_FLOPS
static double n_flops, n_exp, n_expm1;
#define FLOPS(k) (n_flops += (k))
#define CALL_EXP() (n_exp += 1)
#define CALL_EXPM1() (n_expm1 += 1)
#else
#define FLOPS(k) ((void)0)
#define CALL_EXP() ((void)0)
#define CALL_EXPM1() ((void)0)
#endif

/* everything in one loop body: the helpers below are inlined */
#if defined(__GNUC__)
#define INLINE __inline__ __attribute__((always_inline))
#else
#define INLINE
#endif

typedef struct {
    double a, t0, t1, ramp;
} pulse_t;

typedef struct {
    double h, inv_J, inv_B, K, D;
    double f_c, f_s, f_l, sigma0, sigma1, f_v, inv_vs, r2_max;
    double Kc, Kd;
    int npulses;
    pulse_t pulses[MAX_PULSES];
} model_t;

/* 1/k! and the Taylor-term limits of the phi functions (cpp/src/plant.cpp) */
static const double inv_fact[19] = {
    1.0, 1.0, 1.0 / 2, 1.0 / 6, 1.0 / 24, 1.0 / 120, 1.0 / 720, 1.0 / 5040, 1.0 / 40320,
    1.0 / 362880, 1.0 / 3628800, 1.0 / 39916800, 1.0 / 479001600, 1.0 / 6227020800.0,
    1.0 / 87178291200.0, 1.0 / 1307674368000.0, 1.0 / 20922789888000.0,
    1.0 / 355687428096000.0, 1.0 / 6402373705728000.0};
static const double term_limit[17] = {
    0.0,     1e-17,   5.47e-9, 4.93e-6, 1.56e-4, 1.29e-3, 5.41e-3, 1.53e-2, 3.40e-2,
    6.40e-2, 1.07e-1, 1.64e-1, 2.36e-1, 3.24e-1, 4.26e-1, 5.42e-1, 6.73e-1};

/* the external link torque: a sum of ramped pulses */
static INLINE double load(const model_t *m, double t)
{
    double y = 0.0;
    int i;
    for (i = 0; i < m->npulses; ++i) {
        const pulse_t *s = &m->pulses[i];
        const double r = s->ramp;
        if (r <= 0.0) {
            if (t >= s->t0 && t < s->t1) y += s->a, FLOPS(1);
            continue;
        }
        FLOPS(1); /* t1 + r */
        if (t < s->t0 || t >= s->t1 + r) continue;
        FLOPS(1); /* t0 + r */
        if (t < s->t0 + r)
            y += s->a * (t - s->t0) / r, FLOPS(4);
        else if (t < s->t1)
            y += s->a, FLOPS(1);
        else
            y += s->a * (1.0 - (t - s->t1) / r), FLOPS(5);
    }
    return y;
}

/* LuGre bristle rate a = sigma0 |v| / g(v, tau_s) */
static INLINE double rate(const model_t *m, double v, double tau_s)
{
    double g = m->f_c + m->f_l * fabs(tau_s);
    FLOPS(2);
    if (m->f_s != m->f_c) {
        const double r = v * m->inv_vs;
        const double r2 = r * r;
        FLOPS(2);
        if (r2 < m->r2_max) g += (m->f_s - m->f_c) * exp(-r2), FLOPS(3), CALL_EXP();
    }
    FLOPS(2);
    return m->sigma0 * fabs(v) / (g > 1e-12 ? g : 1e-12);
}

/* right-hand side with the frozen bristle rate a0 taken out of dz */
static INLINE void rhs(const model_t *m, const double *x, double tau_m, double ext_l, double a0,
                const double *a_known, double *dx)
{
    const double q = x[0], dq = x[1], th = x[2], v = x[3], z = x[4];
    const double tau_s = m->K * (th - q) + m->D * (v - dq);
    const double a = a_known ? *a_known : rate(m, v, tau_s);
    const double zdot = v - a * z;
    const double tau_f = -(m->sigma0 * z + m->sigma1 * zdot + m->f_v * v);
    const double ext_m = 0.0;
    dx[2] = v;
    dx[3] = (tau_m + tau_f - tau_s + ext_m) * m->inv_B;
    dx[4] = v - (a - a0) * z;
    dx[0] = dq;
    dx[1] = (tau_s + ext_l) * m->inv_J;
    FLOPS(5 + 2 + 5 + 4 + 3 + 2); /* tau_s, zdot, tau_f, ddtheta, dz, ddq */
}

/* one exponential RK4 (ETDRK4) step of h with the motor torque held */
static INLINE void step(const model_t *m, double *x, double tau_m, double l0, double l1, double l2)
{
    const double h = m->h, hh = 0.5 * h, h6 = h / 6.0;
    double k1[5], k2[5], k3[5], k4[5], xs[5];
    double a0, eh = 1.0, ef = 1.0, p1h = 1.0, b1, b2, b4, za;
    int j;
    {
        const double v = x[3];
        const double tau_s = m->K * (x[2] - x[0]) + m->D * (v - x[1]);
        FLOPS(2 + 5); /* hh, h6, tau_s */
        a0 = rate(m, v, tau_s);
    }
    if (a0 == 0.0) {
        b1 = 1.0 - 3.0 * 0.5 + 4.0 * inv_fact[3];
        b2 = 2.0 * 0.5 - 4.0 * inv_fact[3];
        b4 = 4.0 * inv_fact[3] - 0.5;
    } else {
        const double c = -a0 * h, ac = fabs(c);
        double p1, p2, p3, em1h, em1;
        if (ac < 0.5) {
            int mt = 1, i;
            double s1, s2, s3, s;
            const double ch = 0.5 * c;
            while (mt < 16 && !(ac < term_limit[mt])) ++mt;
            s1 = inv_fact[mt];
            s2 = inv_fact[mt + 1];
            s3 = inv_fact[mt + 2];
            for (i = mt - 2; i >= 0; --i) {
                s1 = s1 * c + inv_fact[i + 1];
                s2 = s2 * c + inv_fact[i + 2];
                s3 = s3 * c + inv_fact[i + 3];
            }
            p1 = s1;
            p2 = s2;
            p3 = s3;
            s = inv_fact[mt];
            for (i = mt - 2; i >= 0; --i) s = s * ch + inv_fact[i + 1];
            p1h = s;
            em1h = ch * s;
            em1 = em1h * (2.0 + em1h);
            FLOPS(1 + 1 + 8 * (mt - 1) + 1 + 2); /* c, ch, 4 Horner series, em1h, em1 */
        } else {
            em1h = expm1(0.5 * c);
            em1 = em1h * (2.0 + em1h);
            p1 = em1 / c;
            p2 = (em1 - c) / (c * c);
            p3 = (em1 - c - 0.5 * c * c) / (c * c * c);
            p1h = em1h / (0.5 * c);
            FLOPS(1 + 1 + 2 + 1 + 3 + 7 + 2); /* c, c/2, em1, p1, p2, p3, p1h */
            CALL_EXPM1();
        }
        eh = 1.0 + em1h;
        ef = 1.0 + em1;
        b1 = p1 - 3.0 * p2 + 4.0 * p3;
        b2 = 2.0 * p2 - 4.0 * p3;
        b4 = 4.0 * p3 - p2;
        FLOPS(2 + 4 + 3 + 2); /* eh, ef, b1, b2, b4 */
    }
    rhs(m, x, tau_m, l0, a0, &a0, k1);
    for (j = 0; j < 4; ++j) xs[j] = x[j] + hh * k1[j];
    za = eh * x[4] + hh * p1h * k1[4];
    xs[4] = za;
    rhs(m, xs, tau_m, l1, a0, NULL, k2);
    for (j = 0; j < 4; ++j) xs[j] = x[j] + hh * k2[j];
    xs[4] = eh * x[4] + hh * p1h * k2[4];
    rhs(m, xs, tau_m, l1, a0, NULL, k3);
    for (j = 0; j < 4; ++j) xs[j] = x[j] + h * k3[j];
    xs[4] = eh * za + hh * p1h * (2.0 * k3[4] - k1[4]);
    rhs(m, xs, tau_m, l2, a0, NULL, k4);
    for (j = 0; j < 4; ++j) x[j] += h6 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    x[4] = ef * x[4] + h * (b1 * k1[4] + b2 * (k2[4] + k3[4]) + b4 * k4[4]);
    FLOPS(12 + 12 + 14 + 4 * 7 + 9); /* stage states 2, 3, 4 and the update */
}

/* the whole run from rest: the motor PD (q_d = 0) every `period` steps */
static void run(const model_t *m, long steps, long period, double *x)
{
    long k, next_tick = 0;
    double u = 0.0;
    const double h = m->h;
    x[0] = x[1] = x[2] = x[3] = x[4] = 0.0;
    for (k = 0; k < steps; ++k) {
        const double t = (double)k * h;
        if (k == next_tick) {
            const double e = x[2] - 0.0, de = x[3] - 0.0;
            next_tick += period;
            u = (-m->Kc * e - m->Kd * de) + 0.0;
            FLOPS(6);
        }
        FLOPS(1 + 2 + 2); /* t, t + h/2, t + h (1 - 1e-9) */
        step(m, x, u, load(m, t), load(m, t + 0.5 * h), load(m, t + h * (1.0 - 1e-9)));
    }
}

int main(int argc, char **argv)
{
    model_t m;
    long steps, period, reps, r;
    double x[5], *t, v_s, dfs;
    int i, np;
    if (argc < 19) return 2;
    steps = atol(argv[1]);
    period = atol(argv[2]);
    reps = atol(argv[3]);
    m.h = strtod(argv[4], NULL);
    m.inv_J = 1.0 / strtod(argv[5], NULL);
    m.inv_B = 1.0 / strtod(argv[6], NULL);
    m.K = strtod(argv[7], NULL);
    m.D = strtod(argv[8], NULL);
    m.f_c = strtod(argv[9], NULL);
    m.f_s = strtod(argv[10], NULL);
    v_s = strtod(argv[11], NULL);
    m.f_l = strtod(argv[12], NULL);
    m.sigma0 = strtod(argv[13], NULL);
    m.sigma1 = strtod(argv[14], NULL);
    m.f_v = strtod(argv[15], NULL);
    m.Kc = strtod(argv[16], NULL);
    m.Kd = strtod(argv[17], NULL);
    np = atoi(argv[18]);
    if (steps < 1 || period < 1 || reps < 1 || np < 0 || np > MAX_PULSES || argc != 19 + 4 * np)
        return 2;
    m.npulses = np;
    for (i = 0; i < np; ++i) {
        m.pulses[i].a = strtod(argv[19 + 4 * i], NULL);
        m.pulses[i].t0 = strtod(argv[20 + 4 * i], NULL);
        m.pulses[i].t1 = strtod(argv[21 + 4 * i], NULL);
        m.pulses[i].ramp = strtod(argv[22 + 4 * i], NULL);
    }
    /* the level constants of the hot path (friction_level_cache) */
    m.inv_vs = 1.0 / v_s;
    dfs = fabs(m.f_s - m.f_c);
    m.r2_max = HUGE_VAL;
    if (m.f_c > 0.0 && dfs > 0.0) {
        m.r2_max = 60.0 * log(2.0) + log(dfs / m.f_c);
        if (m.r2_max < 0.0) m.r2_max = 0.0;
    }
    t = malloc((size_t)reps * sizeof *t);
    if (!t) return 2;
    run(&m, steps, period, x); /* warm-up */
    for (r = 0; r < reps; ++r) {
        const double t0 = fj_clock_ns(CLOCK_THREAD_CPUTIME_ID);
        run(&m, steps, period, x);
        t[r] = (fj_clock_ns(CLOCK_THREAD_CPUTIME_ID) - t0) / (double)steps;
    }
    qsort(t, (size_t)reps, sizeof *t, fj_cmp_double);
    printf("%a %a %a %a %a\n%.6g %.6g\n", x[0], x[1], x[2], x[3], x[4], t[0], t[reps / 2]);
#ifdef FJ_COUNT_FLOPS
    {
        const double n = (double)steps * (double)(reps + 1);
        printf("flops %.6g exp %.6g expm1 %.6g (per step)\n", n_flops / n, n_exp / n, n_expm1 / n);
    }
#endif
    free(t);
    return 0;
}
