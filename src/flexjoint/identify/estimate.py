"""``identify(data, model)``: one entry point for every model of the toolkit.

=============  ===============================================  =========================
model          what                                             parameters
=============  ===============================================  =========================
``motor``      Kim & Chung's nominal motor ``1/(Bn s^2 + Dn s)``  ``Bn``, ``Dn``
               from ``u - tau_s`` to ``theta``
``stick``      Lee & Jung's ``b/(s^2 - a)`` (closed-loop data)  ``b``, ``a``
``tf``         a general ``num/den`` of given orders             ``a<k>``, ``b<k>``
``joint``      joint stiffness and damping                      ``K``, ``D``
``friction``   static map from plateaus, LuGre pre-sliding;     ``f_c``, ``f_s``, ``v_s``,
               without plateaus a fit over the log's own        ``f_v``, ``f_l``,
               motion (with a torque ``bias``)                  ``sigma0``, ``sigma1``,
                                                                ``bias``
=============  ===============================================  =========================

Uneven (jittered) time stamps are kept for the friction fit from motion, which works
at the actual stamps; the other estimators take the log resampled to an even step
(:meth:`MeasuredData.resampled`) and say so in a warning.
"""

from __future__ import annotations

import os
from dataclasses import replace
from typing import Any

from flexjoint.errors import ParameterError, check_choice

from .data import MIN_SAMPLES, MeasuredData, gap_stretches, load_data
from .result import Identification

__all__ = ["identify", "MODELS", "MAX_DELAY"]

#: the ``--model`` choices
MODELS = ("motor", "stick", "tf", "joint", "friction")
#: largest measurement delay ``delay`` (``--delay``) [samples]
MAX_DELAY = 100


def identify(
    data: MeasuredData | str | os.PathLike,
    model: str = "motor",
    units: Any = None,
    **options: Any,
) -> Identification:
    """Identify ``model`` from ``data`` (a :class:`MeasuredData` or a CSV/Parquet path).

    ``options`` go to :func:`~flexjoint.identify.plant.identify_plant` (``motor``,
    ``stick``, ``tf``: ``num_order``, ``den_order``, ``output``, ``delay``, ``lam_hz``,
    ``validate``), :func:`~flexjoint.identify.joint.identify_joint` (``lam_hz``,
    ``link_inertia``, ``B``) or :func:`~flexjoint.identify.friction.identify_friction`
    (``B``, ``segments``).
    """
    check_choice("model", model, MODELS)
    delay = options.get("delay")
    if delay is not None and (
        isinstance(delay, bool) or not isinstance(delay, int) or not 0 <= delay <= MAX_DELAY
    ):
        raise ParameterError("delay", delay, f"an integer in 0..{MAX_DELAY} [samples]")
    if model == "joint" and options.get("latency_s") is not None:
        raise ParameterError(
            "latency_s", options["latency_s"], "model motor, stick, tf or friction"
        )
    if not isinstance(data, MeasuredData):
        data = load_data(data, units=units)
    if model == "joint":
        from .joint import identify_joint

        even, others, note = _even(data)
        return _noted(identify_joint(even, stretches=others, **options), note)
    if model == "friction":
        from .friction import identify_friction

        return identify_friction(data, **options)
    from .plant import identify_plant

    data, others, note = _even(data)
    r = identify_plant(data, model, stretches=others, **options)
    return _noted(r, note)


def _even(data: MeasuredData) -> tuple[MeasuredData, list[MeasuredData], str]:
    """An evenly spaced log for the frequency-domain and filtered estimators, the other
    stretches of it (between gaps), and the warning that says how they were made (empty
    when the stamps were even already).

    A log with gaps is split at them, so that nothing is interpolated across a gap: the
    longest stretch is the log of the delay search, the frequency response, the
    cross-checks and the validation; the filtered least squares (the reported estimate)
    uses every stretch of at least :data:`~flexjoint.identify.data.MIN_SAMPLES` rows,
    each filtered from rest.  A stretch whose stamps jitter is resampled within itself
    (to the longest one's step).  Only when no stretch has ``MIN_SAMPLES`` rows is the
    whole log resampled across its gaps, and the warning says so."""
    st = data.stamp_stats()
    if not st["uneven"] and not st["gaps"]:
        return data, [], ""
    stats = (
        f"steps {st['min_step_s']:.4g}..{st['max_step_s']:.4g} s, RMS jitter "
        f"{st['jitter_rms_s']:.3g} s, {st['gaps']} gaps"
    )
    how = f"resampled to an even step of {data.Ts:g} s (measurements interpolated linearly, the command held)"
    if st["gaps"]:
        stats += f" (largest {st['largest_gap_s']:.4g} s, {st['gap_total_s']:.4g} s in all)"
        spans = gap_stretches(data.t)
        k0, k1 = max(spans, key=lambda ab: ab[1] - ab[0])
        if k1 - k0 >= MIN_SAMPLES:

            def cut(a: int, b: int) -> MeasuredData:
                cols: dict[str, Any] = {c: v[a:b] for c, v in data.columns().items()}
                return replace(data, **cols)

            part = cut(k0, k1)
            rest = [(a, b) for a, b in spans if b - a >= MIN_SAMPLES and (a, b) != (k0, k1)]
            note = (
                f"time stamps with gaps ({stats}): split at the gaps, nothing is "
                "interpolated across a gap; the longest stretch without one, "
                f"{part.t[0]:.6g}..{part.t[-1]:.6g} s ({k1 - k0} of {len(data)} samples)"
            )
            if rest:
                used = sum(b - a for a, b in rest) + k1 - k0
                note += (
                    " gives the delay, the frequency response, the cross-checks and the "
                    f"validation; the filtered least squares uses {len(rest) + 1} stretches "
                    f"of at least {MIN_SAMPLES} samples ({used} of {len(data)} samples), "
                    "each filtered from rest"
                )
            resample = part.stamp_stats()["uneven"]
            others = []
            for a, b in rest:
                o = cut(a, b)
                if o.stamp_stats()["uneven"] or abs(o.Ts - part.Ts) > 1e-9 * part.Ts:
                    o = o.resampled(part.Ts)
                    resample = True
                others.append(o)
            if part.stamp_stats()["uneven"]:
                part = part.resampled()
            return part, others, note + (f", the stretches {how}" if resample else "")
        return (
            data.resampled(),
            [],
            f"uneven time stamps ({stats}; no stretch between gaps has {MIN_SAMPLES} "
            f"samples): {how}, across the gaps",
        )
    return data.resampled(), [], f"uneven time stamps ({stats}): {how}"


def _noted(r: Identification, note: str) -> Identification:
    if note:
        r.warnings.insert(0, note)
        r.info["stamps"] = note
    return r
