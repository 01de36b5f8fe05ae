"""Identification: from measured joint data to the nominal model, the friction and a
robust DOB design.

Modules
-------
signals
    Excitation signals (chirp, Schroeder multisine, PRBS, velocity plateaus, torque
    ramps, pre-sliding oscillation) as flexjoint signals and CSV.
plan
    ``flexjoint identify plan``: the signal plus a scenario that tries it in simulation.
rig
    A simulated rig: run an excitation and log what a real rig logs (with the truth).
data
    Reading and validating a log (CSV or Parquet, named columns, units); the aligned
    channels of a fit.
frequency
    Frequency response with coherence (H1, closed-loop, periodic).
forms
    Model forms of the nominal plant (Kim & Chung's motor, Lee & Jung's stick, a
    general transfer function) and the evaluation of their models.
estimators
    Filtered least squares, output error, frequency-domain fit (the ``Fit``).
stats
    Confidence intervals, the coloured-residual covariance, determinedness, fit %.
numerics
    Small linear-algebra kernels; a model's discretisation through the design layer.
plant
    The nominal plant from a log (``identify_plant``).
joint
    Joint stiffness and damping.
friction
    Static friction map from plateaus, LuGre pre-sliding parameters.
result
    The result object (estimates, intervals, warnings, toolkit objects, TOML).
report
    The HTML fit report.
robust
    ``flexjoint design auto``: Q family and time constant from the identified
    intervals, verified by a Monte Carlo of native simulations.
cli
    ``flexjoint identify ...`` and ``flexjoint design auto``.

See docs/identify.md.  The excitations (``signals``, numpy only) are imported with the
package, the other functions on first use (SciPy and python-control take a while to
import).
"""

from __future__ import annotations

from flexjoint._util import lazy_attributes

from . import signals
from .signals import *  # noqa: F403  (the excitations, named once in signals.__all__)

# The rest is imported on first use.
_LAZY = {
    "data": ("MeasuredData", "DataError", "load_data"),
    "rig": ("run_rig", "encoder_sensors"),
    "frequency": ("FrequencyResponse", "frequency_response"),
    "plant": ("identify_plant",),
    "joint": ("identify_joint",),
    "friction": ("identify_friction",),
    "result": ("Identification",),
    "estimate": ("identify", "MODELS"),
    "plan": ("write_plan", "PLAN_KINDS"),
    "report": ("write_fit_report",),
    "robust": ("design_auto", "verify_design", "AutoDesign"),
}
_WHERE = {name: mod for mod, names in _LAZY.items() for name in names}


__getattr__, __dir__ = lazy_attributes(__name__, _WHERE, globals())


__all__ = sorted([*signals.__all__, *_WHERE])
