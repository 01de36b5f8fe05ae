"""What the DOB designer computes, without any web framework: the inputs, the design and
frequency view, the closed-loop run, and the files it saves.

The closed loop is a scenario (docs/scenarios.md) built from a shipped one: Kim & Chung's
1-DOF testbed (``kim2014-testbed``: heavy LuGre friction, +-15 Nm link loads, PD
50/5) for a motor-form nominal plant ``Pn = 1/(Bn s^2 + Dn s)`` with their motor-side
DOB, or Lee & Jung's inverted stick (``leejung-onewheel``: 5 Nm, 0.5 Hz disturbance,
PD 70/10) for any other ``Pn`` with the classic DOB.  The same scenario dictionary runs
live and is what "save as scenario TOML" writes, so the file reproduces what the app
showed.
"""

from __future__ import annotations

import base64
import binascii
import functools
import json
import math
import os
import stat
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from flexjoint.design.specs import KIM_ORDERS, METHODS
from flexjoint.errors import ParameterError, parse_coefficients

__all__ = [
    "Inputs",
    "PLANTS",
    "Q_CHOICES",
    "TS_CHOICES",
    "defaults",
    "plant_tf",
    "MAX_MODEL_BYTES",
    "identified_from_json",
    "identified_from_upload",
    "DataFolder",
    "TS_LABELS",
    "inputs_from_fields",
    "frequency_view",
    "tau_range",
    "parse_tau",
    "loop_view",
    "verdict",
    "RUN_ANGLE_BOUND",
    "scenario_raw",
    "run_closed_loop",
    "design_document",
    "design_json",
    "scenario_toml",
    "toml_text",
    "export_available",
    "export_c_code",
    "save_new",
    "new_folder",
]

#: plant choices: key -> label
PLANTS = {
    "kim": "Kim & Chung's motor 1/(2.3 s² + 0.01 s)",
    "stick": "Lee & Jung's stick 0.095/(s² − 5.57)",
    "custom": "custom Pn (num / den)",
    "identified": "identified model (JSON file)",
}
#: Q families by the DOB that runs them: Kim & Chung's orders for the motor-side DOB,
#: the binomial / Butterworth names for the classic DOB
Q_CHOICES = {
    "motor": tuple(f"kim:{o}" for o in KIM_ORDERS),
    "classic": ("Q20", "Q31", "Q30", "binomial:4,1", "butterworth:2", "butterworth:3"),
}
#: sampling periods [s] offered: whole numbers of the scenarios' physics step h = 1e-4 s
TS_CHOICES = (0.0005, 0.001, 0.002, 0.005, 0.01, 0.02)


def ts_label(ts: float) -> str:
    """The label of a sampling period in the page (``"2 ms"``)."""
    return f"{ts * 1e3:g} ms"


#: the page's labels of :data:`TS_CHOICES` -> the period [s]
TS_LABELS = {ts_label(t): t for t in TS_CHOICES}


@dataclass(frozen=True)
class Inputs:
    """The designer's inputs.

    plant : a key of :data:`PLANTS`
    num, den : coefficients of ``Pn`` (highest power first) for ``custom`` and
        ``identified`` (filled from the file)
    q : Q family (one of :data:`Q_CHOICES` for the plant's DOB)
    tau : Q time constant [s]
    Ts : controller sampling period [s]
    method : discretisation (``tustin`` for the motor DOB's ``C0(z)``, ``zoh`` for the
        classic filters by default)
    interval : the uncertainty interval: each coefficient of the real plant's denominator
        (inertia, damping, the stick's gravity term) lies in ``(lo, hi)`` times the
        nominal one
    identified : the name of the identified model's file (uploaded or from the data
        folder; a name, not a path)
    """

    plant: str = "kim"
    num: tuple = (1.0,)
    den: tuple = (2.3, 0.01, 0.0)
    q: str = "kim:3-2"
    tau: float = 0.01
    Ts: float = 0.002
    method: str = "tustin"
    interval: tuple = (0.8, 1.2)
    identified: str = ""

    @property
    def dob(self) -> str:
        """``"motor"`` (Kim & Chung's motor-side DOB on the testbed) for a motor-form
        ``Pn = c/(a s^2 + b s)``, else ``"classic"`` (Lee & Jung's DOB on the stick)."""
        return "motor" if motor_form(self.num, self.den) is not None else "classic"


def defaults(plant: str) -> Inputs:
    """The inputs a plant starts with (the papers' designs)."""
    if plant == "kim":
        return Inputs()
    if plant == "stick":
        return Inputs(
            plant="stick",
            num=(0.095,),
            den=(1.0, 0.0, -5.57),
            q="Q20",
            tau=0.2,
            Ts=0.01,
            method="zoh",
        )
    if plant in ("custom", "identified"):
        return replace(defaults("stick"), plant=plant)
    raise ParameterError("plant", plant, "one of " + ", ".join(PLANTS))


def _trim(c) -> list[float]:
    a = [float(x) for x in c]
    while len(a) > 1 and a[0] == 0.0:
        a.pop(0)
    return a


def motor_form(num: Sequence[float], den: Sequence[float]) -> tuple[float, float] | None:
    """``(Bn, Dn)`` when ``Pn = c/(a s^2 + b s)`` (a > 0, b >= 0), else None.

    >>> motor_form([1.0], [2.3, 0.01, 0.0])
    (2.3, 0.01)
    >>> motor_form([0.095], [1.0, 0.0, -5.57]) is None
    True
    """
    n, d = _trim(num), _trim(den)
    if len(n) != 1 or n[0] <= 0 or len(d) != 3 or d[2] != 0.0 or d[0] <= 0 or d[1] < 0:
        return None
    return d[0] / n[0], d[1] / n[0]


