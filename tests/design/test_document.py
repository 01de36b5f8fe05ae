"""The design document (flexjoint.design.document): built by a plain function, the same
object the command line prints, a strict reader (one line naming the field for every
malformed one, newer versions refused) and a reader of version 1 (the unversioned layout)."""

import contextlib
import copy
import io
import json

import numpy as np
import pytest

from flexjoint.design import cli
from flexjoint.design.document import (
    SCHEMA,
    VERSION,
    DesignDocument,
    design_dob,
    dob_document,
    document_of,
    qfilter_document,
)
from flexjoint.design.realization import to_discrete_ss
from flexjoint.errors import ParameterError

ONEWHEEL = {"num": [0.095], "den": [1.0, 0.0, -5.57]}
KIM = {"num": [1.0], "den": [2.3, 0.01, 0.0]}


def _printed(argv: list[str]) -> DesignDocument:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
        assert cli.main([*argv, "--json"]) == 0
    return DesignDocument.from_json(buf.getvalue(), "printed")


@pytest.fixture(scope="module")
def q20():
    return dob_document(**ONEWHEEL, q="Q20", tau=0.2, ts=0.01)


@pytest.fixture(scope="module")
def kim():
    return dob_document(**KIM, q="kim:3-2", tau=0.01, ts=0.002, method="tustin")


@pytest.fixture(scope="module")
def kim_qfilter():
    return qfilter_document(q="kim:3-2", tau=0.01, bn=2.3, dn=0.01, ts=0.002)


def test_the_command_prints_the_document_of_the_plain_function(q20, kim, kim_qfilter):
    assert (
        _printed(
            ["dob", "--num", "0.095", "--den", "1", "0", "-5.57", "--q", "Q20", "--tau", "0.2"]
            + ["--ts", "0.01"]
        )
        == q20
    )
    assert (
        _printed(
            ["dob", "--num", "1", "--den", "2.3", "0.01", "0", "--q", "kim:3-2", "--tau", "0.01"]
            + ["--ts", "0.002", "--method", "tustin"]
        )
        == kim
    )
    assert (
        _printed(
            ["qfilter", "--q", "kim:3-2", "--tau", "0.01", "--bn", "2.3", "--dn", "0.01"]
            + ["--ts", "0.002"]
        )
        == kim_qfilter
    )
    # a design warning is in the document, as the command prints it
    warned = dob_document(**ONEWHEEL, q="Q31", tau=0.005, ts=0.01)
    assert warned["warnings"] and "tau" in warned["warnings"][0]
    assert (
        _printed(
            ["dob", "--num", "0.095", "--den", "1", "0", "-5.57", "--q", "Q31", "--tau", "0.005"]
            + ["--ts", "0.01"]
        )
        == warned
    )


def test_versioned_layout_and_round_trip(q20, kim, kim_qfilter):
    for doc in (q20, kim, kim_qfilter, qfilter_document(q="Q20", tau=0.2)):
        data = json.loads(doc.to_json())
        assert list(data)[:3] == ["schema", "version", "kind"]
        assert (data["schema"], data["version"]) == (SCHEMA, VERSION) == ("flexjoint.design", 2)
        assert DesignDocument.from_json(doc.to_json()) == doc
        assert DesignDocument.from_json(doc.to_json(indent=2)) == doc
    assert q20.kind == "dob" and kim_qfilter.kind == "qfilter"
    # every discrete filter has its realisation: Python's, of its coefficients
    assert sorted(kim["ss"]) == ["c", "pn_inv_q", "q"] and sorted(q20["ss"]) == ["pn_inv_q", "q"]
    assert sorted(kim_qfilter["ss"]) == ["c", "q"]
    assert "ss" not in qfilter_document(q="Q20", tau=0.2)
    import control

    for key, tf in (("q", "q_z"), ("pn_inv_q", "pn_inv_q_z")):
        sysd = control.tf(q20[tf]["num"], q20[tf]["den"], q20.ts)
        for got, want in zip(q20.realisation(key), to_discrete_ss(sysd)):
            assert np.array_equal(got, want)
    with pytest.raises(ParameterError, match=r"^ss: got 'c', expected one of the document's"):
        q20.realisation("c")


def test_document_of_a_result_records_warnings_and_plot():
    r = design_dob(**ONEWHEEL, q="Q20", tau=0.2, ts=0.01)
    doc = document_of(r, ["w1"], plot="/abs/q.png")
    assert doc["warnings"] == ["w1"] and doc["plot"] == "/abs/q.png"
    assert list(doc)[-2:] == ["plot", "warnings"]


def _mutate(doc: DesignDocument, path: str, value) -> str:
    data = copy.deepcopy(doc.as_dict())
    *parents, last = path.split(".")
    node = data
    for p in parents:
        node = node[int(p)] if isinstance(node, list) else node[p]
    if value is _DELETE:
        del node[last]
    elif isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    return json.dumps(data)


