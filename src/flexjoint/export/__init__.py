"""Generated C for the controllers and filters designed in flexjoint.

* :func:`export_c`: one controller block (a wrapper and what it wraps count as one) as a
  C99 header and source with the native block's arithmetic, plus a test-vector program;
* :func:`export_filter`: a discrete filter of :mod:`flexjoint.design` as a biquad cascade;
* :mod:`flexjoint.export.vectors`: the simulator adapter's flat bus and the recording of
  a native block's inputs and outputs (the test vectors);
* :mod:`flexjoint.export.toolchain`: the compilers that build and check the code.

``flexjoint export c|filter`` is the command line (:mod:`flexjoint.export.cli`).  The
submodules are imported on first use, so that the command line starts quickly.
See ``docs/export.md``.
"""

from __future__ import annotations

from flexjoint._util import lazy_attributes

__all__ = [
    "export_c",
    "export_filter",
    "generate_c",
    "generate_filter",
    "PRECISIONS",
    "EXPORTABLE_KINDS",
    "BUS_FIELDS",
    "bus_size",
    "bus_index",
    "record",
    "Recording",
]

_WHERE = {
    "export_c": "c",
    "export_filter": "c",
    "generate_c": "c",
    "generate_filter": "c",
    "PRECISIONS": "c",
    "EXPORTABLE_KINDS": "ir",
    "BUS_FIELDS": "vectors",
    "bus_size": "vectors",
    "bus_index": "vectors",
    "record": "vectors",
    "Recording": "vectors",
}


__getattr__, __dir__ = lazy_attributes(__name__, _WHERE, globals())
