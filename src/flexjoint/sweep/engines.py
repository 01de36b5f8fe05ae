"""Engines: run a list of tasks and yield one record per run, as runs finish.

``threads`` a pool of threads in the driving process, each executing one batch at a
           time (the batched engine releases the GIL while it simulates; loading,
           designs and metrics take the GIL, ~10 % of a run).  No process to start, no
           pickling; a crash in native code would end the sweep (the records on disk
           stay), so code flexjoint did not write runs on ``processes`` instead
           (:func:`local_engine`).
``processes`` worker processes on this machine (``fork`` from a single-threaded process,
           else ``forkserver``), each with a pipe of its own, that announce each run they
           start.  A worker that dies (killed, out of memory, crashed in native code)
           is charged exactly the run it was executing: that run is retried, up to
           ``max_attempts``, then recorded as failed ("worker process died (SIGSEGV; 3
           attempts)"); the runs queued behind it are re-queued as they were, the other
           workers go on, and a fresh process replaces the dead one.
``dask``    a Dask distributed cluster: an existing scheduler (``scheduler="tcp://..."``)
           or a ``LocalCluster`` started here.  Each run announces its start on the
           scheduler's event log; a run that comes back with ``KilledWorker`` is charged
           an attempt only if it was executing on a worker that died, else resubmitted
           as it was (it was only queued there).  On the LocalCluster started here
           ``allowed-failures`` is 0, so each death is decided that way at once; an
           existing scheduler first reschedules per its own setting (default 3).

Runs of the default scenario runner travel in batches (:data:`BATCH_RUNS` runs: what a
thread takes at a time, one message to a worker process, one Dask task), their
simulations run together in the batched engine; a worker process that dies in a batch
charges none of its runs, which then run alone.  The sweep switches off the Dask
workers' statistical profiler (see ``_no_profiler``).  The process pool sends two runs
ahead to each worker; Dask's scheduler queues the rest.  No engine raises for a failing
run: that is a record with status ``failed``.
"""

from __future__ import annotations

import itertools
import logging
import os
import pickle
import signal
import threading
import time
from collections import deque
from collections.abc import Iterator, Sequence
from dataclasses import replace

from flexjoint.errors import exit_text
from flexjoint.sweep.execute import RunTask, batchable, execute, execute_batch, new_record
from flexjoint.sweep.interrupt import critical
from flexjoint.sweep.schema import SweepError

__all__ = [
    "ENGINES",
    "local_engine",
    "thread_records",
    "local_records",
    "dask_records",
    "default_workers",
]

#: ``local`` is ``threads`` or ``processes``, chosen by :func:`local_engine`
ENGINES = ("local", "threads", "processes", "dask")


def local_engine(*, custom_runner: bool, allow_native: bool) -> str:
    """The engine ``local`` stands for: ``processes`` when the sweep may run code that
    flexjoint did not write -- a custom runner, or compiled controllers (a user's shared
    object, allowed by ``allow_native``) -- so that a crash costs one run, not the sweep;
    ``threads`` otherwise."""
    return "processes" if custom_runner or allow_native else "threads"


# imported once in the forkserver (processes) or up front on each Dask worker, so that workers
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
    """The record of a run that failed outside a worker's run (``error``: one line)."""
    record = new_record(task)
    record.update(worker=None, status="failed", error=error, elapsed_s=None)
    return record


# --------------------------------------------------------------------------- threads ---
_POLL_S = 0.2  # how often the driver's wait for records looks up (signals arrive anyway)


