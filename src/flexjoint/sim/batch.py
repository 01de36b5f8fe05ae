"""``simulate_batch``: many runs of one structure in the batched engine, on threads.

Each run is what :func:`flexjoint.sim.simulate` would run with the same arguments (the
same checks and messages, prefixed ``runs[i].``) and gives the same samples: the batched
engine (``flexjoint._core.BatchSimulator``, ``cpp/include/flexjoint/batch.hpp``) steps the
runs' plants together, four per SIMD register when the plant allows, and each run's
sensors and controllers on their own.  Batches release the GIL and run on a thread pool.
"""

from __future__ import annotations

import math
import os
import typing
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from flexjoint.errors import ParameterError, check_int
from flexjoint.sim.experiment import Experiment
from flexjoint.sim.result import SERIES, SimulationResult
from flexjoint.sim.simulate import (
    _MAX_LOG_BYTES_ENV,
    BuiltRun,
    _max_log_bytes,
    build_run,
    finish_run,
)

#: the arguments of :func:`simulate` that may differ from run to run
PER_RUN_KEYS = (
    "robot",
    "controllers",
    "reference",
    "external_torque_link",
    "external_torque_motor",
    "feedforward",
    "sensors",
    "sensor_delay",
    "q0",
    "theta0",
    "seed",
    "state_bound",
    "log_sampled_bus",
    "log_only",
)
_DEFAULTS: dict[str, typing.Any] = {
    "controllers": (),
    "reference": None,
    "external_torque_link": None,
    "external_torque_motor": None,
    "feedforward": None,
    "sensors": None,
    "sensor_delay": 0,
    "q0": None,
    "theta0": None,
    "seed": 0,
    "state_bound": 1e6,
}
#: runs per call of the batched engine (a multiple of the 4 SIMD lanes)
DEFAULT_BATCH_SIZE = 16
#: the signature :meth:`BatchResult.to_parquet` writes into its file (kept in its footer)
BATCH_MARK = "flexjoint.simulate_batch"


@dataclass(frozen=True)
class BatchResult:
    """The runs of :func:`simulate_batch`, in the order given.

    ``results[i]`` is run ``i``'s :class:`SimulationResult` (a diverged run's holds its
    samples up to the divergence); :meth:`array` stacks one series over the runs.
    """

    results: tuple[SimulationResult, ...]
    vectorised: tuple[bool, ...] = field(default=())  # per run: plant in SIMD lanes
    simd: str = "generic"  # the lane code this CPU ran ("avx2" or "generic")
    exact: bool = True  # bit-identical to simulate() (False: within 1e-12 relative)

    def __len__(self) -> int:
        return len(self.results)

    def __getitem__(self, i: int) -> SimulationResult:
        return self.results[i]

    def __iter__(self) -> Iterator[SimulationResult]:
        return iter(self.results)

    @property
    def diverged(self) -> np.ndarray:
        """Per run: whether it stopped early (left the state bound or went non-finite)."""
        return np.array([r.diverged for r in self.results], dtype=bool)

    @property
    def t_diverged(self) -> np.ndarray:
        """Per run: the divergence time [s], NaN for a run that completed."""
        return np.array(
            [r.t_diverged if r.t_diverged is not None else math.nan for r in self.results]
        )

    @property
    def t(self) -> np.ndarray:
        """The sample times [s] of the longest run (every completed run has these)."""
        return max((r.t for r in self.results), key=len)

    def array(self, name: str) -> np.ndarray:
        """Series ``name`` (``"theta"``, a block signal, ...) of every run, shape
        ``(runs, samples, n)``; a diverged run's rows after its last sample are NaN."""
        t = self.t
        arrays = [r.series(name) for r in self.results]
        n = max(a.shape[1] for a in arrays)
        out = np.full((len(arrays), len(t), n), np.nan)
        for i, a in enumerate(arrays):
            out[i, : a.shape[0], : a.shape[1]] = a
        return out

    def to_dataframe(self) -> typing.Any:
        """A long pandas DataFrame: columns ``run``, ``t`` and those of
        :meth:`SimulationResult.to_dataframe`, one row per run and sample; units in
        ``df.attrs["units"]``."""
        import pandas as pd

        frames = []
        units: dict[str, str] = {"run": "", "t": "s"}
        for i, r in enumerate(self.results):
            df = r.to_dataframe()
            units.update(df.attrs["units"])
            df = df.reset_index()
            df.insert(0, "run", np.full(len(df), i, dtype=np.int64))
            frames.append(df)
        table = pd.concat(frames, ignore_index=True)
        table.attrs["units"] = units
        return table

    def to_parquet(self, path: str | os.PathLike, *, force: bool = False) -> None:
        """Write :meth:`to_dataframe` to a Parquet file, atomically.  ``path`` is checked
        first (``flexjoint._io.check_output_file``): an existing file that this method did
        not write is never replaced unless ``force``."""
        from flexjoint._io import atomic_write, check_output_file

        path = check_output_file(
            path, mark=BATCH_MARK, force=force, option="path", suffixes=("parquet",)
        )
        table = self.to_dataframe()
        table.attrs["generator"] = BATCH_MARK
        atomic_write(path, lambda tmp: table.to_parquet(tmp, index=False))


