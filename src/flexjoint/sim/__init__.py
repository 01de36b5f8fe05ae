"""Simulation façade: builds the native plant and blocks, runs, returns results."""

# the papers' controllers register their scenario kinds (BLOCK_KINDS) on import
from flexjoint.sim import controllers  # noqa: F401
from flexjoint.sim.batch import BatchResult, simulate_batch
from flexjoint.sim.blocks import BlockSpec, CompiledController, MotorPD, OpenLoop, PythonController
from flexjoint.sim.experiment import Experiment
from flexjoint.sim.result import SimulationResult
from flexjoint.sim.simulate import simulate

__all__ = [
    "simulate",
    "Experiment",
    "simulate_batch",
    "SimulationResult",
    "BatchResult",
    "BlockSpec",
    "MotorPD",
    "OpenLoop",
    "PythonController",
    "CompiledController",
]
