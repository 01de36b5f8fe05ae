"""Engines: run a list of tasks and yield one record per run, as runs finish.

``local``  a process pool over the cores of this machine (``concurrent.futures``;
           ``fork`` from a single-threaded process, else ``forkserver``).  A worker process that dies (killed, out of
           memory, crashed in native code) breaks the pool, whether a run's future or
           the next ``submit`` reports it: the records already computed are kept, the
           in-flight runs are retried on a fresh pool, up to ``max_attempts``; a run that
           still cannot finish is recorded as failed ("worker process died").
``dask``   a Dask distributed cluster: an existing scheduler (``scheduler="tcp://..."``)
           or a ``LocalCluster`` started here.  Dask itself reschedules the runs of a
           worker that dies; a run whose workers die too often (``KilledWorker``) is
           resubmitted, then recorded as failed after ``max_attempts``.

The sweep switches off the Dask workers' statistical profiler (see ``_no_profiler``).
The local engine keeps two runs in flight per worker; Dask's scheduler queues the rest.
Neither raises for a failing run: that is a record with status ``failed``.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Iterator, Sequence
from dataclasses import replace

from flexjoint.sweep.execute import RunTask, execute
from flexjoint.sweep.schema import SweepError

__all__ = ["ENGINES", "local_records", "dask_records", "default_workers"]

ENGINES = ("local", "dask")


# imported once in the forkserver (local) or up front on each Dask worker, so that workers
# start warm instead of each paying ~2 s of imports (python-control, scipy, the core)
PRELOAD = ("flexjoint.sweep.execute", "flexjoint.scenarios", "flexjoint.design", "flexjoint.sim")


def _warm() -> int:
    import importlib

    for m in PRELOAD:
        try:
            importlib.import_module(m)
        except ImportError:
            pass
    return os.getpid()


def _no_profiler(dask_worker=None) -> bool:
    """Stop a Dask worker's statistical profiler (a stack sample of every thread each 10 ms).

    A scenario run spends much of its time in Python (validation, filter design, metrics);
    sampling its deep stacks slowed runs by ~40 % here (0.50 s against 0.29 s a run).
    """
    stopped = False
    for name in ("profile", "profile-cycle"):
        pc = getattr(dask_worker, "periodic_callbacks", {}).get(name)
        if pc is not None:
            pc.stop()
            stopped = True
    return stopped


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _failed(task: RunTask, error: str) -> dict:
    return {
        "index": task.index,
        "cell": task.cell,
        "params": task.params,
        "variates": task.variates,
        "attempts": task.attempt,
        "worker": None,
        "status": "failed",
        "error": error,
        "diverged_t": None,
        "diverged_state": None,
        "metrics": {},
        "claims": {},
        "diverged": {},
        "elapsed_s": None,
    }


# ----------------------------------------------------------------------------- local ---
def _worker_init() -> None:
    """In each pool process: leave Ctrl-C to the parent, and exit if the parent dies."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    ppid = os.getppid()

    def watch():
        while True:
            time.sleep(0.25)
            if os.getppid() != ppid:  # re-parented: the sweep (or its forkserver) is gone
                os._exit(3)

    threading.Thread(target=watch, daemon=True, name="flexjoint-parent-watch").start()


def _mp_context():
    """``fork`` when this process runs a single thread (workers start warm, with every
    module and the loaded scenario already in memory); otherwise ``forkserver`` (forking a
    multi-threaded process is unsafe), which preloads :data:`PRELOAD` once."""
    import multiprocessing as mp

    if threading.active_count() == 1 and "fork" in mp.get_all_start_methods():
        return mp.get_context("fork")
    try:
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(list(PRELOAD))
        return ctx
    except ValueError:  # platforms without forkserver
        return mp.get_context("spawn")


_POLL_S = 1.0  # how often a wait for runs also checks that the pool is not broken


def _new_pool(workers: int):
    """A fresh process pool of ``workers`` processes (replaced in tests)."""
    from concurrent.futures import ProcessPoolExecutor

    return ProcessPoolExecutor(
        max_workers=workers, mp_context=_mp_context(), initializer=_worker_init
    )


def _submit_broken(ex, e: BaseException) -> bool:
    """Whether ``ex.submit`` raising ``e`` means that the pool broke.

    ``submit`` raises :class:`BrokenProcessPool` once the pool's manager thread has seen a
    worker die, which can happen between a run finishing and the next submit.  In a
    narrow window of that thread (it marks the pool broken, then shut down, without the
    lock ``submit`` takes) ``submit`` can instead raise ``RuntimeError("cannot schedule new
    futures after shutdown")``; this engine never shuts a pool down before it is done with
    it, so that error also means a broken pool.
    """
    from concurrent.futures.process import BrokenProcessPool

    return isinstance(e, BrokenProcessPool) or (
        isinstance(e, RuntimeError) and bool(getattr(ex, "_broken", False))
    )