def simulate_batch(
    runs: Sequence[Mapping[str, typing.Any]],
    duration: float = 1.0,
    *,
    h: float = 1e-4,
    integrator: str = "rk4",
    log_every: int = 1,
    allow_native: bool = False,
    threads: int | None = None,
    batch_size: int = DEFAULT_BATCH_SIZE,
    exact: bool = True,
    **common: typing.Any,
) -> BatchResult:
    """Simulate many runs of one structure together.

    Parameters
    ----------
    runs : one mapping per run of the :func:`simulate` arguments that differ between runs
        (:data:`PER_RUN_KEYS`: ``robot``, ``controllers``, ``seed``, ``sensors``,
        ``reference``, ...); a key missing from a run is taken from ``common``
    duration, h, integrator, log_every, allow_native : as in :func:`simulate`, shared by
        every run
    threads : worker threads (default: every core); each runs one batch at a time with
        the GIL released
    batch_size : runs per call of the batched engine
    exact : True (the default): every run's samples are bit-identical to
        :func:`simulate`'s.  False: the SIMD lanes compute the Stribeck exponential with a
        vector ``exp`` of their own (within 1 ulp of libm's) on every machine (the exact
        mode has a bit-identical vector path only with glibc on a CPU with FMA); the
        samples then equal :func:`simulate`'s to about 1e-12 relative (of each series'
        largest magnitude), not bit for bit; the difference grows with the run's length
        (docs/engine.md, "Batches").  Plants outside the lanes are exact either way.
    **common : any of :data:`PER_RUN_KEYS`, for every run that does not set it

    Returns
    -------
    BatchResult
        A run that diverges does not raise: it stops alone, its result says so
        (``diverged``, ``t_diverged``, ``diverged_state``) and the others complete.

    Examples
    --------
    >>> from flexjoint.models import FlexibleJointRobot, InertiaLinks, Drive, Step
    >>> from flexjoint.sim import MotorPD
    >>> robots = [FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=b, K=2e4, D=17.0))
    ...           for b in (2.0, 2.3, 2.6)]
    >>> res = simulate_batch([{"robot": r} for r in robots], 2.0,
    ...                      controllers=MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0),
    ...                      reference=Step(0.1), log_every=20)
    >>> res.array("theta").shape
    (3, 1001, 1)
    """
    from flexjoint import _core

    if isinstance(runs, (str, bytes, Mapping)) or not isinstance(runs, Sequence):
        raise ParameterError("runs", runs, "a sequence of mappings (one per run)")
    if not runs:
        raise ParameterError("runs", runs, "at least one run")
    for key in common:
        if key not in PER_RUN_KEYS:
            raise ParameterError(
                key,
                common[key],
                "no such argument of simulate_batch (per-run arguments: "
                + ", ".join(PER_RUN_KEYS)
                + ")",
            )
    cpus = os.cpu_count() or 1
    threads = cpus if threads is None else check_int("threads", threads, 1, 4096)
    batch_size = check_int("batch_size", batch_size, 1, 2**20)
    if not isinstance(exact, (bool, np.bool_)):
        raise ParameterError("exact", exact, "True or False")
    exact = bool(exact)

    built: list[BuiltRun] = []
    for i, run in enumerate(runs):
        if not isinstance(run, Mapping):
            raise ParameterError(f"runs[{i}]", run, "a mapping of simulate() arguments")
        for key in run:
            if key not in PER_RUN_KEYS:
                raise ParameterError(
                    f"runs[{i}].{key}", run[key], "one of " + ", ".join(PER_RUN_KEYS)
                )
        args = {**_DEFAULTS, **common, **run}
        if "robot" not in args:
            raise ParameterError(f"runs[{i}].robot", None, "a FlexibleJointRobot")
        robot, controllers = args.pop("robot"), args.pop("controllers")
        try:
            setup = Experiment(
                duration=duration,
                h=h,
                integrator=integrator,
                log_every=log_every,
                raise_on_divergence=False,
                **args,
            )
            built.append(build_run(robot, controllers, setup, allow_native=allow_native))
        except ParameterError as e:
            if e.name in {"duration", "h", "integrator", "log_every", "allow_native"}:
                raise  # a shared argument: the same message as simulate()'s
            raise ParameterError(f"runs[{i}].{e.name}", e.value, e.expected) from e

    # Everything the call returns is held at once: the logs of all runs share one budget.
    budget = _max_log_bytes()
    total = sum(b.sim.log_bytes(b.duration) for b in built)
    if total > budget:
        raise ParameterError(
            "runs",
            len(built),
            f"runs whose logs fit the memory budget of {budget} bytes together: they need "
            f"{total:.4g} bytes (raise log_every, shorten the runs, run fewer at once or set "
            f"{_MAX_LOG_BYTES_ENV})",
        )

    # batches of runs with the same number of joints (the engine's structure), in order
    groups: dict[int, list[int]] = {}
    for i, b in enumerate(built):
        groups.setdefault(int(b.meta["n"]), []).append(i)
    batches = [
        idx[k : k + batch_size] for idx in groups.values() for k in range(0, len(idx), batch_size)
    ]

    def run_batch(indices: list[int]) -> tuple[list[int], list[dict], bool]:
        engine = _core.BatchSimulator([built[i].sim for i in indices], exact=exact)
        return indices, engine.run(built[indices[0]].duration), bool(engine.vectorised)

    logs: list[dict | None] = [None] * len(built)
    lanes = [False] * len(built)
    if threads == 1 or len(batches) == 1:
        done = map(run_batch, batches)
        for indices, ds, vec in done:
            for i, d in zip(indices, ds):
                logs[i], lanes[i] = d, vec
    else:
        with ThreadPoolExecutor(max_workers=min(threads, len(batches))) as pool:
            for indices, ds, vec in pool.map(run_batch, batches):
                for i, d in zip(indices, ds):
                    logs[i], lanes[i] = d, vec
    results = tuple(
        finish_run(typing.cast(dict, d), b, raise_on_divergence=False) for d, b in zip(logs, built)
    )
    return BatchResult(results, tuple(lanes), str(_core.batch_simd_path()), exact)


__all__ = ["simulate_batch", "BatchResult", "PER_RUN_KEYS", "SERIES"]
