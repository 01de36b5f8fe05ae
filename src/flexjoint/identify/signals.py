"""Excitation signals for identification experiments, sampled at the controller rate.

Each generator returns an :class:`Excitation`: the samples, the channel they drive
(``"feedforward"``: a motor torque [Nm]; ``"reference"``: a motor position set-point
[rad] for a position controller), a flexjoint :class:`~flexjoint.models.Table` signal
(:meth:`Excitation.signal`) and a CSV for a real drive (:meth:`Excitation.to_csv`).

- :func:`chirp` -- swept sine (linear or logarithmic sweep);
- :func:`multisine` -- periodic multisine with Schroeder phases (low crest factor);
- :func:`prbs` -- maximum-length pseudo-random binary sequence;
- :func:`plateaus` -- velocity plateaus, both signs, log-spaced speeds (friction map);
- :func:`torque_ramps` -- slow torque ramps, both signs (break-away);
- :func:`presliding` -- small-amplitude torque oscillation (LuGre pre-sliding).

Examples
--------
>>> e = multisine(f_min=0.1, f_max=10.0, amplitude=5.0, period=10.0, periods=2, Ts=1e-3)
>>> len(e), round(float(abs(e.y).max()), 6), e.channel
(20000, 5.0, 'feedforward')
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError, check_nonnegative, check_positive
from flexjoint.models.signals import Table

__all__ = [
    "Excitation",
    "KINDS",
    "MAX_SAMPLES",
    "TS_RANGE",
    "chirp",
    "multisine",
    "prbs",
    "plateaus",
    "torque_ramps",
    "presliding",
    "segment_windows",
]

#: the plan kinds (``flexjoint identify plan KIND``)
KINDS = ("chirp", "multisine", "prbs", "plateaus", "ramps", "presliding")
#: most samples an excitation may have (the plan's scenario holds every sample in its
#: TOML table: 10^6 samples are about 40 MB of text; 1000 s at 1 kHz)
MAX_SAMPLES = 1_000_000
#: the controller periods an experiment may be sampled at [s] (1 MHz to 1 Hz)
TS_RANGE = (1e-6, 1.0)
#: most repetitions (multisine periods, plateau levels, ramp repeats) of a plan
MAX_REPEATS = 1000


@dataclass(frozen=True)
class Excitation:
    """A sampled excitation.

    Attributes
    ----------
    kind : one of :data:`KINDS`
    t : sample times [s], ``t[k] = k Ts``
    y : values: motor torque [Nm] (``channel = "feedforward"``) or motor position
        set-point [rad] (``channel = "reference"``)
    channel : ``"feedforward"`` or ``"reference"``
    params : the generator's arguments
    segments : named time windows ``(name, t0, t1)`` of the experiment's parts
        (a plateau, a ramp), for the analysis and the plots
    """

    kind: str
    t: np.ndarray
    y: np.ndarray
    channel: str
    params: dict = field(default_factory=dict)
    segments: tuple = ()

    def __len__(self) -> int:
        return int(self.t.size)

    @property
    def Ts(self) -> float:
        return float(self.t[1] - self.t[0])

    @property
    def duration(self) -> float:
        return float(self.t[-1] + self.Ts)

    @property
    def column(self) -> str:
        """CSV column name: ``u`` (torque) or ``theta_d`` (position set-point)."""
        return "u" if self.channel == "feedforward" else "theta_d"

    def signal(self) -> Table:
        """The excitation as a flexjoint signal (piecewise linear through the samples;
        a controller ticking at ``Ts`` sees exactly the samples)."""
        return Table(self.t.tolist(), self.y.tolist())

    def to_csv(self, path: str | os.PathLike) -> None:
        """Write ``t [s]`` and ``u [Nm]`` or ``theta_d [rad]``, atomically."""
        from flexjoint._io import atomic_write

        unit = "Nm" if self.channel == "feedforward" else "rad"
        header = f"t [s],{self.column} [{unit}]\n"

        def write(tmp: str) -> None:
            with open(tmp, "w") as f:
                f.write(header)
                np.savetxt(f, np.c_[self.t, self.y], delimiter=",", fmt="%.10g")

        atomic_write(path, write)


def _ts(Ts: float) -> float:
    """``Ts`` checked against :data:`TS_RANGE`."""
    Ts = check_positive("Ts", Ts, "s")
    lo, hi = TS_RANGE
    if not lo <= Ts <= hi:
        raise ParameterError("Ts", Ts, f"a sample period in [{lo:g}, {hi:g}] [s]")
    return Ts


def _samples(name: str, value: float, seconds: float, Ts: float) -> int:
    """The number of samples of ``seconds`` at ``Ts``, or raise naming ``name`` if it
    passes :data:`MAX_SAMPLES` (checked before anything is allocated)."""
    n = round(seconds / Ts)
    if n > MAX_SAMPLES:
        raise ParameterError(
            name,
            value,
            f"at most {MAX_SAMPLES} samples of Ts = {Ts:g} s in all "
            f"(an experiment of at most {MAX_SAMPLES * Ts:g} s; this is {seconds:.6g} s)",
        )
    return int(n)


def _repeats(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_REPEATS:
        raise ParameterError(name, value, f"an integer in 1..{MAX_REPEATS}")
    return value


def _time(duration: float, Ts: float) -> np.ndarray:
    Ts = _ts(Ts)
    duration = check_positive("duration", duration, "s")
    n = _samples("duration", duration, duration, Ts)
    if n < 2:
        raise ParameterError("duration", duration, f"at least two samples of Ts = {Ts} s")
    return np.arange(n) * Ts


def _band(f_min: float, f_max: float, Ts: float) -> tuple[float, float]:
    f_min = check_positive("f_min", f_min, "Hz")
    f_max = check_positive("f_max", f_max, "Hz")
    if not f_max > f_min:
        raise ParameterError("f_max", f_max, f"a frequency above f_min = {f_min} [Hz]")
    if not f_max < 0.5 / Ts:
        raise ParameterError("f_max", f_max, f"a frequency below Nyquist 1/(2 Ts) = {0.5 / Ts} Hz")
    return f_min, f_max


def _fade(t: np.ndarray, fade: float) -> np.ndarray:
    """Raised-cosine fade-in and fade-out of ``fade`` seconds."""
    w = np.ones_like(t)
    if fade <= 0:
        return w
    T = t[-1]
    a = np.clip(t / fade, 0.0, 1.0)
    b = np.clip((T - t) / fade, 0.0, 1.0)
    return 0.5 * (1 - np.cos(np.pi * a)) * 0.5 * (1 - np.cos(np.pi * b))


def chirp(
    f_min: float,
    f_max: float,
    amplitude: float,
    duration: float,
    Ts: float,
    method: str = "logarithmic",
    fade: float = 0.5,
) -> Excitation:
    """Swept sine ``amplitude sin(phi(t))`` from ``f_min`` to ``f_max`` [Hz] over
    ``duration`` [s] (``method``: ``"linear"`` or ``"logarithmic"``), faded in and out
    over ``fade`` seconds.

    >>> e = chirp(0.5, 20.0, 2.0, 10.0, 1e-3)
    >>> e.kind, len(e), round(float(abs(e.y).max()), 2)
    ('chirp', 10000, 2.0)
    """
    from scipy.signal import chirp as _chirp

    t = _time(duration, Ts)
    f_min, f_max = _band(f_min, f_max, Ts)
    if method not in ("linear", "logarithmic"):
        raise ParameterError("method", method, "'linear' or 'logarithmic'")
    amplitude = check_positive("amplitude", amplitude)
    y = (
        amplitude
        * _fade(t, check_nonnegative("fade", fade, "s"))
        * _chirp(t, f_min, t[-1], f_max, method=method, phi=-90.0)
    )
    params = dict(f_min=f_min, f_max=f_max, amplitude=amplitude, method=method, fade=fade)
    return Excitation("chirp", t, y, "feedforward", params)


def multisine(
    f_min: float,
    f_max: float,
    amplitude: float,
    period: float,
    periods: int,
    Ts: float,
    spectrum: str = "flat",
) -> Excitation:
    """Periodic multisine: every harmonic ``k / period`` in ``[f_min, f_max]`` with
    Schroeder phases ``phi_k = -pi k (k - 1) / K`` (low crest factor), scaled to the
    peak ``amplitude``; ``periods`` repetitions (discard the first as a transient).

    ``spectrum``: ``"flat"`` (equal line amplitudes) or ``"velocity"`` (line amplitudes
    proportional to frequency: equal velocity amplitude on an inertia, which keeps the
    low-frequency lines from dominating the motion).
    """
    periods = _repeats("periods", periods)
    Ts = _ts(Ts)
    period = check_positive("period", period, "s")
    _samples("period", period, period, Ts)
    _samples("periods", periods, periods * round(period / Ts) * Ts, Ts)
    f_min, f_max = _band(f_min, f_max, Ts)
    amplitude = check_positive("amplitude", amplitude)
    if spectrum not in ("flat", "velocity"):
        raise ParameterError("spectrum", spectrum, "'flat' or 'velocity'")
    n_per = int(round(period / Ts))
    k = np.arange(int(math.ceil(f_min * period)), int(math.floor(f_max * period)) + 1)
    k = k[k >= 1]
    if k.size == 0:
        raise ParameterError("period", period, f"a period with a harmonic in [{f_min}, {f_max}] Hz")
    K = k.size
    phase = -np.pi * np.arange(1, K + 1) * np.arange(K) / K
    amp = np.ones(K) if spectrum == "flat" else k / k[0]
    tp = np.arange(n_per) * Ts
    one = np.zeros(n_per)
    for a, kk, ph in zip(amp, k, phase):
        one += a * np.cos(2 * np.pi * kk * tp / (n_per * Ts) + ph)
    one *= amplitude / np.max(np.abs(one))
    y = np.tile(one, periods)
    t = np.arange(y.size) * Ts
    params = dict(
        f_min=f_min,
        f_max=f_max,
        amplitude=amplitude,
        period=n_per * Ts,
        periods=periods,
        lines=int(K),
        spectrum=spectrum,
    )
    segs = tuple((f"period {i + 1}", i * n_per * Ts, (i + 1) * n_per * Ts) for i in range(periods))
    return Excitation("multisine", t, y, "feedforward", params, segs)


_TAPS = {5: (5, 3), 6: (6, 5), 7: (7, 6), 8: (8, 6, 5, 4), 9: (9, 5), 10: (10, 7), 11: (11, 9)}
_TAPS.update({12: (12, 11, 10, 4), 13: (13, 12, 11, 8), 14: (14, 13, 12, 2), 15: (15, 14)})


def prbs(
    amplitude: float, duration: float, Ts: float, order: int = 11, hold: int = 4, seed: int = 1
) -> Excitation:
    """Maximum-length PRBS (linear feedback shift register of ``order`` bits, period
    ``2**order - 1`` bits) of levels ``+-amplitude``, each bit held ``hold`` samples
    (flat spectrum up to about ``1 / (2.5 hold Ts)`` Hz).

    >>> e = prbs(1.0, 2.0, 1e-3, order=7, hold=2)
    >>> sorted(set(e.y.tolist())), len(e)
    ([-1.0, 1.0], 2000)
    """
    if order not in _TAPS:
        raise ParameterError("order", order, f"an integer in {min(_TAPS)}..{max(_TAPS)}")
    if not isinstance(hold, int) or hold < 1:
        raise ParameterError("hold", hold, "an integer >= 1 [samples]")
    amplitude = check_positive("amplitude", amplitude)
    t = _time(duration, Ts)
    state = (int(seed) % (2**order - 1)) + 1
    taps = _TAPS[order]
    nbits = int(math.ceil(t.size / hold))
    bits = np.empty(nbits)
    for i in range(nbits):
        bits[i] = 1.0 if state & 1 else -1.0
        fb = 0
        for tp in taps:
            fb ^= (state >> (tp - 1)) & 1
        state = ((state << 1) | fb) & (2**order - 1)
    y = amplitude * np.repeat(bits, hold)[: t.size]
    params = dict(amplitude=amplitude, order=order, hold=hold, seed=seed)
    return Excitation("prbs", t, y, "feedforward", params)


def _trapezoid_profile(
    levels: list[float], hold: float, accel: float, Ts: float, rest: float, travel: float = 0.0
) -> tuple[np.ndarray, np.ndarray, list]:
    """Position samples of a velocity profile: rest, then for each level a ramp to it at
    ``accel`` [rad/s^2], ``max(hold, travel/|v|)`` seconds at it, a ramp back to 0 and
    ``rest`` seconds."""
    pieces = []  # (duration, v_start, v_end)
    segs = []
    t = 0.0
    pieces.append((rest, 0.0, 0.0))
    t += rest
    for v in levels:
        tr = abs(v) / accel
        hold_v = max(hold, travel / abs(v)) if travel > 0 else hold
        pieces.append((tr, 0.0, v))
        t += tr
        segs.append((f"plateau {v:+.4g} rad/s", t, t + hold_v))
        pieces.append((hold_v, v, v))
        t += hold_v
        pieces.append((tr, v, 0.0))
        pieces.append((rest, 0.0, 0.0))
        t += tr + rest
    n = int(round(t / Ts))
    ts = np.arange(n) * Ts
    pos = np.zeros(n)
    t0, p0 = 0.0, 0.0
    edges = []
    for d, va, vb in pieces:
        edges.append((t0, d, va, vb, p0))
        p0 += 0.5 * (va + vb) * d
        t0 += d
    starts = np.array([e[0] for e in edges])
    idx = np.clip(np.searchsorted(starts, ts, side="right") - 1, 0, len(edges) - 1)
    for i, (ta, d, va, vb, pa) in enumerate(edges):
        k = idx == i
        s = ts[k] - ta
        acc = (vb - va) / d if d > 0 else 0.0
        pos[k] = pa + va * s + 0.5 * acc * s * s
    return ts, pos, segs


def plateaus(
    v_min: float,
    v_max: float,
    levels: int,
    hold: float,
    Ts: float,
    accel: float = 2.0,
    rest: float = 0.3,
    travel: float = 0.0,
) -> Excitation:
    """Motor position set-point with velocity plateaus at ``levels`` log-spaced speeds in
    ``[v_min, v_max]`` [rad/s], each run forwards then backwards (``+v``, ``-v``), held
    ``hold`` seconds or long enough to travel ``travel`` [rad] (the LuGre friction
    settles over a few bristle deflections ``f_s / sigma0``: give the slow plateaus a
    distance of ten or more), reached with acceleration ``accel`` [rad/s^2], separated by
    ``rest`` seconds at standstill.  Run under a stiff motor position controller (the
    plan uses a motor PD): at constant speed the motor torque minus the joint torque is
    the friction.

    >>> e = plateaus(0.01, 1.0, 3, 1.0, 1e-3)
    >>> e.channel, [s[0] for s in e.segments][:2]
    ('reference', ['plateau +0.01 rad/s', 'plateau -0.01 rad/s'])
    """
    v_min = check_positive("v_min", v_min, "rad/s")
    v_max = check_positive("v_max", v_max, "rad/s")
    if not v_max >= v_min:
        raise ParameterError("v_max", v_max, f"a speed >= v_min = {v_min} [rad/s]")
    levels = _repeats("levels", levels)
    hold = check_positive("hold", hold, "s")
    accel = check_positive("accel", accel, "rad/s^2")
    travel = check_nonnegative("travel", travel, "rad")
    rest = check_nonnegative("rest", rest, "s")
    Ts = _ts(Ts)
    speeds = np.geomspace(v_min, v_max, levels) if levels > 1 else np.array([v_min])
    seq = [s * sign for s in speeds for sign in (1.0, -1.0)]
    total = sum(
        2 * abs(v) / accel + rest + (max(hold, travel / abs(v)) if travel > 0 else hold)
        for v in seq
    )
    slow = travel > 0 and travel / v_min > hold  # the slowest plateau's travel sets its time
    _samples("travel" if slow else "hold", travel if slow else hold, rest + total, Ts)
    t, pos, segs = _trapezoid_profile(seq, hold, accel, Ts, rest, travel)
    params = dict(
        v_min=v_min, v_max=v_max, levels=levels, hold=hold, accel=accel, rest=rest, travel=travel
    )
    return Excitation("plateaus", t, pos, "reference", params, tuple(segs))


def torque_ramps(
    peak: float, ramp_time: float, Ts: float, repeats: int = 1, rest: float = 1.0
) -> Excitation:
    """Slow torque ramps ``0 -> +peak -> 0 -> -peak -> 0`` [Nm], each leg ``ramp_time``
    seconds, ``repeats`` times, with ``rest`` seconds of zero torque in between: the
    motor breaks away where the torque passes the static friction."""
    peak = check_positive("peak", peak, "Nm")
    ramp_time = check_positive("ramp_time", ramp_time, "s")
    rest = check_nonnegative("rest", rest, "s")
    repeats = _repeats("repeats", repeats)
    _samples("ramp_time", ramp_time, repeats * 2 * (2 * ramp_time + rest) + rest, _ts(Ts))
    knots_t, knots_y = [0.0], [0.0]
    segs = []
    t = 0.0
    for _ in range(repeats):
        for sign in (1.0, -1.0):
            t += rest
            knots_t.append(t)
            knots_y.append(0.0)
            segs.append((f"ramp {'+' if sign > 0 else '-'}", t, t + ramp_time))
            t += ramp_time
            knots_t.append(t)
            knots_y.append(sign * peak)
            t += ramp_time
            knots_t.append(t)
            knots_y.append(0.0)
    t += rest
    knots_t.append(t)
    knots_y.append(0.0)
    ts = _time(t, Ts)
    y = np.interp(ts, knots_t, knots_y)
    params = dict(peak=peak, ramp_time=ramp_time, repeats=repeats, rest=rest)
    return Excitation("ramps", ts, y, "feedforward", params, tuple(segs))


def presliding(
    amplitude: float,
    duration: float,
    Ts: float,
    freqs_hz: tuple[float, ...] = (0.5, 2.0, 6.0),
    fade: float = 1.0,
) -> Excitation:
    """Small torque oscillation: a sum of sines at ``freqs_hz`` whose peak is
    ``amplitude`` [Nm], faded in and out.  Keep ``amplitude`` well below the break-away
    torque (a third to a half of it): the motor then stays in pre-sliding, where the
    LuGre bristles act as a spring ``sigma0`` with damping ``sigma1``."""
    amplitude = check_positive("amplitude", amplitude, "Nm")
    t = _time(duration, Ts)
    if not freqs_hz:
        raise ParameterError("freqs_hz", freqs_hz, "at least one frequency [Hz]")
    y = np.zeros_like(t)
    for i, f in enumerate(freqs_hz):
        check_positive("freqs_hz", f, "Hz")
        y += np.sin(2 * np.pi * f * t + 0.7 * i)
    y *= _fade(t, check_nonnegative("fade", fade, "s"))
    y *= amplitude / max(float(np.max(np.abs(y))), 1e-300)
    params = dict(amplitude=amplitude, freqs_hz=list(freqs_hz), fade=fade)
    return Excitation("presliding", t, y, "feedforward", params, (("presliding", 0.0, t[-1]),))


def segment_windows(exc: Excitation, prefix: str) -> list[tuple[float, float]]:
    """The ``(t0, t1)`` windows of the segments whose name starts with ``prefix``."""
    return [(a, b) for name, a, b in exc.segments if name.startswith(prefix)]
