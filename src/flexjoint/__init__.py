"""flexjoint: robust control of flexible-joint robots with disturbance observers.

Design a disturbance observer (:mod:`flexjoint.design`), describe the robot
(:mod:`flexjoint.models`), simulate it natively under multi-rate digital control
(:func:`flexjoint.simulate`), and reproduce published experiments
(:mod:`flexjoint.scenarios`).
"""

__version__ = "0.1.0"

from flexjoint._util import lazy_attributes  # noqa: E402
from flexjoint.errors import FlexjointError, ParameterError, SimulationDiverged  # noqa: E402

# lazy: importing flexjoint must not build or load the core
__getattr__, __dir__ = lazy_attributes(
    __name__,
    {
        "simulate": "sim",
        "simulate_batch": "sim",
        "SimulationResult": "sim",
        "BatchResult": "sim",
        "Experiment": "sim",
    },
    globals(),
)


__all__ = [
    "FlexjointError",
    "ParameterError",
    "SimulationDiverged",
    "simulate",
    "simulate_batch",
    "SimulationResult",
    "BatchResult",
    "Experiment",
]