_DELETE = object()


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        ("ts", "0.01", "d.json: ts: got '0.01', expected a positive number [s]"),
        ("ts", -0.01, "d.json: ts: got -0.01, expected a positive number [s]"),
        ("tau", True, "d.json: tau: got True, expected a positive number [s]"),
        ("q_spec", 20, "d.json: q_spec: got 20, expected a string"),
        ("pn_inv_q_improper", 0, "d.json: pn_inv_q_improper: got 0, expected true or false"),
        ("q_z.den", [], "d.json: q_z.den: got 'a list of 0', expected a non-empty list"),
        ("q_z.num.0", "1", "d.json: q_z.num[0]: got '1', expected a finite number"),
        ("ss.q.A.1", [1.0], "d.json: ss.q.A[1]: got 'a list of 1', expected 2 numbers, as the"),
        ("ss.q.A", [[1.0, 2.0]], "d.json: ss.q.A: got '1 rows of 2', expected a square 1 x 1"),
        ("ss.q.B", [[1.0]], "d.json: ss.q.B: got 'a list of 1', expected a column of 2 numbers"),
        ("ss.q.C", [[1.0, None]], "d.json: ss.q.C[0][1]: got None, expected a finite number"),
        ("ss.q.D", 0.0, "d.json: ss.q.D: got 0.0, expected [[d]], the direct feedthrough"),
        ("ss.pn_inv_q", _DELETE, "d.json: ss.pn_inv_q: got 'nothing', expected the realisation"),
        ("ss.c", {"A": [], "B": [], "C": [[]], "D": [[1.0]]}, "d.json: ss.c: got 'a realisation'"),
        ("ss", [], "d.json: ss: got 'a list of 0', expected an object with the realisations"),
        ("noise_gain", _DELETE, "d.json: noise_gain: got 'nothing', expected the noise gains"),
        ("tau_bounds.rule", 1, "d.json: tau_bounds.rule: got 1, expected a string"),
        ("tau_bounds.lower", _DELETE, "d.json: tau_bounds.lower: got 'nothing', expected"),
        ("warnings", "none", "d.json: warnings: got 'none', expected a list of strings"),
        ("extra", 1, "d.json: extra: got 1, expected no such field in a 'dob' design document"),
        ("pn", _DELETE, "d.json: pn: got 'nothing', expected the field 'pn' of a 'dob' design"),
        ("c1", 1.0, "d.json: c_s: got 'nothing', expected c_s, c1, c_z, c_z_method together"),
        ("kind", "pid", "d.json: kind: got 'pid', expected 'dob' or 'qfilter'"),
        ("schema", "other", "d.json: schema: got 'other', expected 'flexjoint.design'"),
        ("version", 3, "d.json: version: got 3, expected one of [1, 2] (this flexjoint reads"),
        ("version", 2.0, "d.json: version: got 2.0, expected one of [1, 2]"),
    ],
)
def test_every_malformed_field_is_one_line_naming_it(q20, path, value, message):
    with pytest.raises(ParameterError) as e:
        DesignDocument.from_json(_mutate(q20, path, value), "d.json")
    text = str(e.value)
    assert "\n" not in text and text.startswith(message), text


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[1]", "d.json: got 'a list of 1', expected a JSON object (a design document)"),
        ('{"ts": NaN}', "d.json: got 'NaN', expected JSON numbers (no NaN or Infinity)"),
        ("{", "d.json: got 'Expecting property name enclosed in double quotes at line 1'"),
        (b"\xff", "d.json: got 'bytes that are not UTF-8', expected a UTF-8 JSON text"),
        ("[" * 40 + "]" * 40, "d.json: got 'nested 40 deep', expected a design JSON nested"),
    ],
)
def test_texts_that_are_no_document(text, message):
    with pytest.raises(ParameterError) as e:
        DesignDocument.from_json(text, "d.json")
    assert str(e.value).startswith(message), str(e.value)


def test_version_1_files_are_read_with_pythons_realisation(q20, kim_qfilter):
    """A version-1 file (no schema, version, kind; a qfilter design's Q(z) realisation in
    q_z_ss, none for C0(z)) reads as the version-2 document of the same design."""
    v1 = {k: v for k, v in q20.fields.items()}
    assert DesignDocument.from_dict(v1) == q20
    assert DesignDocument.from_dict({**v1, "version": 1}) == q20
    qf = copy.deepcopy(dict(kim_qfilter.fields))
    ss = qf.pop("ss")
    qf["q_z_ss"] = ss["q"]  # where version 1 had it, and no ss.c
    doc = DesignDocument.from_json(json.dumps(qf))
    assert doc == kim_qfilter and doc["ss"]["c"] == ss["c"]
    with pytest.raises(ParameterError, match="q_z_ss: got 'q_z_ss and ss.q', expected one"):
        DesignDocument.from_dict({**qf, "ss": {"q": ss["q"]}})


def test_load_names_the_option_and_the_file(tmp_path, q20):
    p = tmp_path / "d.json"
    p.write_text(q20.to_json(indent=2))
    assert DesignDocument.load(p) == q20
    p.write_text(_mutate(q20, "ts", "x"))
    with pytest.raises(ParameterError, match=rf"^--from-json {p}: ts: got 'x', expected a pos"):
        DesignDocument.load(p, "--from-json")
    with pytest.raises(ParameterError, match=r"^design: ss\.q\.D\[0\]\[0\]: got nan"):
        DesignDocument(
            "dob",
            {**q20.fields, "ss": {**q20["ss"], "q": {**q20["ss"]["q"], "D": [[float("nan")]]}}},
        )
