/* fj_sos.h: a discrete SISO filter as a cascade of second-order sections, each in the
 * delta operator d = z - 1 (Middleton & Goodwin), transposed:
 *
 *              b0 + b1 d^-1 + b2 d^-2
 *     H(z) = --------------------------,   d^-1 = 1/(z - 1): an accumulator,
 *              1 + a1 d^-1 + a2 d^-2
 *
 *     y = b0 x + s0,   s0 <- s0 + (b1 x - a1 y + s1),   s1 <- s1 + (b2 x - a2 y)
 *
 * (section k's output is section k+1's input).  A section with poles p1, p2 has
 * a1 = (1 - p1) + (1 - p2) and a2 = (1 - p1)(1 - p2): for poles near z = 1 (a low-pass
 * Q-filter sampled fast) these are small numbers stored to full relative precision,
 * where the z^-1 coefficients -(p1 + p2) ~ -2 and p1 p2 ~ 1 lose them.  So a filter whose
 * poles coincide near z = 1 (a binomial Q62) keeps its accuracy in single precision in
 * this form; a dense state-space realisation of the same order does not (its poles move
 * with the sixth root of the rounding).
 *
 * Parameters (fj_sos) point to a constant array of n rows {b0, b1, b2, a1, a2} owned by
 * the caller; the state is the caller's array s[2 n].  The order of every sum is written
 * out here: the native core and the generated code give the same bits.
 */
#ifndef FJ_SOS_H
#define FJ_SOS_H

#ifndef FJ_EMBEDDED
#include "fj_real.h"
#endif

typedef struct {
  int n;            /* sections (>= 1) */
  const fj_real* c; /* n * 5: b0, b1, b2, a1, a2 per section (delta form) */
} fj_sos;

/* The state of a filter at rest. */
FJ_INLINE void fj_sos_reset(const fj_sos* f, fj_real* s) {
  int i;
  for (i = 0; i < 2 * f->n; ++i) s[i] = FJ_C(0.0);
}

/* The direct feedthrough: the product of the sections' b0, from the first. */
FJ_INLINE fj_real fj_sos_feedthrough(const fj_sos* f) {
  int k;
  fj_real g = FJ_C(1.0);
  for (k = 0; k < f->n; ++k) g = g * f->c[5 * k];
  return g;
}

/* The output for the input 0, the state unchanged (the output for an input u is this
 * plus fj_sos_feedthrough(f) u, up to rounding). */
FJ_INLINE fj_real fj_sos_free(const fj_sos* f, const fj_real* s) {
  int k;
  fj_real x = FJ_C(0.0);
  for (k = 0; k < f->n; ++k) x = f->c[5 * k] * x + s[2 * k];
  return x;
}

/* y[k] for the input u, then the state advanced. */
FJ_INLINE fj_real fj_sos_step(const fj_sos* f, fj_real* s, fj_real u) {
  int k;
  fj_real x = u;
  for (k = 0; k < f->n; ++k) {
    const fj_real* c = f->c + 5 * k;
    fj_real* st = s + 2 * k;
    const fj_real y = c[0] * x + st[0];
    st[0] = st[0] + (c[1] * x - c[3] * y + st[1]);
    st[1] = st[1] + (c[2] * x - c[4] * y);
    x = y;
  }
  return x;
}

#endif /* FJ_SOS_H */
