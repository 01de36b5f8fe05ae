/* fj_real.h: the number type of flexjoint's control-law kernels (cpp/kernels).
 *
 * Every kernel computes in fj_real: double by default (the native core, and generated C
 * in double precision), float when FJ_REAL_FLOAT is defined before the first kernel is
 * included (generated C in single precision).  FJ_C(x) is a constant of that type and
 * FJ_FABS, FJ_EXP, FJ_TANH, FJ_SIN, FJ_COS the math functions of that type.
 *
 * The kernels are C99 and C++17, header-only (FJ_INLINE: static inline), include only
 * <math.h>, use no heap and no globals; the generated code embeds them verbatim
 * (docs/export.md).
 */
#ifndef FJ_REAL_H
#define FJ_REAL_H

#include <math.h>

/* A kernel function: static inline; marked unused for gcc and clang, which would warn
 * (-Wunused-function) about the functions a generated file embeds but does not call. */
#if defined(__GNUC__) || defined(__clang__)
#define FJ_INLINE static inline __attribute__((unused))
#else
#define FJ_INLINE static inline
#endif

#ifdef FJ_REAL_FLOAT
typedef float fj_real;
#define FJ_C(x) ((float)(x))
#define FJ_FABS fabsf
#define FJ_EXP expf
#define FJ_TANH tanhf
#define FJ_SIN sinf
#define FJ_COS cosf
#else
typedef double fj_real;
#define FJ_C(x) ((double)(x))
#define FJ_FABS fabs
#define FJ_EXP exp
#define FJ_TANH tanh
#define FJ_SIN sin
#define FJ_COS cos
#endif

#endif /* FJ_REAL_H */
