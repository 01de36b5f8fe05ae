"""Analysis of DOB designs: every name of the topic modules, in one namespace.

The functions live in one module per topic; this module re-exports them so that
``from flexjoint.design.analysis import frequency_response`` keeps working.

=============== ==========================================================
module          contents
=============== ==========================================================
``responses``   ``frequency_response``, ``sensitivity``,
                ``complementary_sensitivity``, ``rejection_bandwidth``,
                ``magnitude_db``, ``phase_deg``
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

from . import bounds, intervals, l2gain, noise, nyquist, outer_loop, responses, robustness, sampled
from .bounds import *  # noqa: F403
from .intervals import *  # noqa: F403
from .l2gain import *  # noqa: F403
from .noise import *  # noqa: F403
from .nyquist import *  # noqa: F403
from .outer_loop import *  # noqa: F403
from .responses import *  # noqa: F403
from .robustness import *  # noqa: F403
from .sampled import *  # noqa: F403

#: the topic modules, in the order of the table above; each owns its list of names
_TOPICS = (responses, noise, robustness, intervals, bounds, l2gain, outer_loop, sampled, nyquist)
__all__ = [name for topic in _TOPICS for name in topic.__all__]
