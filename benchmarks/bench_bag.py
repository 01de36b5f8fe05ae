"""Time the friction identification of every joint of a ROS 2 bag (run on demand).

    .venv/bin/python benchmarks/bench_bag.py

Writes, with rosbags' own Writer, a 7-joint bag of 60 s at 1 kHz (header stamps
jittered 0.8-1.2 ms, sine-like motion with no plateaus, Stribeck friction, a torque
offset per joint, quantised angles), then times `flexjoint identify BAG --topic
/joint_states --joint all --model friction` in-process: reading the bag and the seven
fits.  Target (issue 18): <= 5 s, judged on the process's CPU time (the fits are
single-threaded), the wall time printed beside it.
"""

from __future__ import annotations

import contextlib
import io
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "identify"))

from fj_bags import joint_bag  # noqa: E402

from flexjoint.cli import main  # noqa: E402

N_JOINTS, DURATION, F_C, F_V, BIAS = 7, 60.0, 0.8, 0.3, 0.25


def make_logs(seed: int = 0) -> list[dict]:
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.0008, 0.0012, int(DURATION / 0.001)))
    logs = []
    for j in range(N_JOINTS):
        f1, f2 = 0.2 + 0.05 * j, 0.7 + 0.1 * j
        th = 0.8 * np.sin(2 * np.pi * f1 * t) + 0.3 * np.sin(2 * np.pi * f2 * t + j)
        v = np.gradient(th, t)
        a = np.gradient(v, t)
        u = 0.05 * a + np.sign(v) * (F_C + 0.2 * np.exp(-((v / 0.05) ** 2))) + F_V * v + BIAS
        u = u + 0.02 * rng.standard_normal(t.size)
        q = 2 * np.pi / 2**17
        logs.append({"t": t, "u": u, "theta": np.round(th / q) * q})
    return logs


def main_() -> int:
    with tempfile.TemporaryDirectory() as d:
        bag = joint_bag(Path(d) / "robot", make_logs(), [f"joint{j + 1}" for j in range(N_JOINTS)])
        argv = ["identify", str(bag), "--topic", "/joint_states", "--joint", "all"]
        argv += ["--model", "friction", "--delay", "0", "--json"]
        buf = io.StringIO()
        c0, w0 = time.process_time(), time.perf_counter()
        with contextlib.redirect_stdout(buf):
            status = main(argv)
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    out = json.loads(buf.getvalue())
    err = max(abs(r["estimates"]["f_c"] - F_C) / F_C for r in out.values())
    bias = max(abs(r["estimates"]["bias"] - BIAS) for r in out.values())
    print(f"7 joints x 60 s at 1 kHz: CPU {cpu:.2f} s, wall {wall:.2f} s (status {status})")
    print(f"worst f_c error {err:.2%}, worst bias error {bias:.4f} Nm")
    ok = status == 0 and cpu <= 5.0
    print("target: <= 5 s CPU:", "PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main_())