def motor_nominal(num: Sequence[float], den: Sequence[float]) -> tuple[float, float]:
    """``(Bn, Dn)`` of a motor-form ``Pn`` (:func:`motor_form`); a ParameterError
    naming ``Pn`` for any other plant.

    >>> motor_nominal([1.0], [2.3, 0.01, 0.0])
    (2.3, 0.01)
    """
    bn_dn = motor_form(num, den)
    if bn_dn is None:
        raise ParameterError("Pn", f"{list(num)} / {list(den)}", "a motor form c/(a s^2 + b s)")
    return bn_dn


def plant_tf(inp: Inputs) -> Any:
    """``Pn(s)`` of the inputs (a ``control.TransferFunction``)."""
    import control

    num, den = _trim(inp.num), _trim(inp.den)
    if not any(num) or not any(den) or not all(map(math.isfinite, num + den)):
        raise ParameterError("Pn", f"{num} / {den}", "finite coefficients, not all zero")
    if len(num) > len(den):
        raise ParameterError("Pn", f"{num} / {den}", "a proper transfer function")
    return control.tf(num, den)


#: the largest identified-model file the app reads, uploaded or from the data folder
MAX_MODEL_BYTES = 1 << 20
#: at most this many files of the data folder are offered
MAX_LISTED = 500
_LIMIT_TEXT = "1 MiB"


def identified_from_json(data: bytes, name: str) -> tuple[tuple, tuple]:
    """``(num, den)`` of the nominal plant in an identified model's JSON text.

    Accepted (at the top level or under ``"estimates"``): ``Bn`` and ``Dn`` (Kim's motor
    ``1/(Bn s^2 + Dn s)``); ``b`` and ``a`` (Lee & Jung's ``b/(s^2 - a)``); ``num`` and
    ``den``, or ``pn = {num, den}`` (the ``flexjoint design dob --json`` layout).  ``name``
    is what the error messages call the file (its name, never a server path).

    >>> identified_from_json(b'{"estimates": {"Bn": 2.1, "Dn": 0.02}}', "m.json")
    ((1.0,), (2.1, 0.02, 0.0))
    """
    if len(data) > MAX_MODEL_BYTES:
        raise ParameterError(
            "identified model", name, f"a file of at most {_LIMIT_TEXT} ({len(data)} bytes)"
        )
    try:
        obj = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        raise ParameterError("identified model", name, "a JSON file (UTF-8)") from None
    for d in (obj, obj.get("estimates") if isinstance(obj, dict) else None):
        if not isinstance(d, dict):
            continue
        try:
            if "Bn" in d:
                return (1.0,), (float(d["Bn"]), float(d.get("Dn", 0.0)), 0.0)
            if "b" in d and "a" in d:
                return (float(d["b"]),), (1.0, 0.0, -float(d["a"]))
            pn = d.get("pn", d)
            if isinstance(pn, dict) and "num" in pn and "den" in pn:
                num, den = pn["num"], pn["den"]
                if not (isinstance(num, list) and isinstance(den, list)):
                    break
                if len(num) > 64 or len(den) > 64:
                    break
                return tuple(map(float, num)), tuple(map(float, den))
        except (TypeError, ValueError, OverflowError):
            break
    raise ParameterError(
        "identified model",
        name,
        "a JSON object with Bn and Dn, b and a, num and den, or pn = {num, den}",
    )


