"""The engine's one-at-a-time step against a hand-written C loop of the same arithmetic.

The 1-DOF testbed of :mod:`~flexjoint.bench.fjr1` (LuGre friction, exponential RK4 at
h = 1e-4 s, the motor PD at 500 Hz, the ramped load pulses) written out as one C loop
(``fjr1_loop.c`` next to this module): the same equations in the same arithmetic order
as the engine, so its final state must equal the engine's bit for bit, and what the engine
costs beyond it is the engine's own overhead (virtual calls, the bus, the multi-rate
bookkeeping, the log, the divergence check).  The loop is compiled here with the
project's optimisation flags (``-O3 -fPIC``, as CMake's Release build of the core) by the
host's ``gcc``, found as :mod:`flexjoint.export.toolchain` finds it.

Key ``engine_over_c_loop``: the engine's CPU time per step (``Simulator.run`` of the
testbed on the calling thread, ``time.thread_time``, log every 100 steps as
:func:`flexjoint.bench.fjr1.run`) over the C loop's (``CLOCK_THREAD_CPUTIME_ID`` inside
the program), both medians of repeated whole runs; target <= 1.3.  The bench refuses to
report the ratio when the two final states differ (``c_loop_error``).
"""

from __future__ import annotations

import statistics
import tempfile
import time
from importlib import resources
from pathlib import Path

from flexjoint.bench import fjr1
from flexjoint.bench._common import write_c_sources
from flexjoint.export import toolchain

__all__ = ["bench", "build", "c_loop", "engine", "loop_args", "FLAGS", "STATE"]

#: the optimisation flags of the project's native core (CMake Release: -O3; -fPIC)
FLAGS = ("-O3", "-fPIC")
#: the state the two runs are compared on, in the engine's order
STATE = ("q", "dq", "theta", "dtheta", "z")


def build(out_dir: str | Path) -> Path:
    """Compile ``fjr1_loop.c`` into ``out_dir``; returns the executable.  Raises
    :class:`~flexjoint.export.toolchain.ToolMissing` without gcc."""
    out_dir = Path(out_dir)
    text = resources.files("flexjoint.bench").joinpath("fjr1_loop.c").read_text()
    write_c_sources(out_dir, {"fjr1_loop.c": text})
    return toolchain.compile_c("gcc", [out_dir / "fjr1_loop.c"], out_dir / "fjr1_loop", FLAGS)


def loop_args(duration: float, tb: fjr1.Testbed = fjr1.TESTBED, repeats: int = 1) -> list[str]:
    """The command-line arguments of the C loop for ``duration`` seconds of testbed ``tb``:
    the parameters the engine gets (read from the same model objects), as hexadecimal
    floats so that no digit is lost."""
    J, B, K, D, fc, fs, vs, s0, s1, fv = tb.numbers()
    steps = int(round(duration / fjr1.H))
    period = int(round(1.0 / (tb.pd.rate_hz * fjr1.H)))
    nums = [fjr1.H, J, B, K, D, fc, fs, vs, tb.friction.f_l, s0, s1, fv]
    nums += [tb.pd.Kc, tb.pd.Kd]
    pulses: list[float] = []
    for t_on, t_off, sign in tb.pulses:
        pulses += [sign * tb.load, t_on, t_off, tb.ramp]
    out = [str(steps), str(period), str(max(1, int(repeats)))]
    out += [float(v).hex() for v in nums]
    out += [str(len(tb.pulses))] + [float(v).hex() for v in pulses]
    return out


def c_loop(
    exe: str | Path, duration: float, tb: fjr1.Testbed = fjr1.TESTBED, repeats: int = 1
) -> tuple[dict, float]:
    """Run the compiled loop: (final state {name: float}, median CPU time per step [s])."""
    r = toolchain.run([exe, *loop_args(duration, tb, repeats)], timeout=600)
    lines = r.stdout.split("\n")
    if r.returncode != 0 or len(lines) < 2:
        raise RuntimeError(f"fjr1_loop failed (status {r.returncode}): {r.stderr or r.stdout}")
    state = {k: float.fromhex(v) for k, v in zip(STATE, lines[0].split())}
    _best, med = (float(v) for v in lines[1].split()[:2])
    return state, med * 1e-9


def _simulator(tb: fjr1.Testbed, log_every: int):
    """The native simulator of the testbed, set up as :func:`flexjoint.simulate` sets up
    :func:`flexjoint.bench.fjr1.run`'s (so that ``run`` is the engine's work alone)."""
    from flexjoint.bench.panda import build_simulator

    sim, _ = build_simulator(fjr1.robot(tb), [tb.pd], fjr1.H, "rk4", log_every=log_every)
    sim.set_external_torque(0, False, fjr1.external_torque(tb).to_core())
    return sim


def engine(
    duration: float,
    tb: fjr1.Testbed = fjr1.TESTBED,
    repeats: int = 1,
    log_every: int = fjr1.LOG_EVERY,
) -> tuple[dict, float]:
    """The engine on the same run: (final state, median CPU time per step [s] of
    ``Simulator.run`` on this thread, after one warm-up run)."""
    sim = _simulator(tb, log_every)
    steps = int(round(duration / fjr1.H))
    d = sim.run(duration)
    samples = []
    for _ in range(max(1, int(repeats))):
        t0 = time.thread_time()
        d = sim.run(duration)
        samples.append((time.thread_time() - t0) / steps)
    if d["steps_done"] != steps or d["diverged"]:
        raise RuntimeError(f"engine run of the testbed stopped after {d['steps_done']} steps")
    state = {k: float(d[k][-1, 0]) for k in STATE}
    return state, statistics.median(samples)


def bench(quick: bool = False) -> dict:
    """``engine_over_c_loop`` and its parts on the full 30 s testbed (``quick``: 3 s).
    Without gcc the figures are None and ``c_loop_error`` says what to install."""
    duration = 3.0 if quick else fjr1.DURATION
    repeats = 3 if quick else 7
    out: dict = {
        "engine_over_c_loop": None,
        "c_loop_ns_per_step": None,
        "engine_cpu_ns_per_step": None,
        "c_loop_bit_identical": None,
    }
    try:
        with tempfile.TemporaryDirectory(prefix="flexjoint-c-loop-") as tmp:
            exe = build(tmp)
            ref, c_step = c_loop(exe, duration, repeats=repeats)
    except (toolchain.ToolMissing, toolchain.CompileError, RuntimeError) as e:
        out["c_loop_error"] = str(e)
        return out
    got, e_step = engine(duration, repeats=repeats)
    same = all(float(got[k]).hex() == float(ref[k]).hex() for k in STATE)
    out["c_loop_ns_per_step"] = c_step * 1e9
    out["engine_cpu_ns_per_step"] = e_step * 1e9
    out["c_loop_bit_identical"] = same
    out["c_loop_flags"] = " ".join(FLAGS)
    if same:
        out["engine_over_c_loop"] = e_step / c_step
    else:
        diff = ", ".join(
            f"{k}: engine {got[k]!r}, C loop {ref[k]!r}" for k in STATE if got[k] != ref[k]
        )
        out["c_loop_error"] = f"the C loop's final state differs from the engine's ({diff})"
    return out
