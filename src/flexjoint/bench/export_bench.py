"""Benchmark of the generated C code (docs/export.md, docs/performance.md).

Two controllers, each timed tick by tick in the same run as the native block it is
generated from, on the same closed-loop motion (the scenario's initial state and the test
vectors' excitation reference, ideal sensors):

* Kim & Chung's 3-2 order motor-side DOB around the motor PD (``kim2014-testbed``,
  variant ``dob``, 500 Hz);
* Le-Tien's controller 5, the cascade inner loop with integrators and the friction
  observer, on the 7-joint Panda (``letien-7dof``, variant ``c5-observer``, 3 kHz; the
  outer loop runs natively before it).

Native: ``Simulator.time_block_ticks`` (one ``step()`` call of the block per figure,
timed with ``steady_clock`` inside the closed loop).  Generated: the double-precision
code compiled with ``gcc -O2`` in a C harness that replays the buses the native block saw
(recorded from the same run) and times each ``P_step`` call with ``clock_gettime``
(``CLOCK_MONOTONIC``), the same kind of clock reading.  Keys ``export_<c>_tick_ratio``
(generated / native median; target <= 1.0), the medians in ns, the harness's mean over a
batch of ticks without per-tick clock readings, and the Cortex-M4F code and state sizes
of the float code (``arm-none-eabi-gcc -mcpu=cortex-m4 -mfpu=fpv4-sp-d16
-mfloat-abi=hard -O2``; target for the Kim 3-2 DOB: <= 1 KiB code, <= 64 B state).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from flexjoint.bench._common import progress, write_c_sources
from flexjoint.export import toolchain
from flexjoint.export.c import generate_c, write_files
from flexjoint.export.vectors import bus_index, excitation, record
from flexjoint.sim.experiment import Experiment

__all__ = ["bench", "CASES", "harness_source"]

#: benchmark key -> (scenario, variant)
CASES = {"kim32": ("kim2014-testbed", "dob"), "letien5_7dof": ("letien-7dof", "c5-observer")}


def harness_source(prefix: str, fields: tuple, n: int) -> str:
    """A C program timing ``prefix_step`` on recorded inputs: ``harness FILE TICKS REPS``
    reads TICKS rows of ``len(fields) * n + 1`` doubles (the fields, then has_setpoint)
    and prints the median and 99.9th percentile of the per-tick time and the batch mean
    [ns]."""
    nc = len(fields) * n + 1
    fill = "\n".join(
        f"            in[k].{f}[i] = row[{c} * {n} + i];" for c, f in enumerate(fields)
    )
    setpoint = (
        f"        in[k].has_setpoint = row[{nc - 1}] != 0.0;\n" if "theta_d" in fields else ""
    )
    return f"""#define _POSIX_C_SOURCE 200112L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "fj_timing.h"
#include "{prefix}.h"