def thread_records(
    tasks: Sequence[RunTask],
    workers: int | None = None,
    *,
    batch_runs: int | None = None,
) -> Iterator[dict]:
    """Run ``tasks`` on ``workers`` threads of this process; yield records as batches end.

    Each thread takes the next batch of runs (:func:`_next_batch`, up to ``batch_runs``,
    default :data:`BATCH_RUNS`) from a shared queue and executes it
    (:func:`~flexjoint.sweep.execute.execute_batch`); the records come back to the
    calling thread, which alone yields them (the driver persists each one).  Runs are
    ordered as on the process pool; a record's ``worker`` is ``host:pid/t<k>``.

    Closing the generator (the consumer stopped, Ctrl-C or SIGTERM in the calling
    thread) lets no thread start another batch and waits for the batches being computed
    (a thread in native code cannot be stopped): their records are dropped, so the runs
    persisted are exactly the ones yielded, and the dropped ones run on resume.
    """
    import queue

    if not tasks:
        return
    n = max(1, min(workers or default_workers(), len(tasks)))
    pending = deque(tasks)
    batch_runs = max(1, BATCH_RUNS if batch_runs is None else int(batch_runs))
    take = threading.Lock()
    stop = threading.Event()
    out: queue.SimpleQueue = queue.SimpleQueue()  # lists of records; None: a thread ended

    def work(k: int) -> None:
        try:
            while not stop.is_set():
                with take:
                    if not pending:
                        return
                    batch = _next_batch(pending, set(), batch_runs)
                try:
                    recs = execute_batch(batch) if len(batch) > 1 else [execute(batch[0])]
                except BaseException as e:  # (execute records its errors; this is a bug)
                    why = f"{type(e).__name__}: {e}".splitlines()[0]
                    recs = [_failed(t, why) for t in batch]
                for r in recs:
                    if r.get("worker"):
                        r["worker"] = f"{r['worker']}/t{k}"
                out.put(recs)
        finally:
            out.put(None)

    pool = [
        threading.Thread(target=work, args=(k,), name=f"flexjoint-sweep-t{k}") for k in range(n)
    ]
    try:
        for t in pool:
            t.start()
        running = n
        while running:
            try:
                item = out.get(timeout=_POLL_S)
            except queue.Empty:
                continue
            if item is None:
                running -= 1
                continue
            yield from item
    finally:
        stop.set()
        with critical():  # (a signal meanwhile is raised once they are joined)
            for t in pool:
                if t.ident is not None:  # started
                    t.join()


