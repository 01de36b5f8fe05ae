"""Benchmark of the design layer: design + discretise + 1000-point frequency response.

Run with ``PYTHONPATH=src python benchmarks/bench_design.py``.  It times, for
Lee & Jung's one-wheel robot (``P_n = 0.095/(s^2 - 5.57)``, ``Q_31``,
``tau = 0.2 s``, ``Ts = 0.01 s``, ZOH):

1. building ``Q``,
2. building and checking ``P_n^{-1} Q`` and discretising both filters,
3. the state-space hand-off of ``P_n^{-1} Q(z)``,
4. a 1000-point frequency response of ``P_n^{-1} Q(z)``.

The target is < 10 ms for the whole chain; the median of many repetitions is
printed (and the best and the 90th percentile), with the python-control
version.  This is a measurement, not a test: it always exits 0.
"""

from __future__ import annotations

import statistics
import sys
import time

import control
import numpy as np

from flexjoint.design.analysis import frequency_response
from flexjoint.design.dob import discretize_dob
from flexjoint.design.qfilter import binomial_q, kim_inner_controller, kim_q
from flexjoint.design.realization import to_discrete_ss


def chain_lee_jung(Pn, omega):
    Q = binomial_q(3, 1, 0.2)
    d = discretize_dob(Pn, Q, 0.01, "zoh")
    to_discrete_ss(d.pn_inv_q)
    return frequency_response(d.pn_inv_q, omega)


def chain_kim(Pn, omega):
    from flexjoint.design.dob import discretize_inner_controller

    Q = kim_q("3-1", 0.01, 2.3, 0.01)
    d = discretize_dob(Pn, Q, 0.002, "tustin", prewarp_hz=20.0)
    Cz = discretize_inner_controller(kim_inner_controller("3-1", 0.01, 2.3, 0.01), 0.002, "tustin")
    to_discrete_ss(Cz)
    return frequency_response(d.pn_inv_q, omega)


def measure(fn, *args, repeat=300):
    fn(*args)  # warm-up (imports, caches)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(*args)
        times.append(time.perf_counter() - t0)
    times.sort()
    return statistics.median(times), times[0], times[int(0.9 * len(times))]


def main() -> int:
    omega = np.logspace(-2, np.log10(np.pi / 0.01), 1000)
    cases = [
        ("Lee & Jung Q31, zoh, Ts=0.01", chain_lee_jung, control.tf([0.095], [1, 0, -5.57]), omega),
        (
            "Kim & Chung 3-1 + C(z), tustin, Ts=0.002",
            chain_kim,
            control.tf([1], [2.3, 0.01, 0]),
            np.logspace(-1, np.log10(np.pi / 0.002), 1000),
        ),
    ]
    print(
        f"python-control {control.__version__}, numpy {np.__version__}, python {sys.version.split()[0]}"
    )
    for name, fn, Pn, w in cases:
        med, best, p90 = measure(fn, Pn, w)
        verdict = "OK" if med < 10e-3 else "SLOWER THAN 10 ms"
        print(
            f"{name:<45} median {med * 1e3:7.3f} ms  best {best * 1e3:7.3f} ms  "
            f"p90 {p90 * 1e3:7.3f} ms  [{verdict}]"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
