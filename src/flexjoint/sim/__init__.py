"""Simulation façade: builds the native plant and blocks, runs, returns results."""

from flexjoint.sim.blocks import BlockSpec, MotorPD, OpenLoop, PythonController
from flexjoint.sim.result import SimulationResult
from flexjoint.sim.simulate import simulate

# the papers' controllers register their scenario kinds (BLOCK_KINDS) on import
from flexjoint.sim import controllers  # noqa: E402,F401  (after the base classes)

__all__ = ["simulate", "SimulationResult", "BlockSpec", "MotorPD", "OpenLoop", "PythonController"]
