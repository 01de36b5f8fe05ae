"""Analysis of DOB designs: every name of the topic modules, in one namespace.

The functions live in one module per topic; this module re-exports them so that
``from flexjoint.design.analysis import frequency_response`` keeps working.

=============== ==========================================================
module          contents
=============== ==========================================================
``responses``   ``frequency_response``, ``sensitivity``,
                ``complementary_sensitivity``, ``rejection_bandwidth``
``noise``       ``NoiseGain``, ``noise_gain``
``robustness``  ``RobustMargin``, ``robust_stability_margin``,
                ``DelayEffect``, ``delay_effect``
``intervals``   ``IntervalResult``, ``max_tau_for_interval_plant``
``bounds``      ``TauBounds``, ``tau_bounds``, ``plant_natural_frequency``,
                ``check_tau_bounds``
``l2gain``      ``L2Gain``, ``l2_gain``
``outer_loop``  ``OuterLoop``, ``pd_outer_loop``
``sampled``     ``SampledLoop``, ``pd_loop``, ``motor_dob_loop``,
                ``classic_dob_loop``, ``interval_vertices``, ``margins``
``nyquist``     ``NyquistData``, ``nyquist_data``
=============== ==========================================================
"""

from __future__ import annotations

from .bounds import TauBounds, check_tau_bounds, plant_natural_frequency, tau_bounds
from .intervals import IntervalResult, max_tau_for_interval_plant
from .l2gain import L2Gain, l2_gain
from .noise import NoiseGain, noise_gain
from .nyquist import NyquistData, nyquist_data
from .outer_loop import OuterLoop, pd_outer_loop
from .responses import (
    complementary_sensitivity,
    frequency_response,
    rejection_bandwidth,
    sensitivity,
)
from .robustness import DelayEffect, RobustMargin, delay_effect, robust_stability_margin
from .sampled import (
    SampledLoop,
    classic_dob_loop,
    interval_vertices,
    margins,
    motor_dob_loop,
    pd_loop,
)

__all__ = [
    "frequency_response",
    "sensitivity",
    "complementary_sensitivity",
    "rejection_bandwidth",
    "NoiseGain",
    "noise_gain",
    "RobustMargin",
    "robust_stability_margin",
    "IntervalResult",
    "max_tau_for_interval_plant",
    "TauBounds",
    "tau_bounds",
    "plant_natural_frequency",
    "check_tau_bounds",
    "DelayEffect",
    "delay_effect",
    "L2Gain",
    "l2_gain",
    "OuterLoop",
    "pd_outer_loop",
    "SampledLoop",
    "pd_loop",
    "motor_dob_loop",
    "classic_dob_loop",
    "interval_vertices",
    "margins",
    "NyquistData",
    "nyquist_data",
]
