"""Plain-Python and SciPy implementations of the 1-DOF testbed, the baselines of benchmark 1.

Two baselines.  The headline one (:func:`equal_accuracy`) answers "how long would my SciPy
script take to get the same answer": ``solve_ivp`` over each 2 ms control period with the
command held, method and tolerance chosen as the fastest that reaches the accuracy of the
engine's RK4 at h = 1e-4 s against a tight reference.  The second (:func:`simulate_python`)
is what a careful engineer writes without a compiled core: one Python loop over the physics
steps, classic RK4 on the state ``[q, dq, theta, dtheta, z]`` at h = 1e-4 s, LuGre motor
friction (Canudas de Wit et al. 1995, level of Le-Tien & Albu-Schaeffer Table II form)

    dz/dt = v - sigma0 |v| z / g(v),  g = f_c + (f_s - f_c) exp(-(v/v_s)^2),
    tau_f = -(sigma0 z + sigma1 dz/dt + f_v v),

the motor PD ``u = -K_C theta - K_D dtheta`` sampled and held at 500 Hz, and the same
ramped external link torque.  Scalars and the ``math`` module are used because for one
joint they are several times faster than numpy arrays (a fair baseline, not a slow one).
The model is the one of :mod:`flexjoint.bench.fjr1`; :func:`agreement` checks that both
give the same trajectory.
"""

from __future__ import annotations

import math
import time

from flexjoint.bench.fjr1 import RATE_HZ, TESTBED, H, Testbed


def _load(tb: Testbed, t: float) -> float:
    """Ramped pulses: amplitude on [t_on, t_off) with linear ramps of ``ramp`` s."""
    y = 0.0
    r = tb.ramp
    for t_on, t_off, sign in tb.pulses:
        a = sign * tb.load
        if t < t_on or t >= t_off + r:
            continue
        if t < t_on + r:
            y += a * (t - t_on) / r
        elif t < t_off:
            y += a
        else:
            y += a * (1.0 - (t - t_off) / r)
    return y


def simulate_python(duration: float, tb: Testbed = TESTBED, h: float = H):
    """Run the testbed for ``duration`` s; returns (theta, q) at the end and the number
    of steps.  Pure Python, one loop iteration per physics step."""
    J, B, K, D, fc, fs, vs, s0, s1, fv = tb.numbers()
    Kc, Kd = tb.pd.Kc, tb.pd.Kd
    exp, fabs = math.exp, math.fabs
    period = int(round(1.0 / (tb.pd.rate_hz * h)))

    def f(q, dq, th, v, z, u, ext):
        ts = K * (th - q) + D * (v - dq)
        r = v / vs
        g = fc + (fs - fc) * exp(-r * r)
        zdot = v - s0 * fabs(v) * z / g
        tf = -(s0 * z + s1 * zdot + fv * v)
        return dq, (ts + ext) / J, v, (u + tf - ts) / B, zdot

    q = dq = th = v = z = 0.0
    u = 0.0
    steps = int(round(duration / h))
    hh = 0.5 * h
    for k in range(steps):
        t = k * h
        if k % period == 0:
            u = -Kc * th - Kd * v
        # the load at the stage times, as the engine evaluates external torques
        ext, ext_m, ext_e = _load(tb, t), _load(tb, t + hh), _load(tb, t + h * (1.0 - 1e-9))
        a1, b1, c1, d1, e1 = f(q, dq, th, v, z, u, ext)
        a2, b2, c2, d2, e2 = f(
            q + hh * a1, dq + hh * b1, th + hh * c1, v + hh * d1, z + hh * e1, u, ext_m
        )
        a3, b3, c3, d3, e3 = f(
            q + hh * a2, dq + hh * b2, th + hh * c2, v + hh * d2, z + hh * e2, u, ext_m
        )
        a4, b4, c4, d4, e4 = f(
            q + h * a3, dq + h * b3, th + h * c3, v + h * d3, z + h * e3, u, ext_e
        )
        h6 = h / 6.0
        q += h6 * (a1 + 2 * a2 + 2 * a3 + a4)
        dq += h6 * (b1 + 2 * b2 + 2 * b3 + b4)
        th += h6 * (c1 + 2 * c2 + 2 * c3 + c4)
        v += h6 * (d1 + 2 * d2 + 2 * d3 + d4)
        z += h6 * (e1 + 2 * e2 + 2 * e3 + e4)
    return th, q, steps


