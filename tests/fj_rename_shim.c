/* LD_PRELOAD shim around rename(2), renameat(2) and renameat2(2) for the crash tests
 * of flexjoint's output folders (tests/test_io_kill.py).
 *
 * Only calls whose old or new path contains $FJ_SHIM_MATCH are counted.  After
 * fj_shim_arm(n, after) the n-th counted call kills the process with SIGKILL, before
 * performing the rename (after = 0) or right after it (after = 1); n = 0 never kills.
 * fj_shim_count() is the number of counted calls since the last fj_shim_arm().
 * With $FJ_SHIM_NO_RENAMEAT2 set, renameat2 fails with ENOSYS (a system without it).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static long counted;
static long kill_at;
static int kill_after;

void fj_shim_arm(long n, int after)
{
    counted = 0;
    kill_at = n;
    kill_after = after;
}

long fj_shim_count(void) { return counted; }

/* 1 when this call is the one to kill after, 0 otherwise; kills now if "before". */
static int enter(const char *a, const char *b)
{
    const char *m = getenv("FJ_SHIM_MATCH");
    if (m == NULL || *m == '\0')
        return 0;
    if (!((a != NULL && strstr(a, m) != NULL) || (b != NULL && strstr(b, m) != NULL)))
        return 0;
    counted += 1;
    if (kill_at == 0 || counted != kill_at)
        return 0;
    if (!kill_after)
        kill(getpid(), SIGKILL);
    return 1;
}

int rename(const char *a, const char *b)
{
    int (*real)(const char *, const char *) =
        (int (*)(const char *, const char *))dlsym(RTLD_NEXT, "rename");
    int k = enter(a, b);
    int r = real(a, b);
    if (k)
        kill(getpid(), SIGKILL);
    return r;
}

int renameat(int fa, const char *a, int fb, const char *b)
{
    int (*real)(int, const char *, int, const char *) =
        (int (*)(int, const char *, int, const char *))dlsym(RTLD_NEXT, "renameat");
    int k = enter(a, b);
    int r = real(fa, a, fb, b);
    if (k)
        kill(getpid(), SIGKILL);
    return r;
}

int renameat2(int fa, const char *a, int fb, const char *b, unsigned int flags)
{
    int (*real)(int, const char *, int, const char *, unsigned int) =
        (int (*)(int, const char *, int, const char *, unsigned int))dlsym(RTLD_NEXT,
                                                                           "renameat2");
    if (getenv("FJ_SHIM_NO_RENAMEAT2") != NULL || real == NULL) {
        errno = ENOSYS;
        return -1;
    }
    int k = enter(a, b);
    int r = real(fa, a, fb, b, flags);
    if (k)
        kill(getpid(), SIGKILL);
    return r;
}
