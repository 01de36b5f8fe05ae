"""Disturbance-observer design layer of flexjoint (pure Python on python-control).

Modules
-------
specs
    Names shared with the other layers (Kim orders, discretisation methods) and the
    Q-filter spec parser; imported with the package (it needs no python-control).
qfilter
    Q-filter families (binomial, Butterworth, Kim & Chung) and ``C <-> Q``.
discretization
    Discretisation of continuous systems (``c2d``: ZOH, FOH, Tustin, matched, Euler).
realization
    Hand-off formats of a discrete filter: the balanced state space, SOS, coefficients.
dob
    The DOB design: ``Q`` and ``P_n^{-1} Q`` filters, their discretisation, Kim & Chung's
    ``c1 s + C0(z)``.
document
    The design document: the versioned design JSON other programs read.
reprs
    Notebook HTML of the design values.
responses
    Frequency responses, ``S = 1 - Q``, ``T = Q``, rejection bandwidth.
noise
    Sensor-noise gains of ``P_n^{-1} Q`` and ``Q``.
robustness
    Small-gain margins: multiplicative uncertainty, measurement delay.
intervals
    Largest ``tau`` for an interval plant.
bounds
    Lee & Jung's time-constant bounds.
l2gain
    L2 gain of Kim & Chung's PD/PID inner controller.
outer_loop
    Stability of a PD outer loop on ``P_n``.
sampled
    The sampled loop the simulation runs (ZOH plant, PD / motor DOB / classic DOB at
    the block rate): closed-loop poles, the open loop, margins, uncertainty vertices.
nyquist
    The Nyquist curve on the indented contour and its encirclements of -1.
analysis
    All of the above in one namespace.
plots
    Bode plots and time-constant sweeps (matplotlib imported lazily).
cli
    ``flexjoint design qfilter|dob`` sub-commands.

Bound violations are reported as :class:`DesignWarning`; invalid input raises
:class:`flexjoint.errors.ParameterError` (a ``ValueError``).
"""

from flexjoint._util import lazy_attributes

from . import specs
from ._common import TAU_RANGE, DesignWarning
from .specs import *  # noqa: F403  (the names of specs.__all__, written there once)

# The functions are imported on first use: python-control and SciPy's signal module take
# about a second to import, which every ``flexjoint`` command would otherwise pay.
_LAZY = {
    "qfilter": (
        "binomial_q",
        "butterworth_q",
        "c_from_q",
        "check_q",
        "kim_gains",
        "kim_inner_controller",
        "kim_nominal_plant",
        "kim_q",
        "q_from_c",
        "q_from_spec",
    ),
    "discretization": ("discretize",),
    "realization": ("coeffs_dict", "to_discrete_ss", "to_sos"),
    "dob": (
        "discretize_dob",
        "discretize_inner_controller",
        "dob_filters",
    ),
    "responses": (
        "frequency_response",
        "sensitivity",
        "complementary_sensitivity",
        "rejection_bandwidth",
    ),
    "noise": ("noise_gain",),
    "robustness": ("robust_stability_margin", "delay_effect"),
    "intervals": ("max_tau_for_interval_plant",),
    "bounds": ("tau_bounds", "plant_natural_frequency", "check_tau_bounds"),
    "l2gain": ("l2_gain",),
    "outer_loop": ("pd_outer_loop",),
    "sampled": (
        "pd_loop",
        "motor_dob_loop",
        "classic_dob_loop",
        "interval_vertices",
        "margins",
    ),
    "nyquist": ("nyquist_data",),
}
_WHERE = {name: mod for mod, names in _LAZY.items() for name in names}


__getattr__, __dir__ = lazy_attributes(__name__, _WHERE, globals())


#: the names imported with the package (``specs``'), then those of ``_LAZY``
__all__ = ["DesignWarning", "TAU_RANGE", *specs.__all__, *_WHERE]
