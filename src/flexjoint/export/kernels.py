"""The control-law kernels of the core (``cpp/kernels/fj_*.h``) as text, for the C
generator to embed verbatim: the generated code runs the very source the native blocks
compile (``docs/export.md``, "One law, one source").

A wheel carries the kernels in ``flexjoint/_kernels`` (installed by CMake beside
``_core``); a source checkout reads them from ``cpp/kernels``.
"""

from __future__ import annotations

import functools
from pathlib import Path

__all__ = ["KERNELS", "kernel_dir", "embedded"]

#: kernel -> the kernels it includes (each is embedded once, dependencies first)
KERNELS: dict[str, tuple[str, ...]] = {
    "fj_real": (),
    "fj_dss": ("fj_real",),
    "fj_motor_dob": ("fj_real", "fj_dss"),
    "fj_classic_dob": ("fj_real", "fj_dss"),
    "fj_sos": ("fj_real",),
    "fj_classic_dob_sos": ("fj_real", "fj_classic_dob", "fj_sos"),
    "fj_motor_pd": ("fj_real",),
    "fj_gravity_pd": ("fj_real",),
    "fj_inertia_reshaping": ("fj_real",),
    "fj_setpoint": ("fj_real",),
    "fj_motor_pid": ("fj_real", "fj_setpoint"),
    "fj_cascade_inner": ("fj_real", "fj_setpoint"),
    "fj_friction_observer": ("fj_real",),
    "fj_friction": ("fj_real",),
}


@functools.cache
def kernel_dir() -> Path:
    """The folder holding ``fj_real.h`` and the other kernels."""
    here = Path(__file__).resolve().parent
    for d in (here.parent / "_kernels", here.parents[2] / "cpp" / "kernels"):
        if (d / "fj_real.h").is_file():
            return d
    raise FileNotFoundError(2, "the control-law kernels are missing", str(here.parent / "_kernels"))


def _order(names: set[str] | frozenset[str]) -> list[str]:
    out: list[str] = []

    def add(k: str) -> None:
        for d in KERNELS[k]:
            add(d)
        if k not in out:
            out.append(k)

    for k in sorted(names):
        add(k)
    return out


def embedded(names: set[str] | frozenset[str]) -> str:
    """The text of the kernels ``names`` and their dependencies, verbatim, in include
    order (the embedding file defines ``FJ_EMBEDDED`` so that their ``#include`` lines of
    one another are skipped)."""
    d = kernel_dir()
    return "\n".join((d / f"{k}.h").read_text(encoding="utf-8") for k in _order(set(names)))
