"""Plots of results and designs (matplotlib, no ``pyplot`` state).

Every function builds a :class:`matplotlib.figure.Figure` directly (or draws on the Axes
it is given), so it works with the Agg backend, in threads and on headless machines;
save with ``fig.savefig("file.png")``.  Frequencies on the axes are in Hz by default
(``hz=False`` for rad/s), the unit the report and the app use (docs/conventions.md).

* :mod:`flexjoint.plot.time`: series and block signals of simulation results against
  time, with units (:meth:`flexjoint.sim.SimulationResult.plot` calls it), and
  :func:`compare` for several runs;
* :mod:`flexjoint.plot.freq`: Bode (magnitude and phase) and Nyquist plots of
  continuous and discrete systems, and of DOB filter sets;
* :mod:`flexjoint.plot.response`: step responses and the disturbance response of a
  loop with and without a DOB.

The layer sits between :mod:`flexjoint.sim` and :mod:`flexjoint.design`: it uses the
design layer's frequency responses and reads results by their attributes (``t``,
``series``, ``unit``), never importing the simulator.
"""

from flexjoint.plot.freq import bode, nyquist
from flexjoint.plot.response import disturbance_response, step
from flexjoint.plot.time import compare, plot_signals

__all__ = ["plot_signals", "compare", "bode", "nyquist", "step", "disturbance_response"]