# ------------------------------------------------------------------------- processes ---
def _worker_init() -> None:
    """In each worker process: leave Ctrl-C and SIGTERM handling to the parent (which
    stops the workers itself), and exit if the parent dies."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    ppid = os.getppid()

    def watch():
        while True:
            time.sleep(0.25)
            if os.getppid() != ppid:  # re-parented: the sweep (or its forkserver) is gone
                os._exit(3)

    threading.Thread(target=watch, daemon=True, name="flexjoint-parent-watch").start()


def _worker_main(conn) -> None:
    """A worker process: runs the tasks it receives on ``conn``, one at a time, in order;
    a task is one run, or a batch (a list) of runs executed together
    (:func:`~flexjoint.sweep.execute.execute_batch`).

    Before each task it sends ``("start", index)`` (of its first run), after it one
    ``("done", record)`` per run; so the driver knows, at any moment, the task this
    process is executing.  ``None`` (or the driver's end closing) ends the process."""
    _worker_init()
    while True:
        try:
            data = conn.recv_bytes()
        except (EOFError, OSError):
            return
        try:
            task = pickle.loads(data)
        except Exception as e:  # e.g. a runner's module that this process cannot import
            conn.send(("error", f"{type(e).__name__}: {e}".splitlines()[0]))
            continue
        if task is None:
            return
        batch = task if isinstance(task, list) else [task]
        conn.send(("start", batch[0].index))
        recs = execute_batch(batch) if len(batch) > 1 else [execute(batch[0])]
        for t, rec in zip(batch, recs):
            try:
                conn.send(("done", rec))
            except Exception as e:  # a record that cannot be pickled (a runner's odd values)
                conn.send(("done", _failed(t, f"{type(e).__name__}: {e}".splitlines()[0])))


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


_DEPTH = 2  # runs sent ahead to each worker: the next one starts as soon as one ends
_JOIN_S = 5.0  # how long a worker may take to leave once told to


class _Worker:
    """One worker process, its end of the pipe, and the runs sent to it (in order)."""

    def __init__(self, ctx) -> None:
        parent, child = ctx.Pipe(duplex=True)
        self.proc = ctx.Process(target=_worker_main, args=(child,), name="flexjoint-sweep-worker")
        self.proc.start()
        child.close()  # only the worker holds its end: its death closes the pipe
        self.conn = parent
        # tasks sent (each a batch of one run or more) whose runs have not all returned,
        # oldest first; a batch loses its runs as their records arrive
        self.sent: deque[list[RunTask]] = deque()
        self.batched: set[int] = set()  # runs sent to it in a batch of more than one
        self.running = False  # whether sent[0] has announced its start
        self.ever_started = False
        self.gone = False  # a send failed: nothing more is sent to it

    def send(self, task: RunTask | list[RunTask]) -> None:
        """Send one run, or a batch (a list) of runs executed together."""
        data = pickle.dumps(task)  # raises here, before anything is written
        self.conn.send_bytes(data)
        batch = list(task) if isinstance(task, list) else [task]
        self.sent.append(batch)
        if len(batch) > 1:
            self.batched.update(t.index for t in batch)

    def messages(self) -> Iterator[tuple]:
        """Every whole message the worker has written so far (without blocking)."""
        while True:
            try:
                if not self.conn.poll(0):
                    return
                yield self.conn.recv()
            except (EOFError, OSError):  # dead: its last message may be cut short
                return

    def stop(self, *, now: bool) -> None:
        if not now:
            try:
                self.conn.send_bytes(pickle.dumps(None))
            except OSError:
                now = True
        if not now:
            self.proc.join(_JOIN_S)
        if self.proc.is_alive():
            self.proc.terminate()
            self.proc.join(_JOIN_S)
            if self.proc.is_alive():
                self.proc.kill()
                self.proc.join()
        self.conn.close()


#: runs of the default scenario runner sent to a worker as one batch (their simulations
#: share the batched engine's calls); a custom runner's runs go one by one
BATCH_RUNS = 4


def _next_batch(pending: deque, solo: set, batch_runs: int) -> list[RunTask]:
    """The next task for a worker: the first pending run, with the runs after it that may
    share its batch (batchable, not to be run alone), up to ``batch_runs``."""
    first = pending.popleft()
    batch = [first]
    if first.index in solo or not batchable(first):
        return batch
    while (
        pending
        and len(batch) < batch_runs
        and pending[0].index not in solo
        and batchable(pending[0])
        and pending[0].allow_native == first.allow_native
    ):
        batch.append(pending.popleft())
    return batch


def local_records(
    tasks: Sequence[RunTask],
    workers: int | None = None,
    *,
    max_attempts: int = 3,
    batch_runs: int | None = None,
) -> Iterator[dict]:
    """Run ``tasks`` on ``workers`` local worker processes; yield records as runs finish.

    Each worker is a process of its own with its own pipe, and announces each run it
    starts; so when a worker dies (killed, out of memory, a crash in native code), the
    run it was executing is known exactly.  That run alone is charged one attempt and run
    again (or recorded as failed after ``max_attempts``); the runs queued behind it go
    back to the queue as they were, the other workers are not disturbed, and a fresh
    process takes the dead one's place.  Closing the generator (the consumer stopped,
    Ctrl-C) stops every worker before it returns.

    Runs of the default scenario runner go to a worker in batches of up to
    ``batch_runs`` (default :data:`BATCH_RUNS`; :func:`~flexjoint.sweep.execute.execute_batch`); each run's record is
    sent and persisted as it is made.  A worker that dies during a batch of more than one
    run is charged nothing: the batch's runs without a record go back to the queue to run
    alone, so that the run that kills a worker is found and charged exactly as above.
    """
    from multiprocessing.connection import wait

    if not tasks:
        return
    n = max(1, min(workers or default_workers(), len(tasks)))
    pending = deque(tasks)
    solo: set[int] = set()  # runs of a batch whose worker died: they run alone from now
    batch_runs = max(1, BATCH_RUNS if batch_runs is None else int(batch_runs))
    ctx = _mp_context()
    pool: list[_Worker] = []
    idle_deaths = 0  # workers in a row that died before starting any run
    clean = False
    try:
        for _ in range(n):
            with critical():  # (a process started is a process in ``pool``)
                pool.append(_Worker(ctx))
        while pending or any(w.sent for w in pool):
            for depth in range(1, _DEPTH + 1):  # one run to each idle worker first
                for w in pool:
                    if not pending or len(w.sent) >= depth or w.gone:
                        continue
                    batch = _next_batch(pending, solo, batch_runs)
                    try:
                        w.send(batch if len(batch) > 1 else batch[0])
                    except OSError:
                        # the worker's end is closed: it is dying, though is_alive() may
                        # not say so yet (forkserver reports exits late); its sentinel
                        # will, and its death is handled below like any other
                        pending.extendleft(reversed(batch))
                        w.gone = True
                        w.proc.terminate()
                    except Exception as e:  # e.g. a runner that cannot be pickled
                        for t in batch:
                            yield _failed(t, f"{type(e).__name__}: {e}".splitlines()[0])
            if not pending and not any(w.sent for w in pool):
                break  # (the last runs could not be sent)
            by_fd = {}
            for w in pool:
                by_fd[w.conn] = w
                by_fd[w.proc.sentinel] = w
            ready = {by_fd[x] for x in wait(list(by_fd))}
            for w in [w for w in pool if w in ready]:
                # alive or not before reading: a dead worker's pipe holds all it wrote
                alive = w.proc.is_alive()
                for msg in w.messages():
                    if msg[0] == "start":
                        w.running = w.ever_started = True
                    elif msg[0] == "done":
                        rec = msg[1]
                        head = w.sent[0]
                        at = next((k for k, t in enumerate(head) if t.index == rec["index"]), 0)
                        head.pop(at)
                        if not head:
                            w.sent.popleft()
                            w.running = False
                        yield rec
                    else:  # "error": a task the worker could not read
                        w.running = False
                        for t in w.sent.popleft():
                            yield _failed(t, msg[1])
                if alive:
                    continue
                w.proc.join()
                how = exit_text(w.proc.exitcode)
                lost = list(w.sent)
                culprit = lost.pop(0) if w.running else None
                # not started: as they were
                pending.extendleft(reversed([t for b in lost for t in b]))
                if culprit is not None and culprit[0].index in w.batched:
                    # died during a batch (computing it or sending its records): which
                    # run killed it is not known, so none is charged; each of its runs
                    # without a record runs alone from now on
                    solo.update(t.index for t in culprit)
                    pending.extendleft(reversed(culprit))
                    idle_deaths = 0
                elif culprit is not None:
                    t = culprit[0]
                    if t.attempt >= max_attempts:
                        yield _failed(t, f"worker process died ({how}; {t.attempt} attempts)")
                    else:
                        pending.appendleft(replace(t, attempt=t.attempt + 1))
                    idle_deaths = 0
                elif not w.ever_started:
                    idle_deaths += 1
                w.sent.clear()
                w.conn.close()
                pool.remove(w)
                if idle_deaths >= max_attempts * n:
                    # workers die before they run anything (a broken environment): say
                    # so in every remaining record rather than start processes forever
                    while pending:
                        yield _failed(
                            pending.popleft(),
                            f"worker process died before its first run ({how}; "
                            f"{idle_deaths} processes)",
                        )
                elif pending:
                    with critical():
                        pool.append(_Worker(ctx))
        clean = True
    finally:
        with critical():  # Ctrl-C: every worker is stopped before the table is written
            for w in pool:
                w.stop(now=not clean)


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

    # allowed-failures 0: the first death of a worker fails the runs it held at once
    # (KilledWorker), and dask_records, which knows the run it was executing, decides
    config = {
        "distributed.worker.profile.enabled": False,
        "distributed.scheduler.allowed-failures": 0,
    }
    with dask.config.set(config):  # (profiler: see _no_profiler)
        cluster = LocalCluster(
            n_workers=workers or default_workers(),
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
    return Client(cluster, set_as_default=False), cluster


def _dask_execute(task: RunTask | list[RunTask], key: str, topic: str) -> dict | list[dict]:
    """:func:`execute` (or, for a batch, :func:`execute_batch`) on a Dask worker, after
    announcing ``key`` on the scheduler's event log ``topic`` (a synchronous call: the
    announcement is stored before the run starts)."""
    try:
        from distributed import get_client, get_worker

        w = get_worker()
        msg = {"key": key, "worker": w.id, "threads": w.state.nthreads}
        get_client().log_event(topic, msg)
    except Exception:  # without it, a death is attributed as Dask does (see dask_records)
        pass
    return execute_batch(task) if isinstance(task, list) else execute(task)


def _lost_scheduler(scheduler: str | None) -> SweepError:
    """The error of a sweep whose Dask futures were cancelled (the scheduler went away)."""
    return SweepError(
        "--scheduler",
        scheduler or "LocalCluster",
        "a cluster that stays up (run cancelled: lost the scheduler; "
        "run the same command again to resume)",
    )


def _died_running(client, topic: str, key: str) -> bool:
    """Whether ``key`` was executing on a worker that has left the cluster since: among
    the last runs that worker announced (as many as it has threads; one thread: the run
    it started last, which a worker that dies while running one was still running)."""
    try:
        alive = {w.get("id") for w in client.scheduler_info(n_workers=-1)["workers"].values()}
        started: dict[str, list[dict]] = {}
        for _, msg in client.get_events(topic):
            started.setdefault(msg.get("worker"), []).append(msg)
    except Exception:  # no answer: charge it, as Dask would
        return True
    for worker, msgs in started.items():
        if worker in alive:
            continue
        last = msgs[-max(1, int(msgs[-1].get("threads") or 1)) :]
        if any(m.get("key") == key for m in last):
            return True
    return False


def dask_records(
    tasks: Sequence[RunTask],
    workers: int | None = None,
    *,
    scheduler: str | None = None,
    key_prefix: str = "flexjoint-run",
    max_attempts: int = 3,
) -> Iterator[dict]:
    """Run ``tasks`` on a Dask cluster; yield records as runs finish.

    Each run announces its start on the scheduler's event log.  A run that comes back
    with ``KilledWorker`` is charged one attempt only if it was executing on a worker that
    died (the culprit); a run that was merely assigned to that worker (queued behind the
    culprit) is resubmitted as it was (at most ``3 * max_attempts`` times, then charged).

    Runs of the default scenario runner go as one task per batch of up to
    :data:`BATCH_RUNS` runs (:func:`~flexjoint.sweep.execute.execute_batch`).  A batch
    that comes back with ``KilledWorker`` charges no run: each of its runs is submitted
    again alone, so a run that kills its worker is found and charged as above.
    """
    from concurrent.futures import CancelledError

    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    client, cluster = _connect(scheduler, workers)
    try:
        nonce = f"{os.getpid()}-{time.time_ns()}"
        topic = f"flexjoint-start-{nonce}"
        try:
            client.run(_warm)
            client.run(_no_profiler)
        except Exception:  # both are optimisations only
            pass
        seq = itertools.count()
        spared: dict[int, int] = {}  # index -> resubmissions without an attempt charged

        def submit(batch: list[RunTask]):
            t = batch[0]
            key = f"{key_prefix}-{nonce}-{t.index}-{t.attempt}-{next(seq)}"
            arg = batch if len(batch) > 1 else t
            return client.submit(_dask_execute, arg, key, topic, pure=False, key=key)

        by_key: dict = {}
        futures = []
        queue = deque(tasks)
        while queue:
            batch = _next_batch(queue, set(), BATCH_RUNS)
            f = submit(batch)
            by_key[f.key] = batch
            futures.append(f)
        ac = as_completed(futures, loop=client.loop)
        for f in ac:
            batch = by_key.pop(f.key)
            if len(batch) > 1:
                try:
                    recs = f.result()
                except CancelledError:
                    raise _lost_scheduler(scheduler) from None
                except KilledWorker:
                    # which run of the batch killed its worker is not known: none is
                    # charged, each runs again alone
                    for t in batch:
                        nf = submit([t])
                        by_key[nf.key] = [t]
                        ac.add(nf)
                    f.release()
                    continue
                except Exception as exc:  # e.g. a batch that cannot be pickled
                    recs = [
                        _failed(t, f"{type(exc).__name__}: {exc}".splitlines()[0]) for t in batch
                    ]
                f.release()
                yield from recs
                continue
            t = batch[0]
            # Ask the future itself, not its status: a run that finished can lose its result
            # (its worker died since) and is then recomputed, so its status may be "lost" or
            # "pending" here, and result() waits for the recomputation (and raises what
            # that raises, e.g. KilledWorker).
            try:
                rec = f.result()
            except CancelledError:
                raise _lost_scheduler(scheduler) from None
            except KilledWorker:
                charged = _died_running(client, topic, f.key)
                if not charged and spared.get(t.index, 0) < 3 * max_attempts:
                    spared[t.index] = spared.get(t.index, 0) + 1
                    nt = t  # queued behind the culprit: not its failure
                elif t.attempt < max_attempts:
                    nt = replace(t, attempt=t.attempt + 1)
                else:
                    nt = None
                if nt is not None:
                    nf = submit([nt])
                    by_key[nf.key] = [nt]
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
