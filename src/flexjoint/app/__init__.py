"""``flexjoint app``: an interactive DOB designer in the browser (Bokeh server, on
127.0.0.1 only).

Choose the nominal plant (Kim & Chung's motor, Lee & Jung's stick, a custom ``Pn`` or an
identified model: a JSON file uploaded through the page or one of the regular files of
the folder named by ``--data``), the Q family, ``tau``, ``Ts`` and the uncertainty
interval; the Bode plots of ``Q``, ``1 - Q`` and the discrete filters, the ``tau`` bounds
and the small-gain margin, a closed-loop run of the 1-DOF testbed or the stick under its
load, the verdict of the sampled loop (its closed-loop poles at the nominal plant and at
every vertex of the uncertainty box; a failed run overrides it) and the loop view (the
open loop's Bode plot with its margins, the z plane, the Nyquist plot) follow every
change.  The design saves as the ``flexjoint design dob --json``
object, as a scenario TOML file, and as generated C when :mod:`flexjoint.export` is
installed.

* :mod:`flexjoint.app.model`: what is computed (no web framework);
* :mod:`flexjoint.app.server`: the Bokeh document and the server;
* :mod:`flexjoint.app.cli`: the command.
"""

__all__: list[str] = []