def local_records(
    tasks: Sequence[RunTask], workers: int | None = None, *, max_attempts: int = 3
) -> Iterator[dict]:
    """Run ``tasks`` on a local process pool of ``workers`` processes; yield records.

    A broken pool, whether a future reports it or ``submit`` raises it, is handled the
    same way: every record already computed is yielded, the runs that were in flight on
    the broken pool are charged one attempt and run again on a fresh pool (or recorded as
    failed after ``max_attempts``), and the runs not yet submitted keep their attempt.
    """
    from concurrent.futures import FIRST_COMPLETED, wait
    from concurrent.futures.process import BrokenProcessPool

    workers = workers or default_workers()
    pending = deque(tasks)
    window = 2 * workers
    while pending:
        ex = _new_pool(workers)
        inflight: dict = {}
        clean = False
        try:
            broken = False
            while (pending or inflight) and not broken:
                while pending and len(inflight) < window:
                    try:
                        f = ex.submit(execute, pending[0])
                    except (BrokenProcessPool, RuntimeError) as e:
                        if not _submit_broken(ex, e):
                            raise
                        broken = True  # pending[0] was never submitted: not charged
                        break
                    inflight[f] = pending.popleft()
                if broken:
                    break
                done, _ = wait(list(inflight), timeout=_POLL_S, return_when=FIRST_COMPLETED)
                if not done:
                    # a pool marked broken that left a future unresolved (CPython marks it
                    # broken, then fails its futures, without the lock submit() holds: a
                    # submit in between leaves one that nothing will resolve)
                    broken = bool(getattr(ex, "_broken", False))
                    continue
                for f in done:
                    t = inflight.pop(f)
                    try:
                        rec = f.result()
                    except BrokenProcessPool:
                        broken = True
                        inflight[f] = t  # retried below with the others in flight
                        continue
                    except Exception as e:  # e.g. a runner that cannot be pickled
                        rec = _failed(t, f"{type(e).__name__}: {e}".splitlines()[0])
                    yield rec
            if broken:
                # Once the pool is marked broken no future gets a result any more, and
                # those that got one before keep it: yield them (runs that finished
                # after the wait above), then retry the runs that lost their pool.
                lost = []
                for f, t in list(inflight.items()):
                    if not f.done() or f.cancelled():
                        lost.append(t)  # unresolved: lost with the pool
                        continue
                    exc = f.exception()
                    if isinstance(exc, BrokenProcessPool):
                        lost.append(t)
                        continue
                    del inflight[f]
                    yield (
                        f.result()
                        if exc is None
                        else _failed(t, f"{type(exc).__name__}: {exc}".splitlines()[0])
                    )
                for t in sorted(lost, key=lambda t: t.index, reverse=True):
                    if t.attempt >= max_attempts:
                        yield _failed(t, f"worker process died ({t.attempt} attempts)")
                    else:
                        pending.appendleft(replace(t, attempt=t.attempt + 1))
                inflight.clear()
            clean = not broken
        finally:
            if clean:
                ex.shutdown(wait=True)
            else:  # broken pool, Ctrl-C or the consumer stopped: do not wait for runs
                procs = list((getattr(ex, "_processes", None) or {}).values())
                ex.shutdown(wait=False, cancel_futures=True)
                for p in procs:
                    if p.is_alive():
                        p.terminate()


# ------------------------------------------------------------------------------ dask ---
def _connect(scheduler: str | None, workers: int | None):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise SweepError(
            "--engine", "dask", "an installed dask[distributed] (pip install 'flexjoint[dask]')"
        ) from None
    if scheduler:
        try:
            return Client(scheduler, timeout="5s", set_as_default=False), None
        except (OSError, TimeoutError, ValueError, TypeError) as e:
            reason = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise SweepError(
                "--scheduler", scheduler, f"a reachable Dask scheduler address ({reason})"
            ) from None
    import dask

    with dask.config.set({"distributed.worker.profile.enabled": False}):  # see _no_profiler
        cluster = LocalCluster(
            n_workers=workers or default_workers(),
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
    return Client(cluster, set_as_default=False), cluster


def dask_records(
    tasks: Sequence[RunTask],
    workers: int | None = None,
    *,
    scheduler: str | None = None,
    key_prefix: str = "flexjoint-run",
    max_attempts: int = 3,
) -> Iterator[dict]:
    """Run ``tasks`` on a Dask cluster; yield records as runs finish."""
    from concurrent.futures import CancelledError

    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    client, cluster = _connect(scheduler, workers)
    try:
        nonce = f"{os.getpid()}-{time.time_ns()}"
        try:
            client.run(_warm)
            client.run(_no_profiler)
        except Exception:  # both are optimisations only
            pass

        def submit(t: RunTask):
            return client.submit(
                execute, t, pure=False, key=f"{key_prefix}-{nonce}-{t.index}-{t.attempt}"
            )

        by_key = {}
        futures = []
        for t in tasks:
            f = submit(t)
            by_key[f.key] = t
            futures.append(f)
        ac = as_completed(futures, loop=client.loop)
        for f in ac:
            t = by_key.pop(f.key)
            # Ask the future itself, not its status: a run that finished can lose its result
            # (its worker died since) and is then recomputed, so its status may be "lost" or
            # "pending" here, and result() waits for the recomputation (and raises what
            # that raises, e.g. KilledWorker).
            try:
                rec = f.result()
            except CancelledError:
                raise SweepError(
                    "--scheduler",
                    scheduler or "LocalCluster",
                    "a cluster that stays up (run cancelled: lost the scheduler; "
                    "run the same command again to resume)",
                ) from None
            except KilledWorker:
                if t.attempt < max_attempts:
                    nt = replace(t, attempt=t.attempt + 1)
                    nf = submit(nt)
                    by_key[nf.key] = nt
                    ac.add(nf)
                    f.release()
                    continue
                rec = _failed(t, f"worker process died ({t.attempt} attempts)")
            except Exception as exc:  # e.g. a runner that cannot be pickled
                rec = _failed(t, f"{type(exc).__name__}: {exc}".splitlines()[0])
            f.release()
            yield rec
    finally:
        try:
            client.close()
        finally:
            if cluster is not None:
                cluster.close()