def simulate_numpy(duration: float, tb: Testbed = TESTBED, h: float = H):
    """The same loop with the state as a numpy array (the usual way a multi-joint
    prototype is written; slower than scalars for one joint).  Returns the final state."""
    import numpy as np

    J, B, K, D, fc, fs, vs, s0, s1, fv = tb.numbers()
    period = int(round(1.0 / (tb.pd.rate_hz * h)))

    def f(x, u, ext):
        q, dq, th, v, z = x
        ts = K * (th - q) + D * (v - dq)
        g = fc + (fs - fc) * np.exp(-((v / vs) ** 2))
        zdot = v - s0 * np.abs(v) * z / g
        tf = -(s0 * z + s1 * zdot + fv * v)
        return np.array([dq, (ts + ext) / J, v, (u + tf - ts) / B, zdot])

    x = np.zeros(5)
    u = 0.0
    for k in range(int(round(duration / h))):
        if k % period == 0:
            u = -tb.pd.Kc * x[2] - tb.pd.Kd * x[3]
        t = k * h
        k1 = f(x, u, _load(tb, t))
        k2 = f(x + 0.5 * h * k1, u, _load(tb, t + 0.5 * h))
        k3 = f(x + 0.5 * h * k2, u, _load(tb, t + 0.5 * h))
        k4 = f(x + h * k3, u, _load(tb, t + h * (1.0 - 1e-9)))
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def _scipy_rhs(tb: Testbed):
    """dx/dt of the testbed for ``solve_ivp`` (continuous load, PD command held)."""
    J, B, K, D, fc, fs, vs, s0, s1, fv = tb.numbers()
    exp = math.exp

    def f(t, x, u):
        q, dq, th, v, z = x
        ts = K * (th - q) + D * (v - dq)
        r = v / vs
        g = fc + (fs - fc) * exp(-r * r)
        zdot = v - s0 * abs(v) * z / g
        tf = -(s0 * z + s1 * zdot + fv * v)
        return [dq, (ts + _load(tb, t)) / J, v, (u + tf - ts) / B, zdot]

    return f


def simulate_scipy(
    duration: float,
    tb: Testbed = TESTBED,
    t_start: float = 0.0,
    method: str = "RK45",
    rtol: float = 1e-8,
    atol: float = 1e-10,
    samples: bool = False,
):
    """SciPy's ``solve_ivp`` over each 2 ms control period with the PD command held (the
    way a SciPy prototype of a sampled controller is written), from rest at ``t_start``
    [s].  The load torque is evaluated continuously (the exact ramps).

    Returns the final state, or with ``samples`` the states at every control instant
    (rows, ``t_start`` included) and the number of right-hand-side evaluations."""
    import numpy as np
    from scipy.integrate import solve_ivp

    f = _scipy_rhs(tb)
    Ts = 1.0 / tb.pd.rate_hz
    x = np.zeros(5)
    rows = [x] if samples else None
    nfev = 0
    for k in range(int(round(duration / Ts))):
        u = -tb.pd.Kc * x[2] - tb.pd.Kd * x[3]
        t = t_start + k * Ts
        sol = solve_ivp(f, (t, t + Ts), x, method=method, rtol=rtol, atol=atol, args=(u,))
        x = sol.y[:, -1]
        nfev += sol.nfev
        if rows is not None:  # with samples
            rows.append(x)
    if rows is not None:
        return np.array(rows), nfev
    return x


#: window of the method/tolerance search [s]: at rest until 5 s (the state is exactly
#: zero there, so starting at 4.5 s from rest is the true trajectory), then the first
#: load ramps in on 5-6 s and is held; the winner is then run over the whole 30 s
WINDOW = (4.5, 7.5)
#: candidate ``solve_ivp`` settings: methods, and tolerances (rtol, loosest first; atol = 1e-3 rtol, the
#: bristle state is of order f_c / sigma0 = 2.4e-3 rad)
SCIPY_METHODS = ("RK45", "DOP853", "LSODA", "Radau")
SCIPY_TOLS = tuple(10.0 ** (-k / 2) for k in range(4, 19))  # 1e-2 ... 1e-9, half decades
#: the tight reference: DOP853 at rtol 1e-12, atol 1e-14 (independent of the engine)
REF_METHOD, REF_RTOL, REF_ATOL = "DOP853", 1e-12, 1e-14


