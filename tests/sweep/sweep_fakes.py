"""A small pure runner for testing the sweep machinery alone (not used end to end)."""

import time


def analytic_runner(scenario, overrides):
    """metrics of a 'plant' a, b: fails for a > 1.8, diverges for b > 0.9."""
    a = float(overrides.get("a", 1.0))
    b = float(overrides.get("b", 0.0))
    delay = float(overrides.get("delay", 0.0))
    if delay:
        time.sleep(delay)
    if a > 1.8:
        raise ValueError(f"a: got {a}, expected <= 1.8")
    diverged = {"v": {"t": 1.5, "state": "q[0] = nan"}} if b > 0.9 else {}
    return {
        "metrics": {"v.prod": a * b, "v.sum": a + b},
        "claims": [{"scenario": scenario, "claim": "positive", "holds": a * b > 0}],
        "diverged": diverged,
    }


def crashing_runner(scenario, overrides):
    """``analytic_runner``, except that the worker process dies in the run whose ``a``
    equals ``crash_at``, while the file ``crash_file`` exists (``crash_once``: the file
    is removed first, so only the first attempt dies); each death adds a line to
    ``crash_file + ".deaths"``.  ``how``: ``exit`` (os._exit),
    ``segv`` (SIGSEGV, as a crash in native code) or ``kill`` (SIGKILL, as the OOM killer)."""
    import os
    import signal

    path = overrides.get("crash_file")
    if float(overrides.get("a", 1.0)) == float(overrides.get("crash_at", -1)) and path:
        if os.path.exists(path):
            if overrides.get("crash_once"):
                os.unlink(path)
            with open(path + ".deaths", "a") as fh:  # one line per death
                fh.write(f"{os.getpid()}\n")
            how = overrides.get("how", "exit")
            if how == "exit":
                os._exit(7)
            import faulthandler

            faulthandler.disable()  # (pytest's, inherited: no stack dump of this crash)
            os.kill(os.getpid(), signal.SIGSEGV if how == "segv" else signal.SIGKILL)
            time.sleep(10)  # (the signal is delivered before this ends)
    return analytic_runner(
        scenario, {k: overrides[k] for k in ("a", "b", "delay") if k in overrides}
    )


def kim_short_sweep(name: str, title: str, runs: int, seed: int, extra: str = "") -> str:
    """The sweep file of the end-to-end tests: kim2014-testbed shortened to 12 s (its
    metric windows moved inside), Q's time constant on a grid and the Coulomb friction
    drawn, plus ``extra`` (more ``[[vary]]`` tables)."""
    return f"""
name = "{name}"
title = "{title}"
scenario = "kim2014-testbed"
runs = {runs}
seed = {seed}

[overrides]
duration = 12.0
"metrics.realised_stiffness_neg.window" = [7.5, 9.0]
"metrics.residual_after_unload.window" = [11.5, 12.0]
"metrics.final_residual.window" = [11.0, 12.0]
"metrics.follow_error_rms.window" = [0.0, 12.0]

[[vary]]
field = "variants.dob.controllers.0.tau"
grid = [0.003, 0.01]

[[vary]]
field = "friction.f_c"
also = ["friction.f_s"]
dist = "uniform"
low = -0.5
high = 1.0
mode = "relative"
{extra}"""


def interrupt_after(runs: int):
    """``(on_record, got)``: an ``on_record`` callback that keeps each record's run index
    in ``got`` and raises KeyboardInterrupt once ``runs`` records have come (a Ctrl-C
    between two records)."""
    got: list[int] = []

    def on_record(rec):
        got.append(rec["index"])
        if len(got) == runs:
            raise KeyboardInterrupt

    return on_record, got


def signal_on_write(monkeypatch, sig: int, nth: int = 3) -> None:
    """Send this process ``sig`` the moment the ``nth`` record file of a sweep is in
    place (inside ``RunStore.write``, the window where an exception would keep the record
    out of the table)."""
    import os

    from flexjoint.sweep.store import RunStore

    real_write = RunStore.write
    written = []

    def write_then_signal(self, record):
        stored = real_write(self, record)
        written.append(record["index"])
        if len(written) == nth:
            os.kill(os.getpid(), sig)  # handled at the next bytecode: still inside write
        return stored

    monkeypatch.setattr(RunStore, "write", write_then_signal)