def identified_from_upload(value: Any, filename: Any) -> tuple[tuple, tuple]:
    """``(num, den)`` of a file uploaded through the page (a Bokeh ``FileInput``: the
    base64 text of its contents and its name).  The size is checked before decoding."""
    name = filename if isinstance(filename, str) and filename else "the uploaded file"
    name = os.path.basename(name.replace("\\", "/"))[:80] or "the uploaded file"
    if not isinstance(value, str) or not value:
        raise ParameterError("identified model", name, "one uploaded JSON file")
    if len(value) > 4 * ((MAX_MODEL_BYTES + 2) // 3):
        raise ParameterError("identified model", name, f"a file of at most {_LIMIT_TEXT}")
    try:
        data = base64.b64decode(value, validate=True)
    except (ValueError, binascii.Error):
        raise ParameterError("identified model", name, "an uploaded file (base64)") from None
    return identified_from_json(data, name)


class DataFolder:
    """The folder named by ``flexjoint app --data DIR``: the identified models the page
    offers.  Only its regular files are read (a symbolic link only when it resolves to a
    regular file inside the folder; no FIFO, device, socket or sub-folder), each of at
    most :data:`MAX_MODEL_BYTES`, opened without blocking; a name from the page must be
    one of the folder's own (no path), and every refusal reads the same whether or not
    something of that name exists elsewhere."""

    def __init__(self, path: str | os.PathLike):
        self.root = os.path.realpath(os.fspath(path))
        if not os.path.isdir(self.root):
            raise ParameterError("--data", os.fspath(path), "an existing folder")

    def _resolve(self, name: Any) -> str | None:
        """The real path of a usable file ``name`` of the folder, or None."""
        if (
            not isinstance(name, str)
            or not name
            or name in (".", "..")
            or "/" in name
            or "\0" in name
            or name != os.path.basename(name)
        ):
            return None
        real = os.path.realpath(os.path.join(self.root, name))
        if real == self.root or os.path.commonpath([real, self.root]) != self.root:
            return None  # a link out of the folder
        try:
            st = os.stat(real)
        except (OSError, ValueError):
            return None
        return real if stat.S_ISREG(st.st_mode) else None

    def names(self) -> list[str]:
        """The usable file names, sorted (hidden files left out; at most
        :data:`MAX_LISTED`)."""
        try:
            with os.scandir(self.root) as it:
                entries = sorted(
                    e.name for e, _ in zip(it, range(20 * MAX_LISTED)) if e.name[0] != "."
                )
        except OSError:
            return []
        return [n for n in entries if self._resolve(n) is not None][:MAX_LISTED]

    def read(self, name: Any) -> bytes:
        """The contents of the folder's file ``name`` (bounded, non-blocking)."""
        shown = name if isinstance(name, str) else repr(name)
        expected = "one of the data folder's regular files"
        real = self._resolve(name)
        if real is None:
            raise ParameterError("identified model", shown, expected)
        flags = os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY
        flags |= getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
        try:
            fd = os.open(real, flags)
        except OSError:
            raise ParameterError("identified model", shown, expected) from None
        try:
            st = os.fstat(fd)
            if not stat.S_ISREG(st.st_mode):  # replaced after the check above
                raise ParameterError("identified model", shown, expected)
            if st.st_size > MAX_MODEL_BYTES:
                raise ParameterError("identified model", shown, f"a file of at most {_LIMIT_TEXT}")
            chunks, size = [], 0
            while size <= MAX_MODEL_BYTES:
                b = os.read(fd, MAX_MODEL_BYTES + 1 - size)
                if not b:
                    break
                chunks.append(b)
                size += len(b)
        except OSError:
            raise ParameterError("identified model", shown, expected) from None
        finally:
            os.close(fd)
        if size > MAX_MODEL_BYTES:
            raise ParameterError("identified model", shown, f"a file of at most {_LIMIT_TEXT}")
        return b"".join(chunks)

    def model(self, name: Any) -> tuple[tuple, tuple]:
        """``(num, den)`` of the folder's file ``name`` (:func:`identified_from_json`)."""
        return identified_from_json(self.read(name), str(name))


def check(inp: Inputs) -> Inputs:
    """Raise :class:`ParameterError` for inputs the designer cannot run."""
    plant_tf(inp)
    if inp.Ts not in TS_CHOICES:
        raise ParameterError("Ts", inp.Ts, "one of " + ", ".join(f"{t:g}" for t in TS_CHOICES))
    if inp.q not in Q_CHOICES[inp.dob]:
        raise ParameterError(
            "Q", inp.q, f"one of {', '.join(Q_CHOICES[inp.dob])} for the {inp.dob} DOB"
        )
    if not (math.isfinite(inp.tau) and inp.tau > inp.Ts):
        raise ParameterError("tau", inp.tau, f"a time constant above Ts = {inp.Ts:g} s")
    lo, hi = inp.interval
    if not 0.0 < lo <= 1.0 <= hi:
        raise ParameterError("interval", inp.interval, "factors lo <= 1 <= hi, lo > 0")
    return inp


#: the tau slider's range [s] and step by DOB (its start is raised above Ts: the
#: sampling rule tau > Ts, :func:`flexjoint.sim.controllers.dob.check_tau_above_period`)
TAU_RANGE = {"motor": (0.001, 0.1, 0.0005), "classic": (0.01, 1.0, 0.005)}


def tau_range(dob: str, Ts: float) -> tuple[float, float, float]:
    """``(start, end, step)`` [s] of the tau slider for a DOB kind at the period ``Ts``:
    the first step above ``Ts`` (the sampling rule ``tau > Ts``) up to the family's end.

    >>> tau_range("motor", 0.002)
    (0.0025, 0.1, 0.0005)
    >>> tau_range("classic", 0.01)
    (0.015, 1.0, 0.005)
    """
    lo, hi, step = TAU_RANGE[dob]
    k = math.floor(Ts / step + 1e-9) + 1
    start = max(lo, round(k * step, 12))
    return start, max(hi, start), step


def parse_tau(text: Any, dob: str, Ts: float) -> float:
    """The time constant typed in the tau field [s], inside :func:`tau_range` (the
    message says what to type).

    >>> parse_tau(" 0.02 ", "motor", 0.002)
    0.02
    >>> parse_tau("0.001", "motor", 0.002)
    Traceback (most recent call last):
    ...
    flexjoint.errors.ParameterError: tau: got 0.001, expected a time constant above Ts = 2 ms (the sampling rule tau > Ts): from 0.0025 to 0.1 s
    """
    start, end, _ = tau_range(dob, Ts)
    where = f"from {start:g} to {end:g} s"
    shown = text.strip() if isinstance(text, str) else text
    try:
        if not isinstance(text, str) or len(text) > 40:
            raise ValueError
        x = float(text.strip().removesuffix("s").strip())
    except ValueError:
        raise ParameterError("tau", shown, f"a number of seconds {where}") from None
    if not math.isfinite(x):
        raise ParameterError("tau", shown, f"a number of seconds {where}")
    if x <= Ts:
        raise ParameterError(
            "tau",
            x,
            f"a time constant above Ts = {ts_label(Ts)} (the sampling rule tau > Ts): {where}",
        )
    if x > end:
        raise ParameterError("tau", x, f"a time constant {where}")
    return x


def _number(name: str, value: Any, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(name, value, f"a number{unit}")
    x = float(value)
    if not math.isfinite(x):
        raise ParameterError(name, value, f"a finite number{unit}")
    return x


def coefficients(text: Any, name: str) -> tuple:
    """The coefficients typed in a text field: numbers separated by spaces, commas or
    semicolons (``"1 0 -5.57"``).

    >>> coefficients("2.3, 0.01 0", "Pn denominator")
    (2.3, 0.01, 0.0)
    """
    if not isinstance(text, str) or len(text) > 1000:
        raise ParameterError(name, text, "numbers separated by spaces, commas or semicolons")
    return tuple(
        parse_coefficients(name, text, "numbers separated by spaces, commas or semicolons")
    )


def inputs_from_fields(
    base: Inputs,
    *,
    plant: Any,
    q: Any,
    tau: Any,
    ts: Any,
    method: Any,
    interval: Any,
    num: Any = "",
    den: Any = "",
    identified: tuple | None = None,
) -> Inputs:
    """The inputs of the page's fields (the values as the browser sent them), from
    ``base`` (the last inputs); ``identified`` is ``(num, den, name)`` of the chosen
    identified model.  A new plant starts with its defaults (its Q family, tau, Ts and
    method; the custom ``Pn`` of the stick), and a plant whose form changes the DOB takes
    that DOB's (:func:`adapt`).  Raises :class:`ParameterError` naming the field."""
    if not isinstance(plant, str) or plant not in PLANTS:
        raise ParameterError("plant", plant, "one of " + ", ".join(PLANTS))
    if not isinstance(interval, (tuple, list)) or len(interval) != 2:
        raise ParameterError("interval", interval, "two factors (lo, hi)")
    lo, hi = (_number("interval", x, "") for x in interval)
    if plant != base.plant:
        new = replace(defaults(plant), interval=(lo, hi))
    else:
        if not isinstance(q, str) or q not in Q_CHOICES[base.dob]:
            raise ParameterError("Q", q, f"one of {', '.join(Q_CHOICES[base.dob])}")
        if not isinstance(ts, str) or ts not in TS_LABELS:
            raise ParameterError("Ts", ts, "one of " + ", ".join(TS_LABELS))
        if not isinstance(method, str) or method not in METHODS:
            raise ParameterError("method", method, "one of " + ", ".join(METHODS))
        new = replace(
            base,
            q=q,
            tau=_number("tau", tau, " [s]"),
            Ts=TS_LABELS[ts],
            method=method,
            interval=(lo, hi),
        )
        if plant == "custom":
            new = replace(
                new,
                num=coefficients(num, "Pn numerator"),
                den=coefficients(den, "Pn denominator"),
            )
    if plant == "identified":
        if identified is None:
            raise ParameterError(
                "identified model", "no file", "a JSON file uploaded or from the data folder"
            )
        new = replace(new, num=tuple(identified[0]), den=tuple(identified[1]))
        new = replace(new, identified=str(identified[2]))
    return adapt(base if plant == base.plant else defaults(plant), new)


def adapt(old: Inputs, new: Inputs) -> Inputs:
    """``new``, with the Q family, tau, Ts and method of its DOB's paper when its plant
    runs another DOB than ``old`` or its Q family is not one of its DOB's."""
    if new.dob != old.dob or new.q not in Q_CHOICES[new.dob]:
        ref = defaults("kim" if new.dob == "motor" else "stick")
        return replace(new, q=ref.q, tau=ref.tau, method=ref.method, Ts=ref.Ts)
    return new


def q_filter(inp: Inputs) -> Any:
    """The continuous Q-filter of the inputs."""
    from flexjoint.design import q_from_spec

    bn_dn = motor_form(inp.num, inp.den)
    Bn, Dn = bn_dn if bn_dn is not None else (None, None)
    return q_from_spec(inp.q, inp.tau, Bn, Dn)


def uncertainty_weight(interval: Sequence[float]) -> float:
    """``W``: the largest ``|P/Pn - 1|`` when the leading denominator coefficient (the
    inertia) is ``k`` times the nominal one, ``k`` in ``interval`` (its high-frequency
    value, ``|1/k - 1|``, which bounds it at every frequency for these plants)."""
    lo, hi = interval
    return max(abs(1.0 / lo - 1.0), abs(1.0 / hi - 1.0))


@functools.lru_cache(maxsize=64)
def _tau_max(q: str, num: tuple, den: tuple, interval: tuple, dob: str) -> float:
    """Largest tau keeping every plant stable whose denominator coefficients each lie
    in ``interval`` times the nominal ones (cached: it does not depend on tau)."""
    import control

    from flexjoint.design import max_tau_for_interval_plant

    lo, hi = interval
    den_b: list[Any] = [
        (min(lo * d, hi * d), max(lo * d, hi * d)) if d != 0.0 and lo < hi else d for d in den
    ]
    Pn = control.tf(list(num), list(den))
    bn_dn = motor_form(num, den)
    Bn, Dn = bn_dn if bn_dn is not None else (None, None)
    K = None if dob == "motor" else control.tf([10.0, 70.0], [1.0])  # the stick's PD
    try:
        r = max_tau_for_interval_plant(q, Pn, list(num), den_b, controller=K, Bn=Bn, Dn=Dn)
    except (ParameterError, ValueError):
        return math.nan
    return float(r.tau_max)


def frequency_view(inp: Inputs, points: int = 400) -> dict[str, Any]:
    """The Bode data and the design figures of merit.

    Returns a dict with ``f`` [Hz], ``q_db``, ``s_db`` (``|1 - Q|``), ``q_deg`` (phase
    of Q) of the continuous filter; ``fz``, ``qz_db``, ``sz_db``, ``qz_deg`` of the
    discrete one up to Nyquist (``method``); ``w_inv_db`` (``1/|W|``: robust stability
    needs ``|Q|`` below it); ``tau_bounds`` (Lee & Jung's ``Ts < tau < 1/f_n``, physical
    ``omega_n``), ``tau_max`` (the uncertainty interval's bound), ``margin``
    (``1/||W Q||_inf``), ``robust``, ``bandwidth_hz`` (``|1 - Q| = -3 dB``).
    """
    from flexjoint.design import (
        discretize,
        frequency_response,
        plant_natural_frequency,
        rejection_bandwidth,
        robust_stability_margin,
        tau_bounds,
    )
    from flexjoint.design.responses import magnitude_db, phase_deg

    check(inp)
    Pn = plant_tf(inp)
    Q = q_filter(inp)
    nyq = math.pi / inp.Ts
    w = np.logspace(math.log10(0.01 / inp.tau), math.log10(max(100.0 / inp.tau, nyq)), points)
    qv = frequency_response(Q, w)
    method = inp.method if inp.method != "exact" else "zoh"
    Qz = discretize(Q, inp.Ts, method)
    wz = w[w < nyq]
    qzv = frequency_response(Qz, wz)
    W = uncertainty_weight(inp.interval)
    rm = robust_stability_margin(Q, W) if W > 0 else None
    wn = plant_natural_frequency(Pn, "physical")
    tb = tau_bounds(inp.Ts, wn, "period")

    return {
        "f": w / (2 * math.pi),
        "q_db": magnitude_db(qv),
        "s_db": magnitude_db(1.0 - qv),
        "q_deg": phase_deg(qv),
        "fz": wz / (2 * math.pi),
        "qz_db": magnitude_db(qzv),
        "sz_db": magnitude_db(1.0 - qzv),
        "qz_deg": phase_deg(qzv),
        "w_inv_db": -20.0 * math.log10(W) if W > 0 else math.inf,
        "nyquist_hz": 0.5 / inp.Ts,
        "tau_bounds": (tb.lower, tb.upper),
        "tau_max": _tau_max(inp.q, tuple(inp.num), tuple(inp.den), tuple(inp.interval), inp.dob),
        "margin": rm.margin if rm is not None else math.inf,
        "robust": rm.robust if rm is not None else True,
        "bandwidth_hz": rejection_bandwidth(Q) / (2 * math.pi),
    }


# --------------------------------------------------------------------------------------
# the sampled loop: the verdict and the loop view
# --------------------------------------------------------------------------------------
#: a closed-loop run whose link or motor angle leaves +-RUN_ANGLE_BOUND [rad] did not hold
#: the joint (the stick has fallen; the testbed's motor turned half a revolution away)
RUN_ANGLE_BOUND = math.pi


def _dob_block(inp: Inputs):
    """The DOB variant's block, built from its scenario table by the block description
    itself (what the scenario's build does, without validating the whole scenario), and
    how the base scenario's sensors give the velocity (``"exact"`` or ``"difference"``)."""
    from flexjoint.sim.blocks import from_table

    ctrl = from_table(_dob_table(inp), "dob")
    sensors = _base(_base_name(inp)).model.sensors
    if sensors.delay:
        raise ParameterError("sensors.delay", sensors.delay, "0 for the sampled-loop analysis")
    return ctrl, "exact" if sensors.exact_velocity else "difference"


def _loops(inp: Inputs):
    """``(loop(plant, at), pd(plant))``: the sampled DOB loop and the PD alone of the
    inputs on any plant, with the filters of the simulated blocks."""
    from flexjoint.design.sampled import classic_dob_loop, motor_dob_loop, pd_loop

    ctrl, velocity = _dob_block(inp)
    pdb = ctrl.inner if inp.dob == "motor" else ctrl.outer
    Kc, Kd = float(np.ravel(pdb.Kc)[0]), float(np.ravel(pdb.Kd)[0])
    Ts = inp.Ts

    def loop(plant, at="plant"):
        if inp.dob == "motor":
            c1, C0z = ctrl.inner_controllers()[0]
            Bn, Dn = motor_nominal(inp.num, inp.den)
            return motor_dob_loop(
                plant, Bn, Dn, c1, C0z, Kc, Kd, Ts,
                feedback=ctrl.feedback, velocity=velocity, at=at,
            )  # fmt: skip
        pq, qz = ctrl.filters
        return classic_dob_loop(plant, pq, qz, Kc, Kd, Ts, velocity=velocity, at=at)

    def pd(plant):
        return pd_loop(plant, Kc, Kd, Ts, velocity=velocity)

    return loop, pd


def _margins(w: np.ndarray, g: np.ndarray) -> dict[str, float]:
    """Gain margin [dB], phase margin [deg], their frequencies [Hz] and the smallest
    ``|1 + L|`` of a loop's response (:func:`flexjoint.design.sampled.margins`; NaN:
    none)."""
    from flexjoint.design.sampled import margins

    m = margins(w, g)

    def hz(x):
        return x / (2 * math.pi) if math.isfinite(x) else math.nan

    return {
        "gm_db": 20.0 * math.log10(m["gm"]) if 0 < m["gm"] < math.inf else math.nan,
        "pm_deg": m["pm"] if math.isfinite(m["pm"]) else math.nan,
        "f_pc_hz": hz(m["w_pc"]),
        "f_gc_hz": hz(m["w_gc"]),
        "sm": m["sm"],
    }


def loop_view(inp: Inputs, points: int = 500) -> dict[str, Any]:
    """The sampled loop of the inputs (the blocks the simulation runs, the ZOH plant at
    their rate; :mod:`flexjoint.design.sampled`) at the nominal plant and at every vertex
    of the uncertainty box.

    Returns ``points`` (``(label, stable, |z|max)`` for the nominal plant, then each
    vertex), ``stable`` (all of them), ``poles`` / ``vertex_poles`` (closed loop, ``z``
    plane), the open loop at the plant input ``L = C P`` at the nominal plant (``f``
    [Hz], ``l_db``, ``l_deg``), the outer loop (``lo_db``, ``lo_deg``: broken at the PD's
    output, the DOB's loop closed), the PD alone (``pd_db``, ``pd_deg``), their
    ``margins`` / ``outer_margins`` / ``pd_margins``, and ``nyquist``
    (:class:`flexjoint.design.nyquist.NyquistData` of ``L``).  ``error``: the reason when
    the loop cannot be analysed (then nothing else).
    """
    from flexjoint.design.nyquist import nyquist_data
    from flexjoint.design.responses import magnitude_db, phase_deg
    from flexjoint.design.sampled import interval_vertices

    check(inp)
    Pn = plant_tf(inp)
    try:
        loop, pd = _loops(inp)
        plants = [("the nominal plant", Pn)]
        plants += interval_vertices(_trim(inp.num), _trim(inp.den), inp.interval)
        loops = [(label, loop(p)) for label, p in plants]
    except ParameterError as e:
        return {"error": str(e)}
    nominal = loops[0][1]
    outer = loop(Pn, "outer")
    alone = pd(Pn)
    nyq = math.pi / inp.Ts
    w = np.logspace(math.log10(nyq / 1e4), math.log10(nyq), points)

    def deg(x):
        p = phase_deg(x)
        return p - 360.0 * math.ceil(p[0] / 360.0)  # from (-360, 0] at the lowest frequency

    out: dict[str, Any] = {
        "points": [(label, lp.stable, lp.radius) for label, lp in loops],
        "stable": all(lp.stable for _, lp in loops),
        "poles": nominal.poles,
        "vertex_poles": (
            np.concatenate([lp.poles for _, lp in loops[1:]])
            if len(loops) > 1
            else np.zeros(0, complex)
        ),
        "f": w / (2 * math.pi),
        "nyquist_hz": 0.5 / inp.Ts,
    }
    names = {"l": "margins", "lo": "outer_margins", "pd": "pd_margins"}
    for key, lp in (("l", nominal), ("lo", outer), ("pd", alone)):
        g = lp.response(w)
        out[f"{key}_db"], out[f"{key}_deg"] = magnitude_db(g), deg(g)
        out[names[key]] = _margins(w, g)
    out["nyquist"] = nyquist_data(nominal.open_loop, points=points, max_magnitude=10.0)
    return out


def verdict(inp: Inputs, fv: dict, lv: dict, cl: dict) -> dict[str, Any]:
    """The design's verdict: ``level`` ``"red"`` (unstable: a sampled closed loop with a
    pole on or outside the unit circle at the nominal plant or a vertex, or a DOB run
    that diverged or left +-:data:`RUN_ANGLE_BOUND`), ``"amber"`` (stable, but the
    small-gain test fails or the loop could not be analysed) or ``"green"``
    (``robust``); ``text`` is one line with the reasons.  A run that failed always
    overrides the analysis."""
    reasons: list[str] = []
    run = cl["results"]["dob"]
    if run.diverged:
        where = f" ({run.diverged_state})" if run.diverged_state else ""
        reasons.append(f"the DOB run diverged at t = {run.t_diverged:.4g} s{where}")
    else:
        peak = max(float(np.max(np.abs(run.q))), float(np.max(np.abs(run.theta))))
        if not math.isfinite(peak) or peak > RUN_ANGLE_BOUND:
            reasons.append(f"the DOB run left ±π rad (the angle reached {peak:.4g} rad): not held")
    if "error" in lv:
        analysed = f"sampled loop not analysed ({lv['error']})"
    else:
        bad = [(k, r) for k, ok, r in lv["points"] if not ok]
        if bad:
            k, r = bad[0]  # the nominal plant first, then the vertices in order
            more = f" and {len(bad) - 1} more of the uncertainty box" if len(bad) > 1 else ""
            reasons.append(
                f"the sampled closed loop is unstable at {k} (pole at |z| = {r:.4f}){more}"
            )
        n = len(lv["points"]) - 1
        analysed = f"sampled loop stable at the nominal plant and {n} vertices"
    if reasons:
        return {"level": "red", "robust": False, "text": "unstable: " + "; ".join(reasons)}
    if "error" in lv:
        return {"level": "amber", "robust": False, "text": analysed}
    if not fv["robust"]:
        return {
            "level": "amber",
            "robust": False,
            "text": f"{analysed}; the small-gain test fails (margin {fv['margin']:.4g})",
        }
    return {
        "level": "green",
        "robust": True,
        "text": f"robust: {analysed}; small-gain margin {fv['margin']:.4g}",
    }


# --------------------------------------------------------------------------------------
# the closed loop as a scenario
# --------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=2)
def _base(name: str):
    from flexjoint.scenarios import load

    return load(name)


def _base_name_of(dob: str) -> str:
    return "kim2014-testbed" if dob == "motor" else "leejung-onewheel"


def _pd_spec(dob: str, Ts: float):
    """The PD of the shipped scenario's ``pd`` variant (Kim & Chung's 50/5, Lee & Jung's
    70/10: its gains as that file has them), at the app's rate ``1/Ts``."""
    from flexjoint.scenarios.build import controller_specs
    from flexjoint.sim.blocks import MotorPD

    sc = _base(_base_name_of(dob))
    variant = sc.model.variants[sc.variants.index("pd")]
    (pd,) = controller_specs(sc, variant)
    if not isinstance(pd, MotorPD):  # the shipped file changed its baseline
        raise ParameterError(f"{sc.name} variant pd", pd.kind, "one motor_pd controller")
    return replace(pd, rate_hz=1.0 / Ts)


def _pd(dob: str, Ts: float) -> dict:
    return _pd_spec(dob, Ts).to_table()


def _dob_table(inp: Inputs) -> dict:
    """The DOB variant's controller table: the description's own ``to_table()``."""
    return _dob_spec(inp).to_table()


def _dob_spec(inp: Inputs) -> Any:
    """The DOB variant's block description (a MotorDOB or a ClassicDOB around the PD)."""
    from flexjoint.sim.controllers import ClassicDOB, MotorDOB

    inner = _pd_spec(inp.dob, inp.Ts)
    if inp.dob == "motor":
        Bn, Dn = motor_nominal(inp.num, inp.den)
        dob: Any = MotorDOB(
            inner=inner,
            order=inp.q.split(":", 1)[1],  # type: ignore[arg-type]
            tau=float(inp.tau),
            Bn=Bn,
            Dn=Dn,
            feedback="estimated",
            method=inp.method if inp.method != "exact" else "tustin",  # type: ignore[arg-type]
        )
    else:
        dob = ClassicDOB(
            outer=inner,
            Q=inp.q,
            tau=float(inp.tau),
            Pn={"num": _trim(inp.num), "den": _trim(inp.den)},
            method=inp.method,  # type: ignore[arg-type]
        )
    return dob


def scenario_raw(inp: Inputs) -> dict:
    """The scenario (as the TOML file's dictionary) of the inputs: the shipped testbed or
    stick with two variants, the outer PD alone (``pd``) and with the DOB (``dob``)."""
    check(inp)
    motor = inp.dob == "motor"
    base = _base(_base_name(inp)).raw
    # the base's robot, drive, friction, sensors, signals, step and seed; every other key
    # is the app's own (so that the TOML file is the whole scenario)
    raw = json.loads(json.dumps(base))
    raw.update(
        name="app-design",
        title=f"DOB designed in flexjoint app: {inp.q}, tau = {inp.tau:g} s, Ts = {inp.Ts:g} s",
        description=f"Saved by flexjoint app (plant: {PLANTS[inp.plant]}); closed loop of "
        f"the shipped scenario {base['name']}.",
        duration=30.0 if motor else 20.0,
        log_every=20 if motor else 10,
        claims=[],
    )
    raw["variants"] = [
        {"name": "pd", "label": "PD only", "controllers": [_pd(inp.dob, inp.Ts)]},
        {"name": "dob", "label": f"PD + DOB ({inp.q})", "controllers": [_dob_table(inp)]},
    ]
    if motor:
        raw["metrics"] = [
            {
                "name": "realised_stiffness",
                "kind": "stiffness",
                "series": "q - q_d",
                "load": "tau_ext_link",
                "window": [7.0, 9.0],
                "unit": "Nm/rad",
                "description": "stiffness seen by the +15 Nm load on its plateau",
            },
            {
                "name": "follow_error_rms",
                "kind": "rms",
                "series": "theta_n - theta",
                "variants": ["dob"],
                "unit": "rad",
            },
        ]
        raw["plots"] = [
            {"kind": "time", "title": "theta and theta_n [rad]", "series": ["theta", "theta_n"]},
            {"kind": "time", "title": "u and the load [Nm]", "series": ["u", "tau_ext_link"]},
        ]
    else:
        raw["metrics"] = [
            {"name": "peak_q", "kind": "peak", "series": "q", "unit": "rad"},
            {"name": "rms_q", "kind": "rms", "series": "q", "window": [2.0, 20.0], "unit": "rad"},
        ]
        raw["plots"] = [
            {"kind": "time", "title": "tilt q [rad]", "series": ["q"]},
            {"kind": "time", "title": "u and the load [Nm]", "series": ["u", "tau_ext_link"]},
        ]
    return raw


def _base_name(inp: Inputs) -> str:
    """The shipped scenario the app's closed loop is built on, from the DOB kind of the
    inputs (never from the variants, so the PD baseline gets the same base)."""
    return _base_name_of(inp.dob)


def _scenario(raw: dict, base_name: str):
    """The validated scenario of a dictionary made by :func:`scenario_raw` on the shipped
    ``base_name`` (every key of the base is given, so it contributes nothing but the
    file's folder)."""
    return _base(base_name).with_overrides(raw)


@functools.lru_cache(maxsize=16)
def _run_cached(text: str, variant: str, base_name: str):
    from flexjoint.scenarios.metrics import compute_all
    from flexjoint.scenarios.runner import run_variant

    sc = _scenario(json.loads(text), base_name)
    res, wall = run_variant(sc, variant)
    return res, compute_all(sc, variant, res), wall


def _variant_only(raw: dict, name: str) -> dict:
    """The scenario of :func:`scenario_raw` with one variant kept (robot, sensors,
    signals, seed and step unchanged): the PD baseline is the same for every Q design of
    a plant and period, so its run is cached apart."""
    r = json.loads(json.dumps(raw))
    r["variants"] = [v for v in r["variants"] if v["name"] == name]
    r["metrics"] = [m for m in r["metrics"] if name in m.get("variants", [name])]
    r["plots"] = []  # not needed for the run (and may name the other variant's signals)
    r["title"] = f"{name} variant"  # the title names the design: not part of the PD run
    return r


def run_closed_loop(inp: Inputs) -> dict[str, Any]:
    """Simulate the DOB variant and the PD alone (cached), both variants of the one
    scenario :func:`scenario_raw` builds (the file the app saves).  Returns ``results``
    ``{"pd": SimulationResult, "dob": ...}``, ``metrics`` (``"<variant>.<name>"``) and
    ``wall_s`` (simulation time of each, 0 for a cached run)."""
    raw = scenario_raw(inp)
    base = _base_name(inp)
    out: dict[str, Any] = {"results": {}, "metrics": {}, "wall_s": {}}
    for v in ("pd", "dob"):
        hits = _run_cached.cache_info().hits
        text = json.dumps(_variant_only(raw, v), sort_keys=True)
        res, metrics, wall = _run_cached(text, v, base)
        out["results"][v] = res
        out["metrics"].update(metrics)
        out["wall_s"][v] = 0.0 if _run_cached.cache_info().hits > hits else wall
    return out


# --------------------------------------------------------------------------------------
# saving
# --------------------------------------------------------------------------------------
#: numbered names tried for a save before giving up (``design.json``, ``design-2.json``, …)
MAX_NUMBERED = 10000


def _numbered(name: str, k: int) -> str:
    """``name`` for k = 1, then ``stem-k.suffix``.

    >>> [_numbered("design.json", k) for k in (1, 2, 10)]
    ['design.json', 'design-2.json', 'design-10.json']
    >>> _numbered("c", 3)
    'c-3'
    """
    if k == 1:
        return name
    stem, dot, suffix = name.partition(".")
    return f"{stem}-{k}{dot}{suffix}"


def save_new(folder: str | os.PathLike, name: str, text: str) -> str:
    """Write ``text`` to a new file of ``folder`` (made if missing) and return its
    absolute path: ``name``, or the first free numbered name (``design-2.json``, …).
    An existing file is never replaced: the text is written and flushed to a temporary
    file of the folder first, then linked to a name that is free (the link fails when the
    name exists; no window where a half-written file carries the name)."""
    import tempfile

    root = os.path.abspath(os.fspath(folder))
    os.makedirs(root, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".flexjoint-app-", suffix=".tmp", dir=root)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        for k in range(1, MAX_NUMBERED + 1):
            target = os.path.join(root, _numbered(name, k))
            try:
                os.link(tmp, target)
            except FileExistsError:
                continue
            except OSError:  # no hard links here (FAT, some network shares)
                try:
                    out = os.open(target, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
                except FileExistsError:
                    continue
                with os.fdopen(out, "w", encoding="utf-8") as fh:
                    fh.write(text)
            return target
    finally:
        os.unlink(tmp)
    raise ParameterError("save", name, f"a free name among {MAX_NUMBERED} numbered ones")


def new_folder(folder: str | os.PathLike, name: str) -> str:
    """A new, empty folder ``name`` (or ``name-2``, …) in ``folder``; its absolute path."""
    root = os.path.abspath(os.fspath(folder))
    os.makedirs(root, exist_ok=True)
    for k in range(1, MAX_NUMBERED + 1):
        target = os.path.join(root, _numbered(name, k))
        try:
            os.mkdir(target)
        except FileExistsError:
            continue
        return target
    raise ParameterError("save", name, f"a free name among {MAX_NUMBERED} numbered ones")


def design_document(inp: Inputs) -> Any:
    """The design of the inputs as a :class:`flexjoint.design.document.DesignDocument`:
    what ``flexjoint design dob ... --omega-convention physical --json`` prints for them
    (its design warnings in ``"warnings"``), computed in this process."""
    from flexjoint.design.document import dob_document

    check(inp)
    return dob_document(
        num=_trim(inp.num),
        den=_trim(inp.den),
        q=inp.q,
        tau=float(inp.tau),
        ts=float(inp.Ts),
        method=inp.method,
        omega_convention="physical",
    )


def design_json(inp: Inputs) -> dict:
    """The design of the inputs as the JSON object of :func:`design_document`."""
    return design_document(inp).as_dict()


def toml_text(raw: dict) -> str:
    """TOML text of a scenario dictionary (tables, arrays of tables, inline tables for
    the small ``{num, den}`` kind, strings, numbers, booleans and arrays).

    >>> print(toml_text({"name": "x", "drive": {"B": 2.3}, "variants": [{"name": "a"}]}))
    name = "x"
    <BLANKLINE>
    [drive]
    B = 2.3
    <BLANKLINE>
    [[variants]]
    name = "a"
    <BLANKLINE>
    """
    lines: list[str] = []
    _emit_table(raw, [], lines)
    return "\n".join(lines).lstrip("\n") + "\n"


def _value(v: Any) -> str:
    from flexjoint._io import toml_value

    if isinstance(v, float) and math.isnan(v):
        raise ParameterError("scenario value", v, "a number (not NaN)")
    try:
        return toml_value(v)
    except ValueError:
        raise ParameterError("scenario value", v, "a TOML value") from None


def _key(k: str) -> str:
    from flexjoint._io import toml_key

    return toml_key(k)


def _is_table_list(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def _inline(k: str, v: Any) -> bool:
    return isinstance(v, dict) and k == "Pn"


def _emit_table(d: dict, path: list[str], lines: list[str]) -> None:
    for k, v in d.items():
        if not (isinstance(v, dict) and not _inline(k, v)) and not _is_table_list(v):
            lines.append(f"{_key(k)} = {_value(v)}")
    for k, v in d.items():
        p = [*path, _key(k)]
        if isinstance(v, dict) and not _inline(k, v):
            lines += ["", f"[{'.'.join(p)}]"]
            _emit_table(v, p, lines)
        elif _is_table_list(v):
            for item in v:
                lines += ["", f"[[{'.'.join(p)}]]"]
                _emit_table(item, p, lines)


def scenario_toml(inp: Inputs) -> str:
    """The scenario of the inputs as TOML text (``flexjoint run FILE`` runs it)."""
    return toml_text(scenario_raw(inp))


def export_available() -> bool:
    """Is :mod:`flexjoint.export` (generated C) part of this installation?"""
    try:
        from flexjoint.export import export_c  # noqa: F401
    except ImportError:
        return False
    return True


def export_c_code(inp: Inputs, out_dir: str | os.PathLike) -> list:
    """Generated C of the DOB variant into ``out_dir`` (:func:`flexjoint.export.export_c`)."""
    from flexjoint.export import export_c
    from flexjoint.scenarios import build

    # the description itself (what the saved scenario's table reads back as): its lower()
    # gives the numbers of the kernels' parameter tables, as it does for the native block
    sc = _scenario(scenario_raw(inp), _base_name(inp))
    return export_c(_dob_spec(inp), build.robot(sc), out_dir, precision="double", prefix="app_dob")
