"""The realisation of a designed filter (``to_discrete_ss``) is the same, bit for bit,
whichever BLAS kernels OpenBLAS picks for the CPU: each case runs in a fresh interpreter
with ``OPENBLAS_CORETYPE`` forcing another kernel family (what another machine would
choose), and the printed matrices must be identical.  Before, Kim & Chung's 3-2 filter
came out as ``A[0][1] = -0.1838999181263635`` (SkylakeX kernels) and
``-0.18389991812737844`` (Haswell)."""

from __future__ import annotations

import json
import math
import os
import platform
import subprocess
import sys

import control
import numpy as np
import pytest

from flexjoint.design import _smallmat as M
from flexjoint.design.qfilter import binomial_q
from flexjoint.design.realization import to_discrete_ss

#: fixed coefficients (so that only the realisation is compared): Kim & Chung's 3-2 Q(z)
#: and (Pn^-1 Q)(z) of cpp/examples/data/kim-3-2-testbed.json, a binomial Q62 at 1 kHz,
#: Lee & Jung's Q31, and filters with a pole on the unit circle (the diagonal balancing)
FILTERS = [
    (
        [0.24868193251233134, -0.20059778525463035, -0.24567667330872503, 0.20360304445823665],
        [1.0, -2.4545454545454546, 2.0082644628099175, -0.5477084898572502],
    ),
    (
        [242244.5833081723, -923721.2036282205, 1320358.564739332, -838531.8286785427],
        [1.0, -2.5000000000000004, 2.0833333333333335, -0.5787037037037038, 0.0],
    ),
    ([7.0e-4, 2.1e-3, -3.0e-4, 1.0e-5], [1.0, -2.8, 2.62, -0.819]),
    ([71299.99999999999, -66699.99999999999], [1.0, -1.0]),
    ([1.0, 0.5, 0.25], [1.0, -1.5, 0.5]),
]

SCRIPT = r"""
import json, sys, control
from flexjoint.design.realization import to_discrete_ss
from flexjoint.design.qfilter import binomial_q
from flexjoint.design.discretization import discretize
filters = json.loads(sys.argv[1])
filters.append(discretize(binomial_q(6, 2, 0.01), 0.001, "tustin"))
out = []
for f in filters:
    tf = f if isinstance(f, control.TransferFunction) else control.tf(f[0], f[1], 0.002)
    out.append([m.tolist() for m in to_discrete_ss(tf)])
print(repr(out))
"""

DESIGN = "design dob --num 1 --den 2.3 0.01 0 --q kim:3-2 --tau 0.01 --ts 0.002 --method tustin"


def _kernels() -> list[str]:
    """OpenBLAS kernel families this CPU can run (x86-64)."""
    flags = open("/proc/cpuinfo").read()
    kernels = ["Prescott", "Nehalem"]
    if " avx " in flags:
        kernels.append("Sandybridge")
    if " avx2 " in flags and " fma " in flags:
        kernels.append("Haswell")
    if " avx512f " in flags and " avx512bw " in flags:
        kernels.append("SkylakeX")
    return kernels


def _run(args: list, coretype: str) -> str:
    env = dict(os.environ, OPENBLAS_CORETYPE=coretype)
    r = subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, timeout=300, env=env
    )
    assert r.returncode == 0, r.stderr
    return r.stdout


x86_only = pytest.mark.skipif(
    platform.machine() not in ("x86_64", "AMD64") or not os.path.exists("/proc/cpuinfo"),
    reason="OPENBLAS_CORETYPE names x86-64 kernel families",
)


@x86_only
def test_the_realisation_does_not_depend_on_the_blas_kernels():
    kernels = _kernels()
    assert len(kernels) >= 3, kernels
    outs = {k: _run(["-c", SCRIPT, json.dumps(FILTERS)], k) for k in kernels}
    assert len(set(outs.values())) == 1, {k: v[:200] for k, v in outs.items()}


@x86_only
def test_a_tustin_design_prints_the_same_numbers_on_every_kernel():
    """Tustin and backward Euler are polynomial arithmetic (:func:`_poly.conv`, in Python
    floats) and the realisation is too: the whole JSON of the Kim & Chung design (the one
    shipped in cpp/examples/data/) is bit-identical across kernels."""
    args = ["-m", "flexjoint.cli", *DESIGN.split(), "--json"]
    outs = {k: _run(args, k) for k in _kernels()}
    assert len(set(outs.values())) == 1
    ss = json.loads(next(iter(outs.values())))["ss"]["q"]["A"]
    assert abs(ss[0][1] + ss[1][0]) <= 1e-10 * abs(ss[0][1])  # balanced: sign-symmetric