def _engine_samples(t0: float, t1: float, h: float):
    """(q, theta) of the native engine at the control instants of [t0, t1]."""
    import numpy as np

    from flexjoint.bench.fjr1 import external_torque, robot
    from flexjoint.sim.simulate import simulate

    per = int(round(1.0 / (RATE_HZ * h)))
    r = simulate(
        robot(),
        TESTBED.pd,
        t1,
        h=h,
        integrator="rk4",
        external_torque_link=external_torque(),
        log_every=per,
    )
    i0 = int(round(t0 * RATE_HZ))
    return np.column_stack([r.q[:, 0], r.theta[:, 0]])[i0:]


def _errors(t0: float, t1: float, ref_theta):
    """Largest |theta error| of the engine at h = 1e-4 s and 1e-5 s on [t0, t1]."""
    import numpy as np

    n = len(ref_theta)
    e4 = _engine_samples(t0, t1, H)[:n, 1]
    e5 = _engine_samples(t0, t1, H / 10)[:n, 1]
    return float(np.max(np.abs(e4 - ref_theta))), float(np.max(np.abs(e5 - ref_theta)))


def equal_accuracy(
    window=WINDOW,
    methods=SCIPY_METHODS,
    tols=SCIPY_TOLS,
    full_duration: float = 30.0,
    full_run: bool = True,
) -> dict:
    """The SciPy prototype at the accuracy of the engine's RK4 at h = 1e-4 s.

    Metric: the largest |theta error| at the 2 ms control instants against a tight
    ``solve_ivp`` reference (DOP853, rtol 1e-12, atol 1e-14) of the same continuous
    model.  On ``window`` every method is run from the loosest tolerance in ``tols``
    down to the first whose error is at most the engine's; the fastest of these (best
    of two timings) wins.
    With ``full_run`` the winner is then run and timed over the whole ``full_duration``
    (checked against a reference over the whole run, and tightened a decade while it
    misses), with the engine's 30 s run timed right before and after it
    (``scipy_equal_accuracy_speedup`` = SciPy wall / the faster engine median);
    without, its window time is scaled linearly (the report says which:
    ``scipy_equal_accuracy_timed_s``)."""
    import numpy as np

    t0, t1 = window
    dur = t1 - t0
    ref, _ = simulate_scipy(
        dur, t_start=t0, method=REF_METHOD, rtol=REF_RTOL, atol=REF_ATOL, samples=True
    )
    ref_th = ref[:, 2]
    err_engine, err_fine = _errors(t0, t1, ref_th)
    tried = {}
    best = None
    for method in methods:
        for tol in tols:  # loosest first
            tw = time.perf_counter()
            Y, nfev = simulate_scipy(
                dur, t_start=t0, method=method, rtol=tol, atol=tol * 1e-3, samples=True
            )
            wall = time.perf_counter() - tw
            err = float(np.max(np.abs(Y[:, 2] - ref_th)))
            ok = err <= err_engine
            tried[f"{method}_{tol:g}"] = {
                "theta_error_rad": err,
                "wall_s": wall,
                "nfev": int(nfev),
                "meets": ok,
            }
            if ok:
                # time the candidate once more, keep the faster run (timing noise)
                tw = time.perf_counter()
                simulate_scipy(dur, t_start=t0, method=method, rtol=tol, atol=tol * 1e-3)
                wall = min(wall, time.perf_counter() - tw)
                tried[f"{method}_{tol:g}"]["wall_s"] = wall
                if best is None or wall < best["wall_s"]:
                    best = {
                        "method": method,
                        "rtol": tol,
                        "atol": tol * 1e-3,
                        "wall_s": wall,
                        "theta_error_rad": err,
                        "nfev": int(nfev),
                    }
                break
    out = {
        "scipy_equal_accuracy_metric": "max |theta error| at the 2 ms control instants "
        "vs solve_ivp DOP853 rtol 1e-12 atol 1e-14",
        "scipy_equal_accuracy_window_s": [t0, t1],
        "engine_rk4_1e-4_theta_error_window_rad": err_engine,
        "engine_rk4_1e-5_theta_error_window_rad": err_fine,
        "scipy_equal_accuracy_tried": tried,
        "scipy_equal_accuracy_best": best,
    }
    if best is None:
        return out
    if not full_run:
        out["scipy_equal_accuracy_timed_s"] = dur
        out["scipy_equal_accuracy_wall_30s_scaled"] = best["wall_s"] * full_duration / dur
        out["engine_rk4_1e-4_theta_error_rad"] = err_engine
        out["scipy_equal_accuracy_theta_error_rad"] = best["theta_error_rad"]
        return out
    ref_full, _ = simulate_scipy(
        full_duration, method=REF_METHOD, rtol=REF_RTOL, atol=REF_ATOL, samples=True
    )
    ref_full = ref_full[:, 2]
    err_engine_full, err_fine_full = _errors(0.0, full_duration, ref_full)
    from flexjoint.bench._common import median_time
    from flexjoint.bench.fjr1 import run as engine_run

    tol = best["rtol"]
    for _ in range(3):
        # the engine is timed right before and after, so that the ratio is formed from
        # adjacent timings (a drift of the shared machine hits both alike)
        eng_before = median_time(lambda: engine_run(full_duration), 3)
        tw = time.perf_counter()
        Y, nfev = simulate_scipy(
            full_duration, method=best["method"], rtol=tol, atol=tol * 1e-3, samples=True
        )
        wall = time.perf_counter() - tw
        eng_after = median_time(lambda: engine_run(full_duration), 3)
        err = float(np.max(np.abs(Y[:, 2] - ref_full)))
        if err <= err_engine_full:
            break
        tol *= 0.1
    out.update(
        {
            "scipy_equal_accuracy_timed_s": full_duration,
            "scipy_equal_accuracy_rtol_full": tol,
            "scipy_equal_accuracy_wall_30s_scaled": wall * 30.0 / full_duration,
            "scipy_equal_accuracy_nfev_full": int(nfev),
            "scipy_equal_accuracy_engine_wall_s": min(eng_before, eng_after),
            "scipy_equal_accuracy_speedup": wall / min(eng_before, eng_after),
            "scipy_equal_accuracy_theta_error_rad": err,
            "engine_rk4_1e-4_theta_error_rad": err_engine_full,
            "engine_rk4_1e-5_theta_error_rad": err_fine_full,
        }
    )
    return out


