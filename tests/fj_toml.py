"""Hypothesis strategies for generated TOML input files (scenarios, sweeps), shared by the
property tests: edits of a valid document (values replaced by edge values, any scalar or
any TOML value, keys added or removed) and a small TOML writer for the result."""

import copy

from hypothesis import strategies as st


def _paths(node, prefix=()):
    """Every (path, value) of the parsed base file: the places a value may be replaced."""
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for k, v in items:
        yield prefix + (k,)
        if isinstance(v, (dict, list)):
            yield from _paths(v, prefix + (k,))


def _get(node, path):
    for k in path:
        node = node[k]
    return node


#: the values most likely to break a check: bounds, the float range, types that coerce
EDGE = st.sampled_from(
    [0, 1, -1, 2**31 - 1, 2**31, 2**63, 2**64 - 1, 2**64, 10**400, -(10**400)]
    + [1e-300, 5e-324, 1e300, -0.0, 0.5, 300.0, 1e-7, float("nan"), float("inf")]
    + [True, False, "5", "1e-4", "", "inertia", "motor_pd", "all", "q", "static", "lugre"]
)
SCALARS = st.one_of(
    EDGE,
    EDGE,
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.text(max_size=8),
)


def _deep(depth):
    v: object = 1.0
    for _ in range(depth):
        v = [v]
    return v


VALUES = st.one_of(
    SCALARS,
    SCALARS,
    st.recursive(
        SCALARS,
        lambda inner: st.one_of(
            st.lists(inner, max_size=4),
            st.dictionaries(
                st.sampled_from(["kind", "x", "Kc", "rate_hz", "tau", "name"]), inner, max_size=3
            ),
        ),
        max_leaves=8,
    ),
    st.integers(min_value=30, max_value=60).map(_deep),
)


def _toml_key(k):
    return k if k.replace("_", "").replace("-", "").isalnum() and k.isascii() else _toml_str(k)


def _toml_str(s):
    out = ['"']
    for ch in s:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F or 0xD800 <= ord(ch) <= 0xDFFF:
            out.append(f"\\u{ord(ch):04x}" if ord(ch) < 0xD800 else "?")
        else:
            out.append(ch)
    return "".join(out) + '"'


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if v != v:
            return "nan"
        if v in (float("inf"), float("-inf")):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _toml_str(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{_toml_key(str(k))} = {_toml_value(x)}" for k, x in v.items()) + "}"


def dumps(doc: dict) -> str:
    """TOML text of ``doc``: one ``key = value`` line per top-level key (inline tables)."""
    return "".join(f"{_toml_key(k)} = {_toml_value(v)}\n" for k, v in doc.items())


def _replace(doc, path, value=None, delete=False):
    """A copy of ``doc`` with the value at ``path`` replaced (or deleted)."""
    doc = copy.deepcopy(doc)
    node = doc
    for k in path[:-1]:
        node = node[k]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return doc


def edits(raw: dict):
    """Strategy: one edit of the document ``raw``: a single value (number, string, bool)
    set to an edge value or any scalar, any value set to any TOML value, a key added to a
    table, or a value removed."""
    paths = list(_paths(raw))
    leaves = [p for p in paths if not isinstance(_get(raw, p), (dict, list))]
    return st.one_of(
        st.tuples(st.just("set"), st.sampled_from(leaves), EDGE),
        st.tuples(st.just("set"), st.sampled_from(leaves), EDGE),
        st.tuples(st.just("set"), st.sampled_from(leaves), SCALARS),
        st.tuples(st.just("set"), st.sampled_from(paths), VALUES),
        st.tuples(
            st.just("add"), st.sampled_from(paths), st.sampled_from(["zz", "kind", "Kd"]), VALUES
        ),
        st.tuples(st.just("drop"), st.sampled_from(paths)),
    )


def edited(raw: dict, edit_list) -> dict:
    """``raw`` with the edits applied in order."""
    doc = raw
    for e in edit_list:
        doc = _apply(doc, e)
    return doc


def _apply(doc, edit):
    """One edit of a generated document (paths that an earlier edit removed are skipped)."""
    try:
        if edit[0] == "set":
            return _replace(doc, edit[1], edit[2])
        if edit[0] == "drop":
            return _replace(doc, edit[1], delete=True)
        target = doc
        for k in edit[1]:
            target = target[k]
        return _replace(doc, (*edit[1], edit[2]), edit[3]) if isinstance(target, dict) else doc
    except (KeyError, IndexError, TypeError):
        return doc


def tiny_scenario(
    *,
    name: str = "tiny",
    title: str = "a tiny scenario",
    duration: str = "0.02",
    top: str = "",
    sections: str = "",
    metric: bool = True,
    claim: bool = False,
) -> str:
    """The text of a small valid scenario for the command-line tests: a 1-DOF inertia
    under a motor PD, 0.02 s at h = 1e-4.  ``top`` adds top-level keys, ``sections``
    tables after the drive; ``metric`` and ``claim`` add an RMS metric of the tracking
    error and a claim on it."""
    text = f'name = "{name}"\ntitle = "{title}"\nduration = {duration}\nh = 1e-4\n'
    text += top
    text += '[robot]\nkind = "inertia"\nJ = [1.0]\n[drive]\nB = 2.3\nK = 2e4\n'
    text += sections
    text += '[[variants]]\nname = "pd"\n[[variants.controllers]]\nkind = "motor_pd"\n'
    text += "Kc = 50.0\nKd = 5.0\nrate_hz = 500.0\n"
    if metric:
        text += '[[metrics]]\nname = "err"\nkind = "rms"\nseries = "q - q_d"\n'
    if claim:
        text += '[[claims]]\nid = "c"\ntext = "t"\nmetric = "pd.err"\nop = "<"\nvalue = 1.0\n'
    return text