def test_the_balanced_realisation_is_balanced_and_reproduces_the_filter():
    for num, den in FILTERS[:3]:
        tf = control.tf(num, den, 0.002)
        A, B, C, D = to_discrete_ss(tf)
        a, b, c = A.tolist(), B.tolist(), C.tolist()
        wc = M.dlyap(a, M.matmul(b, M.transpose(b)))
        wo = M.dlyap(M.transpose(a), M.matmul(M.transpose(c), c))
        scale = max(abs(wc[i][i]) for i in range(len(a)))
        for i in range(len(a)):
            assert B[i, 0] >= 0.0  # the sign convention
            for j in range(len(a)):
                assert abs(wc[i][j] - wo[i][j]) <= 1e-6 * scale
                if i != j:
                    assert abs(wc[i][j]) <= 1e-6 * scale
        for z in (0.3 + 0.5j, -0.9, 1.5j, 0.99):
            h = (C @ np.linalg.solve(z * np.eye(len(a)) - A, B))[0, 0] + D[0, 0]
            want = np.polyval(num, z) / np.polyval(den, z)
            assert abs(h - want) <= 1e-9 * abs(want)


def test_an_unstable_filter_is_balanced_by_powers_of_two():
    A, B, C, D = to_discrete_ss(control.tf([1.0, 0.5, 0.25], [1.0, -1.5e3, 0.5e6], 0.01))
    a0 = np.array([[1.5e3, -0.5e6], [1.0, 0.0]])
    d = A[1, 0] / a0[1, 0]  # = d0 / d1
    assert math.log2(abs(d)) == int(math.log2(abs(d))) and abs(d) > 1.0
    np.testing.assert_array_equal(A * np.array([[1.0, d], [1 / d, 1.0]]), a0)
    # B = T^-1 (1, 0), C = (1500.5, -499999.75) T, T = diag(t0, t1): the scaling is exact
    assert B[1, 0] == 0.0 and B[0, 0] * C[0, 0] == 1500.5
    assert B[0, 0] * C[0, 1] * d == -499999.75
    h = (C @ np.linalg.solve(0.4j * np.eye(2) - A, B))[0, 0] + D[0, 0]
    want = np.polyval([1.0, 0.5, 0.25], 0.4j) / np.polyval([1.0, -1.5e3, 0.5e6], 0.4j)
    assert abs(h - want) <= 1e-9 * abs(want)  # rounding of the evaluation (terms ~1e3)


@pytest.mark.parametrize(
    "a",
    [
        [[1.5e3, -0.5e6], [1.0, 0.0]],
        [[1.0, 1e4, 0.0], [1e-4, 1.0, 1e3], [0.0, 1e-3, 1.0]],
        [[2.0, -3.0, 7e5, 1.0], [1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]],
    ],
)
def test_the_diagonal_balancing_is_lapacks(a):
    import scipy.linalg as sla

    _, (sc, _) = sla.matrix_balance(np.array(a), permute=False, separate=True)
    assert M.balance_diag(a) == sc.tolist()  # powers of 2 from norm comparisons


def test_smallmat_pieces():
    a = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.25], [0.5, 0.25, 2.0]]
    low = M.cholesky(a)
    np.testing.assert_allclose(np.array(low) @ np.array(low).T, a, rtol=1e-15, atol=1e-15)
    x = M.solve(a, [1.0, 2.0, 3.0])
    np.testing.assert_allclose(np.array(a) @ x, [1.0, 2.0, 3.0], rtol=1e-14)
    m = [[1.0, 2.0, 0.0], [0.5, -1.0, 3.0], [2.0, 0.0, 1.0]]
    u, s, v = M.svd(m)
    assert s == sorted(s, reverse=True)
    np.testing.assert_allclose(np.array(u) * s @ np.array(v).T, m, atol=1e-14)
    np.testing.assert_allclose(s, np.linalg.svd(m, compute_uv=False), rtol=1e-13)
    with pytest.raises(ValueError):
        M.cholesky([[1.0, 2.0], [2.0, 1.0]])
    with pytest.raises(ZeroDivisionError):
        M.solve([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0])
    assert M.schur_stable([1.0, -1.2, 0.36], 1.0)  # double pole at 0.6
    assert not M.schur_stable([1.0, -1.0], 1.0 - 1e-9)  # an integrator
    assert not M.schur_stable([1.0, -2.5, 1.0], 1.0)  # a pole at 2
    assert M.schur_stable(np.poly([0.99999, 0.5 + 0.5j, 0.5 - 0.5j]).real, 1.0 - 1e-9)


def test_binomial_q62_balanced_as_before():
    """A poorly conditioned case (six poles at one point near z = 1): the realisation is
    still a realisation of the filter to the accuracy the old LAPACK path had."""
    from flexjoint.design.discretization import discretize

    Qd = discretize(binomial_q(6, 2, 0.01), 0.001, "zoh")
    A, B, C, D = to_discrete_ss(Qd)
    num, den = Qd.num[0][0], Qd.den[0][0]
    for z in (0.5 + 0.5j, -0.5):
        h = (C @ np.linalg.solve(z * np.eye(6) - A, B))[0, 0] + D[0, 0]
        want = np.polyval(num, z) / np.polyval(den, z)
        assert abs(h - want) <= 1e-5 * abs(want)
