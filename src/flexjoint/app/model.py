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

import functools
import json
import math
import os
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from flexjoint.design.specs import KIM_ORDERS
from flexjoint.errors import ParameterError

__all__ = [
    "Inputs",
    "PLANTS",
    "Q_CHOICES",
    "TS_CHOICES",
    "defaults",
    "plant_tf",
    "read_identified",
    "frequency_view",
    "scenario_raw",
    "run_closed_loop",
    "design_json",
    "scenario_toml",
    "toml_text",
    "export_available",
    "export_c_code",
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
    identified_path : the JSON file of an identified model
    """

    plant: str = "kim"
    num: tuple = (1.0,)
    den: tuple = (2.3, 0.01, 0.0)
    q: str = "kim:3-2"
    tau: float = 0.01
    Ts: float = 0.002
    method: str = "tustin"
    interval: tuple = (0.8, 1.2)
    identified_path: str = ""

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


def motor_form(num, den) -> tuple[float, float] | None:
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


def plant_tf(inp: Inputs):
    """``Pn(s)`` of the inputs (a ``control.TransferFunction``)."""
    import control

    num, den = _trim(inp.num), _trim(inp.den)
    if not any(num) or not any(den) or not all(map(math.isfinite, num + den)):
        raise ParameterError("Pn", f"{num} / {den}", "finite coefficients, not all zero")
    if len(num) > len(den):
        raise ParameterError("Pn", f"{num} / {den}", "a proper transfer function")
    return control.tf(num, den)


def read_identified(path: str | os.PathLike) -> tuple[tuple, tuple]:
    """``(num, den)`` of the nominal plant in an identified model's JSON file.

    Accepted (at the top level or under ``"estimates"``): ``Bn`` and ``Dn`` (Kim's motor
    ``1/(Bn s^2 + Dn s)``); ``b`` and ``a`` (Lee & Jung's ``b/(s^2 - a)``); ``num`` and
    ``den``, or ``pn = {num, den}`` (the ``flexjoint design dob --json`` layout).
    """
    try:
        with open(path) as fh:
            data = json.load(fh)
    except (OSError, ValueError, RecursionError) as e:  # RecursionError: a 10^5-deep file
        raise ParameterError(
            "identified model", os.fspath(path), f"a readable JSON file ({e})"
        ) from None
    for d in (data, data.get("estimates") if isinstance(data, dict) else None):
        if not isinstance(d, dict):
            continue
        try:
            if "Bn" in d:
                return (1.0,), (float(d["Bn"]), float(d.get("Dn", 0.0)), 0.0)
            if "b" in d and "a" in d:
                return (float(d["b"]),), (1.0, 0.0, -float(d["a"]))
            pn = d.get("pn", d)
            if isinstance(pn, dict) and "num" in pn and "den" in pn:
                return tuple(map(float, pn["num"])), tuple(map(float, pn["den"]))
        except (TypeError, ValueError):
            break
    raise ParameterError(
        "identified model",
        os.fspath(path),
        "a JSON object with Bn and Dn, b and a, num and den, or pn = {num, den}",
    )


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


def q_filter(inp: Inputs):
    """The continuous Q-filter of the inputs."""
    from flexjoint.design import q_from_spec

    bn_dn = motor_form(inp.num, inp.den)
    Bn, Dn = bn_dn if bn_dn is not None else (None, None)
    return q_from_spec(inp.q, inp.tau, Bn, Dn)


def uncertainty_weight(interval) -> float:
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

    def db(x):
        return 20.0 * np.log10(np.maximum(np.abs(x), 1e-12))

    return {
        "f": w / (2 * math.pi),
        "q_db": db(qv),
        "s_db": db(1.0 - qv),
        "q_deg": np.degrees(np.unwrap(np.angle(qv))),
        "fz": wz / (2 * math.pi),
        "qz_db": db(qzv),
        "sz_db": db(1.0 - qzv),
        "qz_deg": np.degrees(np.unwrap(np.angle(qzv))),
        "w_inv_db": -20.0 * math.log10(W) if W > 0 else math.inf,
        "nyquist_hz": 0.5 / inp.Ts,
        "tau_bounds": (tb.lower, tb.upper),
        "tau_max": _tau_max(inp.q, tuple(inp.num), tuple(inp.den), tuple(inp.interval), inp.dob),
        "margin": rm.margin if rm is not None else math.inf,
        "robust": rm.robust if rm is not None else True,
        "bandwidth_hz": rejection_bandwidth(Q) / (2 * math.pi),
    }


# --------------------------------------------------------------------------------------
# the closed loop as a scenario
# --------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=2)
def _base(name: str):
    from flexjoint.scenarios import load

    return load(name)


def _pd(dob: str, Ts: float) -> dict:
    gains = (50.0, 5.0) if dob == "motor" else (70.0, 10.0)
    return {"kind": "motor_pd", "Kc": gains[0], "Kd": gains[1], "rate_hz": 1.0 / Ts}


def _dob_table(inp: Inputs) -> dict:
    if inp.dob == "motor":
        Bn, Dn = motor_form(inp.num, inp.den)  # type: ignore[misc]
        return {
            "kind": "motor_dob",
            "order": inp.q.split(":", 1)[1],
            "tau": float(inp.tau),
            "Bn": Bn,
            "Dn": Dn,
            "feedback": "estimated",
            "method": inp.method if inp.method != "exact" else "tustin",
            "inner": _pd("motor", inp.Ts),
        }
    return {
        "kind": "classic_dob",
        "Q": inp.q,
        "tau": float(inp.tau),
        "Pn": {"num": _trim(inp.num), "den": _trim(inp.den)},
        "method": inp.method,
        "outer": _pd("classic", inp.Ts),
    }


def scenario_raw(inp: Inputs) -> dict:
    """The scenario (as the TOML file's dictionary) of the inputs: the shipped testbed or
    stick with two variants, the outer PD alone (``pd``) and with the DOB (``dob``)."""
    check(inp)
    motor = inp.dob == "motor"
    base = _base("kim2014-testbed" if motor else "leejung-onewheel").raw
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


def _scenario(raw: dict):
    """The validated scenario of a dictionary made by :func:`scenario_raw` (every key of
    its shipped base is given, so the base contributes nothing but the file's folder)."""
    motor = raw["variants"][-1]["controllers"][0]["kind"] == "motor_dob"
    base = _base("kim2014-testbed" if motor else "leejung-onewheel")
    return base.with_overrides(raw)


@functools.lru_cache(maxsize=16)
def _run_cached(text: str, variant: str):
    from flexjoint.scenarios.metrics import compute_all
    from flexjoint.scenarios.runner import run_variant

    sc = _scenario(json.loads(text))
    res, wall = run_variant(sc, variant)
    return res, compute_all(sc, variant, res), wall


def _pd_only(raw: dict) -> dict:
    """The scenario with the PD variant alone: the same for every Q design of a plant and
    period, so its run is cached."""
    r = json.loads(json.dumps(raw))
    r["title"] = "PD alone"
    r["variants"] = [r["variants"][0]]
    r["metrics"] = [m for m in r["metrics"] if "variants" not in m]
    r["plots"] = []
    return r


def run_closed_loop(inp: Inputs) -> dict[str, Any]:
    """Simulate the DOB variant and the PD alone (cached).  Returns ``results``
    ``{"pd": SimulationResult, "dob": ...}``, ``metrics`` (``"<variant>.<name>"``) and
    ``wall_s`` (simulation time of each, 0 for a cached run)."""
    raw = scenario_raw(inp)
    out: dict[str, Any] = {"results": {}, "metrics": {}, "wall_s": {}}
    for v, r in (("pd", _pd_only(raw)), ("dob", raw)):
        hits = _run_cached.cache_info().hits
        res, metrics, wall = _run_cached(json.dumps(r, sort_keys=True), v)
        out["results"][v] = res
        out["metrics"].update(metrics)
        out["wall_s"][v] = 0.0 if _run_cached.cache_info().hits > hits else wall
    return out


# --------------------------------------------------------------------------------------
# saving
# --------------------------------------------------------------------------------------
def design_json(inp: Inputs) -> dict:
    """The design as ``flexjoint design dob ... --json`` prints it: that command, run on
    the inputs (``--omega-convention physical``; its warnings are in ``"warnings"``)."""
    import subprocess
    import sys

    check(inp)
    argv = ["dob", "--num", *map(repr, _trim(inp.num)), "--den", *map(repr, _trim(inp.den))]
    argv += ["--q", inp.q, "--tau", repr(float(inp.tau)), "--ts", repr(float(inp.Ts))]
    argv += ["--method", inp.method, "--omega-convention", "physical", "--json"]
    r = subprocess.run(
        [sys.executable, "-m", "flexjoint.design.cli", *argv],
        capture_output=True,
        text=True,
        timeout=120,
    )
    if r.returncode != 0:
        raise ParameterError("design", " ".join(argv), r.stderr.strip() or "a valid design")
    return json.loads(r.stdout)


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
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    raise ParameterError("scenario value", v, "a TOML value")


def _key(k: str) -> str:
    ok = k and all(c.isalnum() or c in "_-" for c in k)
    return k if ok else json.dumps(k)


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

    sc = _scenario(scenario_raw(inp))
    var = sc.model.variants[sc.variants.index("dob")]
    (ctrl,) = build.controllers(sc, var)
    return export_c(ctrl, build.robot(sc), out_dir, precision="double", prefix="fj_app_dob")
