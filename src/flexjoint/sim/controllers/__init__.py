"""Controllers and observers of the papers, as block descriptions run by the native engine.

Kim & Chung (IROS 2014) and Lee & Jung:
    :class:`GravityCompPD`, :class:`InertiaReshaping` (``motor``),
    :class:`MotorDOB`, :class:`ClassicDOB` (``dob``).
Le-Tien & Albu-Schaeffer:
    :class:`CascadeOuter`, :class:`CascadeInner`, :class:`StateFeedback`,
    :class:`MotorPID`, friction compensation :class:`LuGreCompensation` and
    :class:`FrictionObserver`, and the comparison controllers 1-5 as one description,
    :class:`LetienController` (:func:`letien_controller` is its shorthand) (``cascade``).
The engine's basic blocks (:class:`~flexjoint.sim.blocks.MotorPD`, ``OpenLoop``,
``PythonController``) live in :mod:`flexjoint.sim.blocks`.
"""

from flexjoint.sim.controllers.cascade import (
    CascadeInner,
    CascadeOuter,
    FrictionObserver,
    LetienController,
    LuGreCompensation,
    MotorPID,
    StateFeedback,
    letien_controller,
)
from flexjoint.sim.controllers.dob import ClassicDOB, MotorDOB
from flexjoint.sim.controllers.motor import GravityCompPD, InertiaReshaping

__all__ = [
    "GravityCompPD",
    "InertiaReshaping",
    "MotorDOB",
    "ClassicDOB",
    "CascadeOuter",
    "CascadeInner",
    "StateFeedback",
    "MotorPID",
    "LuGreCompensation",
    "FrictionObserver",
    "LetienController",
    "letien_controller",
]
