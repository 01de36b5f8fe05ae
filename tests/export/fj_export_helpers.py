"""Shared helpers of the export tests: the tools (missing ones fail with what to install),
the shipped scenarios' variants, and a ctypes driver of the generated simulator adapter."""

from __future__ import annotations

import ctypes
import os
from pathlib import Path

import numpy as np
import pytest

from flexjoint.export import toolchain
from flexjoint.scenarios import list_scenarios, load

#: every shipped scenario variant: (scenario, variant)
SCENARIO_VARIANTS = [(name, var) for name, _ in list_scenarios() for var in load(name).variants]


def need(tool: str) -> str:
    """Path of a compiler or emulator.  A missing one fails the test with the package to
    install (scripts/setup.sh installs them all); a developer can turn that into a skip
    with FLEXJOINT_ALLOW_MISSING_TOOLS=1 (never in CI)."""
    try:
        return toolchain.find(tool)
    except toolchain.ToolMissing as e:
        if os.environ.get("FLEXJOINT_ALLOW_MISSING_TOOLS") == "1" and not os.environ.get("CI"):
            pytest.skip(str(e))
        pytest.fail(
            f"{e}; FLEXJOINT_ALLOW_MISSING_TOOLS=1 skips these tests on a developer machine",
            pytrace=False,
        )


def prefix_of(scenario: str, variant: str) -> str:
    return ("x_" + f"{scenario}_{variant}").replace("-", "_")[:40].rstrip("_")


class Adapter:
    """The generated ``P_sim_*`` functions of a shared object, called with ctypes."""

    def __init__(self, so: Path, prefix: str):
        self.lib = ctypes.CDLL(str(so))
        f = lambda name, res, args: self._fn(prefix + "_sim_" + name, res, args)  # noqa: E731
        vp, dp = ctypes.c_void_p, ctypes.POINTER(ctypes.c_double)
        self.state_size = f("state_size", ctypes.c_size_t, [])()
        self.n = f("n", ctypes.c_int, [])()
        self.period = f("period", ctypes.c_double, [])()
        self._init = f("init", None, [vp])
        self._reset = f("reset", None, [vp, dp])
        self._step = f("step", None, [vp, dp, dp])
        self.state = ctypes.create_string_buffer(self.state_size)

    def _fn(self, name, res, args):
        fn = getattr(self.lib, name)
        fn.restype, fn.argtypes = res, args
        return fn

    def replay(self, bus: np.ndarray) -> np.ndarray:
        """u of every tick of the recorded buses (rows), from init (then reset)."""
        dp = ctypes.POINTER(ctypes.c_double)
        bus = np.ascontiguousarray(bus, dtype=float)
        self._init(self.state)
        self._reset(self.state, bus[0].ctypes.data_as(dp))
        u = np.zeros(self.n)
        out = np.empty((bus.shape[0], self.n))
        up = u.ctypes.data_as(dp)
        for k in range(bus.shape[0]):
            self._step(self.state, bus[k].ctypes.data_as(dp), up)
            out[k] = u
        return out


def shared_object(c_file: Path, out_dir: Path) -> Path:
    """The generated source compiled with the strict warnings as a shared object."""
    need("gcc")
    so = out_dir / (c_file.stem + ".so")
    toolchain.compile_c("gcc", [c_file], so, ["-O2", "-shared", "-fPIC"])
    return so


def deviation(u: np.ndarray, ref: np.ndarray) -> float:
    """max_k |u - u_ref| / max(1, max_k |u_ref|), per joint, worst joint (the test
    programs' measure)."""
    peak = np.maximum(1.0, np.max(np.abs(ref), axis=0))
    return float(np.max(np.abs(u - ref) / peak))
