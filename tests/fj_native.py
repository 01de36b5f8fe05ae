"""A compiled controller that tells when its shared object is loaded: the tests of the
native opt-in (a compiled controller's library runs code as soon as it is loaded, so it
must be loaded only with --allow-native / allow_native=True).

:func:`marker_library` builds a one-joint motor PD behind the ``mk_sim_*`` interface of
:class:`flexjoint.sim.CompiledController` whose constructor
(``__attribute__((constructor))``, run by the dynamic loader before anything else)
appends a line to ``<library>.loaded``.  Each call builds a fresh copy at a new path, so
its constructor runs again even in a process that loaded another copy.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

PREFIX = "mk"
#: its own rate: mk_sim_period() = 0.002 s
RATE_HZ = 500.0

_C = r"""
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stddef.h>
#include <stdio.h>

/* Runs when the shared object is loaded: <this library's path>.loaded gets a line. */
__attribute__((constructor)) static void mk_mark_loaded(void) {
    Dl_info info;
    char path[4096];
    FILE *f;
    if (!dladdr((void *)&mk_mark_loaded, &info) || info.dli_fname == NULL) return;
    snprintf(path, sizeof path, "%s.loaded", info.dli_fname);
    f = fopen(path, "a");
    if (f != NULL) { fputs("constructor ran\n", f); fclose(f); }
}

typedef struct { double e; } mk_state_t;
size_t mk_sim_state_size(void) { return sizeof(mk_state_t); }
int mk_sim_n(void) { return 1; }
double mk_sim_period(void) { return 0.002; }
void mk_sim_init(void *s) { ((mk_state_t *)s)->e = 0.0; }
void mk_sim_reset(void *s, const double *bus) { (void)bus; ((mk_state_t *)s)->e = 0.0; }
void mk_sim_step(void *s, const double *bus, double *u) {
    /* bus: t, theta[1], dtheta[1], q, dq, tau_s, dtau_s, q_d, ... (docs/export.md) */
    ((mk_state_t *)s)->e = bus[1] - bus[7];
    u[0] = -50.0 * ((mk_state_t *)s)->e - 5.0 * bus[2];
}
"""


def marker_library(folder: Path, name: str = "libmk.so") -> Path:
    """Build the marker controller as ``folder/name``; its marker is :func:`marker`."""
    cc = shutil.which("gcc") or shutil.which("cc")
    assert cc, "a C compiler (gcc) is needed: scripts/setup.sh's machine has one"
    folder.mkdir(parents=True, exist_ok=True)
    src = folder / "mk.c"
    src.write_text(_C)
    so = folder / name
    subprocess.run(
        [cc, "-std=c99", "-O1", "-fPIC", "-shared", "-Wall", "-Werror", str(src), "-o", str(so)],
        check=True,
    )
    assert not marker(so).exists()
    return so


def marker(library: Path) -> Path:
    """The file the library's constructor writes when it is loaded."""
    return Path(f"{library}.loaded")
