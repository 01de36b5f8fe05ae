"""flexjoint: robust control of flexible-joint robots with disturbance observers.

Design a disturbance observer (:mod:`flexjoint.design`), describe the robot
(:mod:`flexjoint.models`), simulate it natively under multi-rate digital control
(:func:`flexjoint.simulate`), and reproduce published experiments
(:mod:`flexjoint.scenarios`).
"""

__version__ = "0.1.0"

from flexjoint.errors import FlexjointError, ParameterError, SimulationDiverged  # noqa: E402


def __getattr__(name):  # lazy: importing flexjoint must not build or load the core
    if name in {"simulate", "simulate_batch", "SimulationResult", "BatchResult"}:
        from flexjoint import sim

        return getattr(sim, name)
    raise AttributeError(f"module 'flexjoint' has no attribute {name!r}")


def __dir__():  # tab completion sees the lazy names too
    return sorted(set(globals()) | set(__all__))


__all__ = [
    "FlexjointError",
    "ParameterError",
    "SimulationDiverged",
    "simulate",
    "simulate_batch",
    "SimulationResult",
    "BatchResult",
]
