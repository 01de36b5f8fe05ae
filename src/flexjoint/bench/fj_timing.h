/* What the benchmarks' C programs (fjr1_loop.c; the harness of the generated code,
 * flexjoint.bench.export_bench) time with: a clock's reading in nanoseconds and the
 * order qsort sorts the times in.  Copied next to the program that includes it
 * (flexjoint.bench._common.write_c_sources).  The includer defines _POSIX_C_SOURCE
 * (199309L or later) before its first include, for clock_gettime. */
#ifndef FJ_TIMING_H
#define FJ_TIMING_H

#include <time.h>

/* the time on `clock` (CLOCK_MONOTONIC, CLOCK_THREAD_CPUTIME_ID, ...) [ns] */
static double fj_clock_ns(clockid_t clock)
{
    struct timespec t;
    clock_gettime(clock, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

/* ascending order of doubles, for qsort */
static int fj_cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

#endif
