"""Python writes a design document, C++ reads it (design_json.hpp, through the binding
flexjoint._core.discrete_ss_from_json): every discrete filter C++ builds is the one Python
builds from the same document, output for output to the bit, because both run the
realisation the document carries (Python's), with the doubles the JSON text gives back."""

import numpy as np
import pytest

from flexjoint import _core
from flexjoint.design.document import DesignDocument, dob_document, qfilter_document

DESIGNS = {
    "leejung-q20-zoh": lambda: dob_document(
        num=[0.095], den=[1.0, 0.0, -5.57], q="Q20", tau=0.2, ts=0.01
    ),
    "leejung-q31-tustin": lambda: dob_document(
        num=[0.095], den=[1.0, 0.0, -5.57], q="Q31", tau=0.1, ts=0.001, method="tustin"
    ),
    "kim-3-2-tustin": lambda: dob_document(
        num=[1.0], den=[2.3, 0.01, 0.0], q="kim:3-2", tau=0.01, ts=0.002, method="tustin"
    ),
    "kim-3-1-qfilter": lambda: qfilter_document(
        q="kim:3-1", tau=0.01, bn=2.3, dn=0.01, ts=0.002, method="tustin"
    ),
}


def _python_filter(doc: DesignDocument, key: str):
    """The native filter Python builds from the document's matrices (as
    flexjoint.sim.controllers.dob hands them to the core)."""
    A, B, C, D = doc.realisation(key)
    return _core.DiscreteSS(A, B.ravel(), C.ravel(), float(D[0, 0]))


@pytest.mark.parametrize("name", sorted(DESIGNS))
def test_cpp_reads_pythons_realisation_bit_for_bit(name, tmp_path):
    doc = DESIGNS[name]()
    path = tmp_path / "design.json"
    path.write_text(doc.to_json(indent=2))
    u = np.random.default_rng(7).standard_normal(500) * 1e-2
    u[100:] += 1.0  # a step on top of the noise
    for key in doc["ss"]:
        from_text = _core.discrete_ss_from_json(doc.to_json(), f"ss.{key}")
        from_file = _core.discrete_ss_from_json(str(path), f"ss.{key}")
        py = _python_filter(doc, key)
        assert from_text.order == py.order == len(doc["ss"][key]["A"])
        want = py.filter(u)
        assert np.array_equal(from_text.filter(u), want), f"{name}: ss.{key}"
        assert np.array_equal(from_file.filter(u), want), f"{name}: ss.{key} (file)"
    assert _core.design_ts(str(path)) == doc.ts


def test_cpp_refuses_what_python_refuses(tmp_path):
    doc = DESIGNS["leejung-q20-zoh"]()
    newer = doc.to_json().replace('"version": 2', '"version": 3')
    with pytest.raises(ValueError, match=r'field "version": expected 1 or 2'):
        _core.discrete_ss_from_json(newer, "ss.q")
    # a transfer function is not realised in C++: the document's realisation is named
    with pytest.raises(ValueError, match=r'field "q_z": expected a state-space filter .* "ss.q"'):
        _core.discrete_ss_from_json(doc.to_json(), "q_z")
