"""``flexjoint design auto``: a robust motor-side DOB from the identified intervals.

For Kim & Chung's nominal motor ``Pn = 1/(Bn s^2 + Dn s)`` with intervals
``B in [B_lo, B_hi]``, ``D in [D_lo, D_hi]``, each Q family (the orders ``1``, ``2-1``,
``3-1``, ``3-2``) gets the smallest time constant ``tau`` (the widest
disturbance-rejection band) that satisfies every bound:

- **robust stability, continuous**: the interval-plant bound
  :func:`flexjoint.design.intervals.max_tau_for_interval_plant` (vertices and edges of
  the box) gives ``tau_max``;
- **robust stability, sampled**: the error loop ``1 + C(z) P(z) z^-d`` at the rate
  ``1/Ts`` with the identified delay ``d``, ``C(z) = c1 (1 - z^-1)/Ts + C0(z)`` as the
  block runs it (:func:`flexjoint.design.dob.discretize_motor_dob`), ``P(z)`` the ZOH
  plant, stable at every vertex and edge point of the box: the smallest such ``tau``;
- **sampling**: ``tau > Ts`` (Lee & Jung eq. 19);
- **noise**: the RMS torque the encoder noise ``sigma_theta`` causes through ``C(z)``
  below ``noise_limit`` [Nm].

The family with the largest rejection bandwidth
(:func:`flexjoint.design.responses.rejection_bandwidth` of its Q) wins.  The outer PD
is checked on the nominal plant and the box vertices
(:func:`flexjoint.design.outer_loop.pd_outer_loop`).  :func:`verify_design` runs a
Monte Carlo of native simulations (``flexjoint.simulate`` with
:class:`~flexjoint.sim.controllers.MotorDOB`) over the box: every run must stay stable
and reject a motor-side torque step.
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError, check_positive

__all__ = [
    "AutoDesign",
    "design_auto",
    "design_verified",
    "verify_design",
    "FAMILIES",
    "DEFAULT_BOX",
]

#: the smallest relative half-width of the default uncertainty box: an identified 95 %
#: interval of 0.04 % says how well the log determined Bn, not how much the real motor
#: may differ from it (temperature, load, the gear's reflected inertia)
DEFAULT_BOX = 0.10

#: the Q families tried (Kim & Chung's orders)
FAMILIES = ("1", "2-1", "3-1", "3-2")


@dataclass
class AutoDesign:
    """Result of :func:`design_auto`.

    Attributes
    ----------
    feasible : a design satisfies every bound
    order, tau : the chosen family and time constant [s] (None if infeasible)
    bandwidth : its rejection bandwidth [rad/s]
    candidates : per family: the bounds on tau and the outcome
    reason : why no design exists (names the bound), or ""
    outer_pd : the outer PD's verdict
    box : the intervals used
    verification : the Monte Carlo summary (after :func:`verify_design`)
    """

    feasible: bool
    order: str | None
    tau: float | None
    bandwidth: float
    candidates: dict[str, dict[str, Any]]
    reason: str
    outer_pd: str
    box: dict[str, Any]
    Ts: float
    verification: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict:
        from flexjoint._util import jsonable

        return jsonable(
            {
                "feasible": self.feasible,
                "order": self.order,
                "tau": self.tau,
                "rejection_bandwidth_rad_s": self.bandwidth,
                "reason": self.reason,
                "outer_pd": self.outer_pd,
                "box": self.box,
                "Ts": self.Ts,
                "candidates": self.candidates,
                "verification": self.verification,
            }
        )

    def to_toml(self) -> str:
        """The ``motor_dob`` controller table of a scenario file."""
        if not self.feasible:
            return f"# no design: {self.reason}"
        b = self.box
        return "\n".join(
            [
                "[[variants.controllers]]",
                'kind = "motor_dob"',
                f'order = "{self.order}"',
                f"tau = {self.tau:.6g}",
                f"Bn = {b['Bn']:.6g}",
                f"Dn = {b['Dn']:.6g}",
                "[variants.controllers.inner]",
                'kind = "motor_pd"',
                f"Kc = {b['Kc']:.6g}",
                f"Kd = {b['Kd']:.6g}",
                f"rate_hz = {1.0 / self.Ts:.6g}",
            ]
        )


def _zoh_motor(B: float, D: float, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    from .numerics import discrete_tf

    return discrete_tf([1.0], [B, D, 0.0], Ts, "zoh")


def _discrete_stable(order, tau, Bn, Dn, Ts, delay, plants) -> bool:
    from flexjoint.design.dob import discretize_motor_dob
    from flexjoint.design.qfilter import kim_inner_controller

    C = kim_inner_controller(order, tau, Bn, Dn)
    c1, C0z = discretize_motor_dob(C, Ts, "tustin")
    n0 = np.atleast_1d(np.squeeze(np.asarray(C0z.num[0][0], float)))
    d0 = np.atleast_1d(np.squeeze(np.asarray(C0z.den[0][0], float)))
    # C_tot(z) = c1 (z - 1)/(Ts z) + n0/d0, in powers of z
    nc = np.polyadd(np.polymul([c1 / Ts, -c1 / Ts], d0), np.polymul(n0, [1.0, 0.0]))
    dc = np.polymul(d0, [1.0, 0.0])
    for B, D in plants:
        b, a = _zoh_motor(B, D, Ts)  # powers of z^-1, same length: also powers of z
        dz = np.r_[1.0, np.zeros(delay)]
        chi_raw = np.polyadd(np.polymul(np.polymul(dc, a), dz), np.polymul(nc, b))
        chi = np.trim_zeros(np.asarray(chi_raw, dtype=float), "f")
        if chi.size > 1 and np.max(np.abs(np.roots(chi))) >= 1.0 - 1e-9:
            return False
    return True


def _noise_rms(order, tau, Bn, Dn, Ts) -> float:
    """RMS torque [Nm] per rad of white encoder noise through ``C(z)``."""
    from scipy.signal import lfilter

    from flexjoint.design.dob import discretize_motor_dob
    from flexjoint.design.qfilter import kim_inner_controller

    C = kim_inner_controller(order, tau, Bn, Dn)
    c1, C0z = discretize_motor_dob(C, Ts, "tustin")
    n0 = np.atleast_1d(np.squeeze(np.asarray(C0z.num[0][0], float)))
    d0 = np.atleast_1d(np.squeeze(np.asarray(C0z.den[0][0], float)))
    imp = np.zeros(4000)
    imp[0] = 1.0
    h = lfilter(n0, d0, imp)
    h[0] += c1 / Ts
    h[1] -= c1 / Ts
    return float(math.sqrt(float(np.einsum("i,i", h, h))))


def _box_plants(box: dict) -> list[tuple[float, float]]:
    Bs = np.linspace(box["B"][0], box["B"][1], 5)
    Ds = np.linspace(box["D"][0], box["D"][1], 3)
    return [(float(b), float(d)) for b in Bs for d in Ds]


def design_auto(
    Bn: float,
    Dn: float,
    Ts: float,
    B_interval: tuple[float, float] | None = None,
    D_interval: tuple[float, float] | None = None,
    noise_theta: float = 0.0,
    noise_limit: float = 1.0,
    delay: int = 1,
    Kc: float = 50.0,
    Kd: float = 5.0,
    families: tuple[str, ...] = FAMILIES,
    tau_limit: float = 0.05,
) -> AutoDesign:
    """Choose the Q family and ``tau`` (see the module docstring).

    Parameters
    ----------
    Bn, Dn : nominal motor inertia [kg m^2] and damping [Nm s/rad]
    Ts : controller sample period [s]
    B_interval, D_interval : the identified (or assumed) intervals (default: the
        nominal values)
    noise_theta : encoder noise standard deviation [rad] (measured)
    noise_limit : largest RMS torque the noise may cause [Nm]
    delay : measurement delay [samples]
    Kc, Kd : the outer motor PD
    tau_limit : the slowest Q worth having [s] (a rejection band of at least about
        ``1/tau_limit``; Kim & Chung use 0.01 s)
    """
    from flexjoint.design.intervals import max_tau_for_interval_plant
    from flexjoint.design.outer_loop import pd_outer_loop
    from flexjoint.design.qfilter import kim_nominal_plant, kim_q, kim_tau_validity
    from flexjoint.design.responses import rejection_bandwidth

    Bn = check_positive("Bn", Bn, "kg m^2")
    Ts = check_positive("Ts", Ts, "s")
    Bi = tuple(B_interval) if B_interval is not None else (Bn, Bn)
    Di = tuple(D_interval) if D_interval is not None else (Dn, Dn)
    if not (0 < Bi[0] <= Bi[1]):
        raise ParameterError("B_interval", Bi, "0 < low <= high [kg m^2]")
    Di = (max(Di[0], 0.0), max(Di[1], 0.0))
    box = {"Bn": Bn, "Dn": Dn, "B": Bi, "D": Di, "Kc": Kc, "Kd": Kd, "delay": delay}
    box["noise_theta"], box["noise_limit"] = noise_theta, noise_limit
    box["tau_limit"] = tau_limit
    Pn = kim_nominal_plant(Bn, Dn)
    pd = pd_outer_loop(Pn, Kc, Kd)
    pd_ok = pd.stable and all(
        pd_outer_loop(kim_nominal_plant(b, d), Kc, Kd).stable for b in Bi for d in Di
    )
    outer = pd.message + ("" if pd_ok else "; NOT stable at every vertex of the box")
    plants = _box_plants(box)
    taus = Ts * np.geomspace(1.5, 2000.0, 60)
    cands: dict[str, dict[str, Any]] = {}
    best: tuple[float, str, float] | None = None
    for order in families:
        c: dict[str, Any] = {"sampling_bound": Ts}
        # the search stays where the family exists (2-1: tau < 2 Bn/Dn, 3-2: < 3 Bn/Dn)
        valid = kim_tau_validity(order, Bn, Dn)
        c["tau_validity"] = valid
        top = min(100.0, 0.999 * valid)
        try:
            r = max_tau_for_interval_plant(
                f"kim:{order}", Pn, [1.0], [Bi, Di, 0.0], Bn=Bn, Dn=Dn, tau_search=(Ts, top)
            )
            tau_max = r.tau_max
        except ParameterError:
            tau_max = 0.0
        c["robust_tau_max"] = tau_max
        tau_max = min(tau_max, tau_limit)
        if c["robust_tau_max"] <= Ts:
            c["outcome"] = (
                "robust stability bound: the interval plant is unstable for every tau "
                f"(B in [{Bi[0]:.4g}, {Bi[1]:.4g}])"
            )
            cands[order] = c
            continue
        tau_d = next(
            (
                float(t)
                for t in taus
                if t < tau_max and _discrete_stable(order, t, Bn, Dn, Ts, delay, plants)
            ),
            None,
        )
        c["sampled_tau_min"] = tau_d
        if tau_d is None:
            c["outcome"] = (
                f"sampled robust stability bound: no tau below {tau_max:.4g} s (robust bound "
                f"and tau_limit) keeps every plant of B in [{Bi[0]:.4g}, {Bi[1]:.4g}] stable "
                f"at Ts = {Ts:g} s with {delay} sample(s) of delay"
            )
            cands[order] = c
            continue
        tau_n = Ts
        if noise_theta > 0:
            tau_n = next(
                (
                    float(t)
                    for t in taus
                    if t < valid and _noise_rms(order, t, Bn, Dn, Ts) * noise_theta <= noise_limit
                ),
                math.inf,
            )
        c["noise_tau_min"] = tau_n
        tau = max(Ts * 1.0001, tau_d, tau_n)
        if tau >= tau_max:
            which = "noise-gain limit" if tau_n >= tau_max else "sampled robust stability bound"
            c["outcome"] = (
                f"{which} needs tau >= {tau:.4g} s, above {tau_max:.4g} s (robust bound and "
                "tau_limit)"
            )
            cands[order] = c
            continue
        bw = float(rejection_bandwidth(kim_q(order, tau, Bn, Dn)))
        c.update(tau=tau, bandwidth=bw, noise_rms=_noise_rms(order, tau, Bn, Dn, Ts) * noise_theta)
        c["outcome"] = "feasible"
        cands[order] = c
        if best is None or bw > best[0]:
            best = (bw, order, tau)
    if best is None:
        reasons = "; ".join(f"{o}: {c['outcome']}" for o, c in cands.items())
        return AutoDesign(
            False, None, None, 0.0, cands, f"no tau at Ts = {Ts:g} s: {reasons}", outer, box, Ts
        )
    bw, order, tau = best
    return AutoDesign(True, order, tau, bw, cands, "", outer, box, Ts)


def design_verified(design: AutoDesign, runs: int = 20, **verify: Any) -> AutoDesign:
    """The widest-band feasible candidate of ``design`` that passes
    :func:`verify_design` (``runs`` Monte Carlo runs, ``verify`` its other options, e.g.
    the user's joint ``K``, ``J``, ``D_joint``).  Candidates are tried by decreasing
    rejection bandwidth; each one verified gets ``candidates[order]["verification"]``
    ("passed", or what failed).  When none passes the result is infeasible and its
    reason names each candidate's failure."""
    if not design.feasible:
        return design
    feasible = sorted(
        (o for o, c in design.candidates.items() if c.get("outcome") == "feasible"),
        key=lambda o: -design.candidates[o]["bandwidth"],
    )
    failed = []
    for o in feasible:
        c = design.candidates[o]
        trial = replace(design, order=o, tau=c["tau"], bandwidth=c["bandwidth"], verification={})
        summary = verify_design(trial, runs=runs, **verify)
        if summary["passed"]:
            c["verification"] = "passed"
            return trial
        why = (
            f"verification failed: {summary['unstable']} of {summary['runs']} runs unstable, "
            f"{summary['not_rejected']} not rejecting (worst {summary['worst_rejection']:.3g} "
            f"of the PD's deflection, limit {summary['rejection_limit']:g})"
        )
        c["verification"] = why
        failed.append(f"{o} (tau = {c['tau']:.4g} s): {why}")
    return replace(
        design,
        feasible=False,
        order=None,
        tau=None,
        bandwidth=0.0,
        reason="no candidate passes its verification: " + "; ".join(failed),
    )


#: most Monte Carlo runs of :func:`verify_design` (each a 4 s native simulation)
MAX_RUNS = 1000


def verify_design(
    design: AutoDesign,
    runs: int = 20,
    K: float = 2.0e4,
    J: float = 1.0,
    D_joint: float = 18.9,
    disturbance: float = 10.0,
    duration: float = 4.0,
    seed: int = 0,
    rejection_limit: float = 0.3,
) -> dict[str, Any]:
    """Monte Carlo over the box: ``runs`` plants (the box's vertices first, then uniform
    samples), each simulated natively under the designed MotorDOB around the outer PD
    with a motor-side torque step of ``disturbance`` Nm from 1 s; a run passes when it
    stays stable and the motor's deflection at the end of the step is below
    ``rejection_limit`` of the PD-alone deflection ``disturbance / Kc``.
    The summary is also stored in ``design.verification``."""
    from flexjoint.errors import SimulationDiverged
    from flexjoint.models import Drive, FlexibleJointRobot, Friction, InertiaLinks, Ramp
    from flexjoint.sim import MotorPD, simulate
    from flexjoint.sim.controllers import MotorDOB

    from .rig import encoder_sensors

    if isinstance(runs, bool) or not isinstance(runs, int) or not 1 <= runs <= MAX_RUNS:
        raise ParameterError("runs", runs, f"an integer in 1..{MAX_RUNS}")
    if not design.feasible:
        raise ParameterError("design", design.reason, "a feasible design to verify")
    b = design.box
    rng = np.random.default_rng(seed)
    corners = [(B, D) for B in b["B"] for D in b["D"]]
    samples = corners + [
        (float(rng.uniform(*b["B"])), float(rng.uniform(*b["D"])))
        for _ in range(runs - len(corners))
    ]
    rate = 1.0 / design.Ts
    ctrl = MotorDOB(
        inner=MotorPD(Kc=b["Kc"], Kd=b["Kd"], rate_hz=rate),
        Bn=b["Bn"],
        Dn=b["Dn"],
        order=typing.cast("Any", design.order),
        tau=float(design.tau or 0.0),
    )
    load = Ramp(disturbance / 0.2, t0=1.0) + Ramp(-disturbance / 0.2, t0=1.2)
    out = []
    for B, D in samples[:runs]:
        robot = FlexibleJointRobot(
            InertiaLinks((J,)), Drive(B=B, K=K, D=D_joint), Friction.viscous(D)
        )
        try:
            r = simulate(
                robot,
                ctrl,
                duration,
                h=design.Ts / 10,
                external_torque_motor=load,
                sensors=encoder_sensors(gear_ratio=160),
                sensor_delay=b["delay"],
                log_every=10,
            )
            k = r.t >= duration - 0.5
            defl = float(np.mean(np.abs(r.theta[k, 0])))
            ratio = defl / (disturbance / b["Kc"])
            out.append(
                {"B": B, "D": D, "stable": True, "rejection": ratio, "ok": ratio < rejection_limit}
            )
        except SimulationDiverged:
            out.append({"B": B, "D": D, "stable": False, "rejection": math.inf, "ok": False})
    summary = {
        "runs": len(out),
        "unstable": sum(not o["stable"] for o in out),
        "not_rejected": sum(o["stable"] and not o["ok"] for o in out),
        "worst_rejection": max(o["rejection"] for o in out),
        "rejection_limit": rejection_limit,
        "passed": all(o["ok"] for o in out),
        "results": out,
    }
    design.verification = summary
    return summary
