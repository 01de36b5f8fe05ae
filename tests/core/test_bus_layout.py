"""The flat bus of a compiled controller has one definition, in the core: the layout the
core publishes (``_core.bus_layout``) is the one it packs, and the Python side
(``flexjoint.export.vectors``) and the generated adapter read it from there."""

from __future__ import annotations

import ctypes
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from flexjoint import _core
from flexjoint.export import vectors
from flexjoint.models import Constant, Drive, FlexibleJointRobot, InertiaLinks
from flexjoint.sim import CompiledController, simulate

#: a two-joint controller that keeps a copy of the bus of its first tick and commands 0
_SPY_C = r"""
#include <stddef.h>
#include <string.h>
static double spy_bus[64];
static int spy_len = 0;
typedef struct { int dummy; } spy_state_t;
size_t spy_sim_state_size(void) { return sizeof(spy_state_t); }
int spy_sim_n(void) { return 2; }
double spy_sim_period(void) { return 0.001; }
void spy_sim_init(void *s) { (void)s; }
void spy_sim_reset(void *s, const double *bus) { (void)s; (void)bus; spy_len = 0; }
void spy_sim_step(void *s, const double *bus, double *u) {
    (void)s;
    if (spy_len == 0) { spy_len = SPY_SIZE; memcpy(spy_bus, bus, sizeof(double) * SPY_SIZE); }
    u[0] = u[1] = 0.0;
}
int spy_copy(double *out) { memcpy(out, spy_bus, sizeof(double) * spy_len); return spy_len; }
"""


def test_the_published_layout():
    for n in (1, 2, 7):
        lay = _core.bus_layout(n)
        fields = [k for k in lay if k not in ("t", "has_setpoint", "size")]
        assert len(fields) == 14 and lay["t"] == 0
        assert [lay[f] for f in fields] == [1 + k * n for k in range(14)]
        assert lay["has_setpoint"] == 1 + 14 * n and lay["size"] == 2 + 14 * n
        assert lay["size"] == _core.CompiledBlock.bus_size(n)
        # the Python side reads the same
        assert vectors.BUS_FIELDS == tuple(fields)
        assert vectors.bus_size(n) == lay["size"]
        assert vectors.bus_index("dtau_d", n - 1, n) == lay["dtau_d"] + n - 1
        assert vectors.bus_index("has_setpoint", 0, n) == lay["has_setpoint"]
        for f in fields + ["has_setpoint"]:
            a, b = vectors.bus_offset(f)
            assert a + b * n == lay[f]
    with pytest.raises(ValueError, match="n must be >= 1"):
        _core.bus_layout(0)
    with pytest.raises(ValueError, match="bus field: got 'u'"):
        vectors.bus_index("u", 0, 1)


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_the_core_packs_the_layout_it_publishes(tmp_path: Path):
    n = 2
    lay = _core.bus_layout(n)
    src = tmp_path / "spy.c"
    src.write_text(_SPY_C)
    so = tmp_path / "libspy.so"
    subprocess.run(
        ["gcc", "-std=c99", "-fPIC", "-shared", f"-DSPY_SIZE={lay['size']}", str(src), "-o", so],
        check=True,
    )
    robot = FlexibleJointRobot(InertiaLinks((1.0, 2.0)), Drive(0.5, 1000.0))
    q0, theta0, q_d = np.array([0.1, -0.2]), np.array([0.15, -0.25]), (0.3, 0.7)
    spec = CompiledController(library=str(so), prefix="spy", allow_native=True)
    simulate(
        robot,
        [spec],
        0.002,
        h=1e-4,
        reference=[Constant(v) for v in q_d],
        q0=q0,
        theta0=theta0,
    )
    lib = ctypes.CDLL(str(so))  # the same loaded object: its copy of the first bus
    out = (ctypes.c_double * 64)()
    assert lib.spy_copy(out) == lay["size"]
    bus = np.array(out[: lay["size"]])

    def field(name):
        return bus[lay[name] : lay[name] + n]

    assert bus[lay["t"]] == 0.0
    np.testing.assert_allclose(field("q"), q0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(field("theta"), theta0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(field("tau_s"), 1000.0 * (theta0 - q0), rtol=1e-9)
    np.testing.assert_allclose(field("q_d"), q_d, rtol=0, atol=1e-12)
    for name in ("dq", "dtheta", "dq_d", "ddq_d"):
        np.testing.assert_array_equal(field(name), 0.0)
    assert bus[lay["has_setpoint"]] == 0.0  # no outer block writes a set-point