int main(int argc, char **argv)
{{
    /* the state and the command in static storage, as on a target; the inputs
       page-aligned, so that the layout is the same in every run */
    static {prefix}_state s;
    static {prefix}_real u[{n}];
    long ticks, reps, k, r, i;
    double row[{nc}], *dt, t0, sink = 0.0, batch = 0.0;
    {prefix}_input *in = NULL;
    FILE *f;
    if (argc != 4) return 2;
    ticks = atol(argv[2]);
    reps = atol(argv[3]);
    f = fopen(argv[1], "rb");
    if (ticks < 1 || reps < 1 || posix_memalign((void **)&in, 4096, (size_t)ticks * sizeof *in))
        return 2;
    dt = malloc((size_t)(ticks * reps) * sizeof *dt);
    if (!f || !in || !dt) return 2;
    for (k = 0; k < ticks; ++k) {{
        if (fread(row, sizeof(double), {nc}, f) != {nc}) return 2;
        for (i = 0; i < {n}; ++i) {{
{fill}
        }}
{setpoint}    }}
    fclose(f);
    /* one untimed pass first: the figures are of warm code, caches and clock (without
       it the median of a short run moved by up to 3x from one run to the next) */
    {prefix}_init(&s);
    for (k = 0; k < ticks; ++k) {{
        {prefix}_step(&s, &in[k], u);
        sink += u[0];
    }}
    for (r = 0; r < reps; ++r) {{
        {prefix}_init(&s);
        for (k = 0; k < ticks; ++k) {{
            t0 = fj_clock_ns(CLOCK_MONOTONIC);
            {prefix}_step(&s, &in[k], u);
            dt[r * ticks + k] = fj_clock_ns(CLOCK_MONOTONIC) - t0;
            sink += u[0];
        }}
        {prefix}_init(&s);
        t0 = fj_clock_ns(CLOCK_MONOTONIC);
        for (k = 0; k < ticks; ++k) {{
            {prefix}_step(&s, &in[k], u);
            sink += u[0];
        }}
        batch += (fj_clock_ns(CLOCK_MONOTONIC) - t0) / (double)ticks;
    }}
    qsort(dt, (size_t)(ticks * reps), sizeof *dt, fj_cmp_double);
    printf("%.6g %.6g %.6g %.17g\\n", dt[(ticks * reps) / 2],
           dt[(long)(0.999 * (double)(ticks * reps - 1))], batch / (double)reps, sink);
    free(in);
    free(dt);
    return 0;
}}
"""


def _native_ticks(blocks, robot, h, reference, x0, ticks) -> np.ndarray:
    from flexjoint.bench.panda import build_simulator
    from flexjoint.sim.blocks import period_steps

    sim, periods = build_simulator(robot, blocks, h, "rk4", x0=x0, ref=reference)
    per = period_steps(blocks[-1].rate_hz, h, blocks[-1].name)
    return np.asarray(sim.time_block_ticks(len(blocks) - 1, ticks, per), float) * 1e9


def _one(key: str, quick: bool, work: Path) -> dict:
    from flexjoint.scenarios import build, load

    scenario, variant = CASES[key]
    sc = load(scenario)
    var = sc.model.variants[sc.variants.index(variant)]
    blocks = build.controllers(sc, var)
    robot = build.robot(sc)
    n = robot.n
    q0, theta0 = build.initial_state(sc)
    ticks = 3000 if quick else 30000
    reps = 1 if quick else 10
    progress(f"export: {scenario}:{variant}, {ticks} ticks, native and generated")
    setup = Experiment(
        h=sc.model.h,
        reference=excitation(robot, ticks / float(blocks[-1].rate_hz), q0),
        q0=q0,
        theta0=theta0,
    )
    rec = record(blocks, len(blocks) - 1, robot, ticks=ticks, experiment=setup)
    x0 = np.zeros(5 * n)
    if q0 is not None:
        x0[:n] = q0
    x0[2 * n : 3 * n] = theta0 if theta0 is not None else x0[:n]
    ref = excitation(robot, ticks / float(blocks[-1].rate_hz), q0)
    native = _native_ticks(blocks, robot, sc.model.h, ref, x0, ticks)
    out: dict = {}
    d = work / key
    gen = generate_c(blocks, robot, precision="double", prefix=key, recording=rec)
    write_files(gen.files, d)
    cols = [bus_index(f, j, n) for f in gen.fields for j in range(n)]
    data = np.hstack([rec.bus[:, cols], rec.bus[:, [bus_index("has_setpoint", 0, n)]]])
    (d / "inputs.bin").write_bytes(np.ascontiguousarray(data, dtype="<f8").tobytes())
    write_c_sources(d, {"harness.c": harness_source(key, gen.fields, n)})
    exe = toolchain.compile_c("gcc", [d / f"{key}.c", d / "harness.c"], d / "harness", ["-O2"])
    r = toolchain.run([exe, d / "inputs.bin", ticks, reps], timeout=600)
    if r.returncode != 0:
        raise RuntimeError(f"export harness failed: {r.stderr or r.stdout}")
    med, p999, batch = (float(x) for x in r.stdout.split()[:3])
    out[f"export_{key}_tick_ns"] = med
    out[f"export_{key}_tick_p999_ns"] = p999
    out[f"export_{key}_batch_tick_ns"] = batch
    out[f"export_{key}_native_tick_ns"] = float(np.median(native))
    out[f"export_{key}_native_tick_p999_ns"] = float(np.percentile(native, 99.9))
    out[f"export_{key}_tick_ratio"] = med / float(np.median(native))
    fgen = generate_c(blocks, robot, precision="float", prefix=key, recording=rec)
    write_files(fgen.files, d / "float")
    sizes = toolchain.cortex_m4_sizes(d / "float" / f"{key}.c", d / "float")
    out[f"export_{key}_m4_text_bytes"] = sizes["text"]
    out[f"export_{key}_m4_state_bytes"] = fgen.state_bytes
    out[f"export_{key}_controller"] = f"{scenario}:{variant} {gen.description}, n = {n}"
    return out


def bench(quick: bool = False) -> dict:
    """Per-tick times of the generated code against the native blocks, and Cortex-M4F
    sizes.  Without a C compiler (or the Cortex-M4F cross compiler) the figures are None
    and ``export_error`` says what to install."""
    out: dict = {}
    with tempfile.TemporaryDirectory(prefix="flexjoint-export-bench-") as tmp:
        for key in CASES:
            try:
                out.update(_one(key, quick, Path(tmp)))
            except toolchain.ToolMissing as e:
                out["export_error"] = str(e)
                for k in (
                    "tick_ns",
                    "native_tick_ns",
                    "tick_ratio",
                    "m4_text_bytes",
                    "m4_state_bytes",
                ):
                    out.setdefault(f"export_{key}_{k}", None)
    return out