def bench_variants(sim_seconds: float = 0.2, full_duration: float = 30.0) -> dict:
    """Wall time, scaled to ``full_duration``, of the numpy-array loop and of the
    ``solve_ivp`` prototype (context for the headline scalar baseline).  The adaptive
    ``solve_ivp`` is timed from 5 s on, while the first load ramps in (at rest it would
    take one step per period and look unrealistically cheap)."""
    out = {}
    runs = (
        ("numpy", lambda d: simulate_numpy(d)),
        ("scipy_solve_ivp", lambda d: simulate_scipy(d, t_start=5.0)),
    )  # RK45 1e-8
    for name, fn in runs:
        fn(0.01)
        t0 = time.perf_counter()
        fn(sim_seconds)
        out[f"python_{name}_wall_30s_scaled"] = (
            (time.perf_counter() - t0) * full_duration / sim_seconds
        )
    return out


def bench(sim_seconds: float = 1.0, full_duration: float = 30.0) -> dict:
    """Wall time of ``sim_seconds`` simulated, scaled linearly to ``full_duration``.

    The loop's cost per step does not depend on the state, so the scaling is exact up to
    timing noise (the figure says so: ``python_baseline_simulated_s``)."""
    simulate_python(0.01)  # warm-up
    t0 = time.perf_counter()
    simulate_python(sim_seconds)
    wall = time.perf_counter() - t0
    return {
        "python_baseline_simulated_s": sim_seconds,
        "python_baseline_wall_s": wall,
        "python_baseline_wall_30s_scaled": wall * full_duration / sim_seconds,
        "python_baseline_us_per_step": wall / (sim_seconds / H) * 1e6,
    }


def agreement(duration: float = 7.0) -> dict:
    """Largest difference of theta and q between this baseline and the native engine
    after ``duration`` s (covers the loading ramp of the first pulse)."""
    from flexjoint.bench.fjr1 import run

    th, q, _ = simulate_python(duration)
    r = run(duration, log_every=int(round(duration / H)))
    return {
        "baseline_vs_engine_theta": abs(th - float(r.theta[-1, 0])),
        "baseline_vs_engine_q": abs(q - float(r.q[-1, 0])),
        "baseline_theta": th,
    }
